"""The measured variants behind the presets, transcribed from the results recorded when each ran.

Each record is one variant: the fields it changed from its base preset, the trials it ran, what
they measured, how (``source``) and the commit where the result was first recorded (``commit``).
:mod:`go1study.ablations` writes them as tables under ``data/ablations/``. The numbers were
measured by earlier versions of the code; they are not recomputed here.
"""

from __future__ import annotations

# --------------------------------------------------------------------------------------
# How each kind of row was measured
# --------------------------------------------------------------------------------------
_PPO = ("trained with go1study.rl.train (`python -m go1study.rl train --preset tuned` with the changed "
        "fields applied), {steps} steps, seed {seed}; evaluated through go1study.runner.run with "
        "{action} on 5 walks of 20 s (seeds 0-4, 0.5 m/s, flat) and the 20 pushes of the push "
        "study (150 N x 0.2 s, 4 directions x seeds 0-4)")
_PPO_HELDOUT = _PPO + "; held out: the same walks and pushes for seeds 5-14"
_WALKS = "go1study.runner.run of planner.MPCController on {n} walks of 20 s (seeds 0-{last}, 0.5 m/s, flat)"
_PUSH9 = ("go1study.runner.run of planner.MPCController on the 9 of the 20 push trials (150 N x 0.2 s, 4 "
          "directions x seeds 0-4, 10 s) that planner.tuned() fails or is slow to recover in (3 of them fall)")
_PUSH20 = ("go1study.runner.run of planner.MPCController on the 20 push trials of the push study (150 N x "
           "0.2 s, 4 directions x seeds 0-4, 10 s) and 20 s walks (seeds 0-4)")
_RTF = "benchmarks/bench_mpc_rtf.py on 2 cores (a 4 s walk and a push trial), beside planner.tuned() in the same run"
_ROLLOUT = "timed batches of 32 planning rollouts of 30 steps along a walk (mujoco.rollout), beside the base model"


def _ppo(variant, changed, *, action="mean", steps=3_000_000, seed=0, heldout=False, **values):
    actions = {"mean": "the mean action", "sample": "sampled actions"}[action]
    source = (_PPO_HELDOUT if heldout else _PPO).format(steps=f"{steps:,}", seed=seed, action=actions)
    return {"variant": variant, "changed_fields": changed, "total_timesteps": steps, "seed": seed,
            "action": action, "source": source, **values}


# Variants of go1study.rl.tuned(); changed_fields are relative to it.
_OLD_REWARD = "env.reward.alive=0; env.reward.tracking_fine=0; env.reward.contact_schedule=0; env.push.min_force_n=0"
PPO_RECIPE = [
    _ppo("earlier preset: pushes 0-200 N", _OLD_REWARD, action="sample", walks_n=5, walk_falls=0,
         walk_vx_min_mps=0.480, walk_vx_max_mps=0.502, push_n=20, push_falls=6, push_met_bar=12,
         diag_pairs_fl_rr=0.61, diag_pairs_fr_rl=0.65, commit="c5b06623c638"),
    _ppo("earlier preset: pushes 0-200 N", _OLD_REWARD, walks_n=5, walk_falls=0, walk_vx_min_mps=0.491,
         walk_vx_max_mps=0.500, push_n=20, push_falls=13, commit="a4b6b13290b5"),
    _ppo("earlier preset, push curriculum to 300 N", _OLD_REWARD + "; env.push.max_force_n=300; env.push.ramp_steps=120000",
         push_n=20, push_falls=9, notes="9 of 20 fail with the mean and with sampled actions (13 and 6 without the "
         "curriculum); the ramp covers 64 % of training", commit="0b0146ff40a3"),
    _ppo("earlier preset, gait grace 1 s after a push", _OLD_REWARD + "; env.reward.gait_push_grace_s=1.0",
         walk_vx_min_mps=0.42, walk_vx_max_mps=0.42, notes="no fewer falls under 150 N pushes and a slower walk",
         commit="1b6bdfc664c5"),
    _ppo("pushes of 50-200 N every 1-3 s", _OLD_REWARD.replace("env.push.min_force_n=0", "env.push.min_force_n=50")
         + "; env.push.interval_s=(1.0, 3.0)", walk_vx_min_mps=0.42, walk_vx_max_mps=0.44,
         notes="slower walk and more falls", commit="1d061bc9c0fe"),
    _ppo("alive 1, pushes 100-200 N", "env.reward.tracking_fine=0; env.reward.contact_schedule=0", walks_n=5,
         walk_falls=0, walk_vx_min_mps=0.43, walk_vx_max_mps=0.44, push_n=20, push_falls=0, push_met_bar=11,
         diag_pairs_fl_rr=0.82, diag_pairs_fr_rl=0.70, commit="0b0146ff40a3"),
    _ppo("alive 1, pushes 100-200 N, seed 1", "seed=1; env.reward.tracking_fine=0; env.reward.contact_schedule=0",
         seed=1, walks_n=5, walk_falls=5, notes="every walk falls within 3.3-5.1 s", commit="8df31105c34f"),
    _ppo("alive 1, pushes 100-200 N, velocity tracking weight 3",
         "env.reward.tracking_fine=0; env.reward.contact_schedule=0; env.reward.tracking_lin_vel=3",
         action="sample", walks_n=5, walk_falls=0, walk_vx_min_mps=0.445, walk_vx_max_mps=0.465, push_n=20,
         push_falls=3, push_met_bar=17, diag_pairs_fl_rr=0.53, diag_pairs_fr_rl=0.48,
         notes="its mean action falls within 2 s", commit="0b0146ff40a3"),
    _ppo("alive 1, velocity tracking weight 3, log_std_init -1.5",
         "env.reward.tracking_fine=0; env.reward.contact_schedule=0; env.reward.tracking_lin_vel=3; log_std_init=-1.5",
         action="sample", push_n=20, push_falls=9,
         notes="the mean action stalls (0.04-0.20 m/s) in 3 of 5 walks", commit="0b0146ff40a3"),
    _ppo("alive 1, velocity kernel width 0.1", "env.reward.tracking_fine=0; env.reward.contact_schedule=0; "
         "env.reward.tracking_lin_vel=2; env.reward.tracking_sigma=0.1", notes="the mean action stands still",
         commit="0b0146ff40a3"),
]
for _seed, _w, _vals, _commit in [
    (0, 1.0, (5, 0, 0.464, 0.492, 3, 16, 0.48, 0.51), "c5b06623c638"),
    (1, 1.0, (5, 1, 0.456, 0.487, 5, 10, 0.50, 0.53), "c5b06623c638"),
    (2, 1.0, (5, 1, 0.455, 0.479, 5, 15, 0.44, 0.53), "c5b06623c638"),
    (0, 0.5, (5, 0, 0.451, 0.471, 1, 13, 0.59, 0.41), "c5b06623c638"),
    (1, 0.5, (5, 0, 0.424, 0.468, 4, 12, 0.46, 0.39), "c5b06623c638"),
    (2, 0.5, (5, 1, 0.459, 0.497, 8, 8, 0.62, 0.46), "c5b06623c638"),
]:
    _n, _f, _lo, _hi, _pf, _bar, _d1, _d2 = _vals
    PPO_RECIPE.append(_ppo(
        f"alive 1, pushes 100-200 N, tracking_fine {_w:g}" + (f", seed {_seed}" if _seed else ""),
        f"env.reward.tracking_fine={_w:g}; env.reward.contact_schedule=0" + (f"; seed={_seed}" if _seed else ""),
        action="sample", seed=_seed, walks_n=_n, walk_falls=_f, walk_vx_min_mps=_lo, walk_vx_max_mps=_hi,
        push_n=20, push_falls=_pf, push_met_bar=_bar, diag_pairs_fl_rr=_d1, diag_pairs_fr_rl=_d2, commit=_commit))
PPO_RECIPE += [
    _ppo("tracking_fine 1, gait weight 1.5", "env.reward.contact_schedule=0; env.reward.gait=1.5", action="sample",
         walks_n=5, walk_falls=0, walk_vx_min_mps=0.475, walk_vx_max_mps=0.507, push_n=20, push_falls=3,
         push_met_bar=14, diag_pairs_fl_rr=0.39, diag_pairs_fr_rl=0.49, commit="c5b06623c638"),
    _ppo("tracking_fine 1, contact_schedule 1", "env.reward.contact_schedule=1", action="sample", walks_n=5,
         walk_falls=2, walk_vx_min_mps=0.440, walk_vx_max_mps=0.490, push_n=20, push_falls=7, push_met_bar=10,
         diag_pairs_fl_rr=0.66, diag_pairs_fr_rl=0.58, commit="a4b6b13290b5"),
    _ppo("tracking_fine 1, contact_schedule 1", "env.reward.contact_schedule=1", walks_n=5, walk_falls=0,
         walk_vx_min_mps=0.437, walk_vx_max_mps=0.450, push_n=20, push_falls=3, push_met_bar=8,
         diag_pairs_fl_rr=0.84, diag_pairs_fr_rl=0.74, commit="a09bec700555"),
    _ppo("tracking_fine 1, contact_schedule 2 (the preset's reward)", "total_timesteps=3000000", action="sample",
         walks_n=5, walk_falls=1, walk_vx_min_mps=0.479, walk_vx_max_mps=0.501, push_n=20, push_falls=4,
         push_met_bar=14, diag_pairs_fl_rr=0.72, diag_pairs_fr_rl=0.75, commit="a4b6b13290b5"),
    _ppo("tracking_fine 1, contact_schedule 2, seed 1", "total_timesteps=3000000; seed=1", action="sample", seed=1,
         walks_n=5, walk_falls=0, walk_vx_min_mps=0.444, walk_vx_max_mps=0.464, push_n=20, push_falls=8,
         push_met_bar=6, diag_pairs_fl_rr=0.70, diag_pairs_fr_rl=0.64, commit="a09bec700555"),
    _ppo("tracking_fine 1, contact_schedule 2, seed 1", "total_timesteps=3000000; seed=1", seed=1, walks_n=5,
         walk_falls=0, walk_vx_min_mps=0.514, walk_vx_max_mps=0.517, push_n=20, push_falls=7, push_met_bar=13,
         diag_pairs_fl_rr=0.83, diag_pairs_fr_rl=0.75, commit="a09bec700555"),
]
# Training length: one 5e6-step run of the preset (constant learning rate and clip range, so a
# longer run repeats a shorter one step for step) and its checkpoints; 15 walks each, none fell.
for _steps, _lo, _hi, _pf, _hpf, _bar, _hbar, _d1, _d2 in [
    (3_000_000, 0.531, 0.533, 2, 11, 18, 29, 0.91, 0.87),
    (3_750_000, 0.503, 0.504, 0, 1, 20, 39, 0.92, 0.97),
    (4_500_000, 0.542, 0.542, 1, 1, 19, 39, 0.84, 0.88),
    (5_000_000, 0.512, 0.514, 1, 2, 19, 38, 0.83, 0.82),
]:
    PPO_RECIPE.append(_ppo(
        f"the preset at {_steps / 1e6:g}e6 steps" + (" (shipped)" if _steps == 3_750_000 else ""),
        "" if _steps == 3_750_000 else f"total_timesteps={_steps}", steps=_steps, heldout=True, walks_n=5,
        walk_falls=0, walk_vx_min_mps=_lo, walk_vx_max_mps=_hi, push_n=20, push_falls=_pf, push_met_bar=_bar,
        diag_pairs_fl_rr=_d1, diag_pairs_fr_rl=_d2, heldout_walks_n=10, heldout_walk_falls=0, heldout_push_n=40,
        heldout_push_falls=_hpf, heldout_push_met_bar=_hbar, chosen=_steps == 3_750_000,
        notes=("schedule agreement 0.93; the held-out push that fails is -x, seed 9; trained alone in 912 s "
               "(4,114 steps/s) on 2 cores, timing recorded at e52f26faeaf1" if _steps == 3_750_000 else ""),
        commit="3081f7648368"))
PPO_RECIPE.append(_ppo(
    "the preset, seed 1", "seed=1", steps=3_750_000, seed=1, heldout=True, walks_n=5, walk_falls=0,
    walk_vx_min_mps=0.459, walk_vx_max_mps=0.467, push_n=20, push_falls=4, push_met_bar=16,
    diag_pairs_fl_rr=0.81, diag_pairs_fr_rl=0.76, heldout_walks_n=10, heldout_walk_falls=0, heldout_push_n=40,
    heldout_push_falls=10, notes="the 4 failed pushes: 1 -x, 3 -y", commit="e52f26faeaf1"))

# The same samples per update collected from more, shorter env segments (training wall time), chosen
# on the learning curve alone: no trial seed was used.
_CURVE = ("trained with go1study.rl.train (`python -m go1study.rl train --preset tuned` with the changed fields "
          "applied), {steps} steps, seed {seed}, alone on 2 cores; judged by the wall time in its meta.json and the "
          "last rollouts of its learning_curve.csv (episode reward and length), no trials run")
PPO_RECIPE += [
    {"variant": "rollouts from 64 envs x 64 steps, updates on both cores", "changed_fields":
     "n_envs=64; n_steps=64; update_threads=0", "total_timesteps": 3_751_936, "seed": 0, "action": "mean",
     "notes": "586 s to train, against 912 s for the shipped preset; its last rollouts: episode reward 1863 and "
     "length 424 steps, against the preset's 3342 and 693 (the preset reached 1887 and 437 at 2e6 steps): it "
     "learns far slower per step", "source": _CURVE.format(steps="3,751,936", seed=0), "commit": "f52492e0a697"},
    {"variant": "rollouts from 32 envs x 128 steps, updates on both cores (rl.wide())", "changed_fields":
     "n_envs=32; n_steps=128; update_threads=0", "total_timesteps": 3_751_936, "seed": 0, "action": "mean",
     "notes": "631 s to train (rollouts 436 s, updates 195 s); its last rollouts: episode reward 3657 and length "
     "769 steps; shipped as data/policies/ppo_wide (and _s1, _s2), evaluated on the evaluation seeds in "
     "data/results/rl_policies.csv", "source": _CURVE.format(steps="3,751,936", seed=0), "commit": "c43a8c093964"},
]


# Presets judged by the checkpoint rule's own trials on tuning seeds (go1study.checkpoints.choose),
# candidate by candidate; the row holds the candidate the rule picked.
_RULE = ("trained with `python -m go1study.rl train --preset {preset} --seed {seed}` {load}, "
         "{steps} steps; the checkpoint rule's trials (go1study.checkpoints.choose) on every candidate: 5 walks "
         "of 60 s (tuning seeds 0-4, 0.5 m/s, flat) and 80 pushes (150 N x 0.2 s, 4 directions x tuning seeds "
         "0-19) with the mean action")


def _rule(variant, changed, preset, *, seed=0, steps=3_751_936,
          candidates="checkpoint_timesteps=(3e6, 3.25e6, 3.5e6)", load="alone on 2 cores", **values):
    """A screened preset's pick; ``candidates`` defaults to rl.LATE_CHECKPOINTS, every screened preset's."""
    return {"variant": variant, "changed_fields": f"{changed}; {candidates}", "total_timesteps": steps, "seed": seed,
            "action": "mean", "walks_n": 5, "push_n": 80, "chosen": False,
            "source": _RULE.format(preset=preset, seed=seed, steps=f"{steps:,}", load=load), **values}


PPO_RECIPE += [
    _rule("heading penalty, step size falling linearly to zero (rl.annealed())",
          "env.reward.heading=-20; learning_rate_final=0", "annealed",
          walk_falls=0, walk_vx_min_mps=0.435, walk_vx_max_mps=0.436, push_falls=21, push_met_bar=53,
          notes="picked: 3.0 million steps; no candidate walked within 0.5 +/- 0.05 m/s (0.419-0.436) and "
          "the others lost 10, 13 and 17 of the 80 pushes, every push off the band (heading() with a constant "
          "step size and the same seed: 2-6 of 80 at the same candidates, recipe chosen in "
          "data/ablations/ppo_checkpoints.csv); trained in 564 s; seeds 1 and 2 not trained", commit="c85ed4564a6e"),
    _rule("heading penalty, training pushes of 150-250 N (rl.pushed())",
          "env.reward.heading=-20; env.push.min_force_n=150; env.push.max_force_n=250", "pushed",
          walk_falls=0, walk_vx_min_mps=0.539, walk_vx_max_mps=0.545, push_falls=48, push_met_bar=1,
          notes="picked: 3.25 million steps; the others lost 49, 52 and 53 of the 80 pushes (heading() with "
          "pushes of 100-200 N and the same seed: 2-6 of 80 at the same candidates, recipe chosen in "
          "data/ablations/ppo_checkpoints.csv); trained in 581 s; seeds 1 and 2 not trained", commit="4b2cc6010ece"),
    _rule("32 envs x 128 steps with the heading penalty (rl.wideheading())",
          "n_envs=32; n_steps=128; update_threads=0; env.reward.heading=-20", "wideheading",
          walk_falls=0, walk_vx_min_mps=0.498, walk_vx_max_mps=0.503, push_falls=21, push_met_bar=58,
          notes="picked: 3.25 million steps; the others lost 21, 22 and 25 of the 80 pushes (rl.wide() with the "
          "same seed lost 2 of the 40 evaluation pushes, data/results/rl_policies.csv); trained in 638 s; seeds 1 "
          "and 2 not trained", commit="051fc0f67958"),
    _rule("heading penalty -5 (rl.softheading())", "env.reward.heading=-5", "softheading",
          walk_falls=0, walk_vx_min_mps=0.492, walk_vx_max_mps=0.497, push_falls=4, push_met_bar=74,
          notes="picked: 3.25 million steps (heading drift 0.7 deg); the others lost 4, 7 and 3 of the 80 pushes, "
          "the last walking at 0.41-0.42 m/s; trained in 590 s, the rule 300 s", commit="eb71cf7ae9c5"),
    _rule("heading penalty -5 (rl.softheading()), seed 1", "env.reward.heading=-5; seed=1",
          "softheading", seed=1, walk_falls=0, walk_vx_min_mps=0.529,
          walk_vx_max_mps=0.532, push_falls=6, push_met_bar=65,
          notes="picked: the final 3.75 million steps (heading drift 3.5 deg, over the 3 deg bar); the others "
          "lost 11, 25 and 30 of the 80 pushes; trained in 596 s, the rule 291 s; seed 2 not trained",
          commit="eb71cf7ae9c5"),
    _rule("heading penalty, a fall costing 300 (rl.fallpenalty())", "env.reward.heading=-20; env.reward.termination=-300",
          "fallpenalty", walk_falls=0, walk_vx_min_mps=0.546, walk_vx_max_mps=0.548, push_falls=7, push_met_bar=60,
          notes="picked: 3.25 million steps; the others lost 18, 7 and 6 of the 80 pushes, the last walking at "
          "0.61 m/s; on the evaluation seeds the pick lost 1 of 40 pushes but 9 were off the band, walking at "
          "0.545-0.549 m/s (data/ablations/ppo_checkpoints.csv); training episodes lasted 889 steps at the end "
          "against 685 for heading(); trained in 699 s, the rule 328 s; seeds 1 and 2 not trained",
          commit="b1e932225812"),
    _rule("heading penalty, hidden layers of 256 units (rl.net256())", "env.reward.heading=-20; net_arch=(256, 256)",
          "net256", walk_falls=0, walk_vx_min_mps=0.529, walk_vx_max_mps=0.540, push_falls=20, push_met_bar=47,
          notes="picked: the final 3.75 million steps (heading drift 2.1 deg); the others lost 26, 15 and 34 of the "
          "80 pushes (heading() with 128 units and the same seed: 2-6 of 80 at the same candidates, "
          "data/ablations/ppo_checkpoints.csv, where the pick lost 9 of the 40 evaluation pushes); "
          "trained in 1,139 s (rollouts 611 s, updates 528 s), the rule 294 s; "
          "seeds 1 and 2 not trained", commit="bdcf18ebb4ba"),
    _rule("heading penalty, noisy training observations (rl.obsnoise())", "env.reward.heading=-20; env.obs_noise=1",
          "obsnoise", walk_falls=0, walk_vx_min_mps=0.492, walk_vx_max_mps=0.494, push_falls=25, push_met_bar=55,
          notes="picked: 3.25 million steps (heading drift 0.8 deg); the others lost 26, 42 and 30 of the 80 pushes, "
          "the last walking at 0.38 m/s (heading() with the same seed: 2-6 of 80 at the same candidates, "
          "data/ablations/ppo_checkpoints.csv, where the pick lost 15 of the 40 evaluation pushes); "
          "noise std per block env.OBS_NOISE_STD (0.1 m/s, 0.2 rad/s, 0.05, "
          "0.05, 0.01 rad, 1.5 rad/s); trained in 842 s, the rule 279 s; seeds 1 and 2 not trained",
          commit="ede4b858fcf9"),
    {**_rule("heading penalty, a fall costing 300 (rl.fallpenalty()), sampled actions",
             "env.reward.heading=-20; env.reward.termination=-300", "fallpenalty", steps=3_252_224,
             walk_falls=1, walk_vx_min_mps=0.471, walk_vx_max_mps=0.495, push_falls=10, push_met_bar=27,
             notes="the pick (3.25 million steps) with actions drawn from its Gaussian instead of its mean: more "
             "falls (10 of 80 pushes against 7, and 1 of 5 walks) and heading drift 3.1 deg, so the rule's "
             "mean action stays", commit="0b6a9a0905ae"),
     "action": "sample",
     "source": "the checkpoint rule's trials (go1study.checkpoints.score: 5 walks of 60 s on tuning seeds 0-4, "
               "80 pushes of 150 N x 0.2 s on tuning seeds 0-19) on a copy of the pick whose evaluation.json "
               "says deterministic: false"},
]


def _longfall(seed, **values):
    """A row of rl.longfall(): rl.long()'s length and candidates with a fall costing 300."""
    variant = "heading penalty, a fall costing 300, 7.5 million steps (rl.longfall())"
    changed = "env.reward.heading=-20; env.reward.termination=-300"
    if seed:
        variant, changed = f"{variant}, seed {seed}", f"{changed}; seed={seed}"
    return _rule(variant, changed, "longfall", seed=seed, steps=7_503_872,
                 candidates="total_timesteps=7500000; checkpoint_timesteps=(4e6, 4.5e6, ..., 7e6)", **values)


PPO_RECIPE += [
    _longfall(0,
              walk_falls=0, walk_vx_min_mps=0.523, walk_vx_max_mps=0.524, push_falls=0, push_met_bar=80,
              notes="picked: the final 7.5 million steps (heading drift 0.5 deg); the other candidates lost 0, 0, "
              "0, 0, 0, 0 and 3 of the 80 pushes, 0-3 off the band (long() with the same seed: its pick lost 0 of "
              "80); trained in 1,614 s (rollouts 1,068 s, updates 546 s), the rule 373 s", commit="f07820f72503"),
    _longfall(1,
              walk_falls=0, walk_vx_min_mps=0.524, walk_vx_max_mps=0.525, push_falls=0, push_met_bar=80,
              notes="picked: 6.0 million steps (heading drift 2.4 deg on these walks); the rule before its heading "
              "gate picked 7.0 million steps (drift 3.8 deg; on the evaluation seeds 3.5 deg, over the bar); the "
              "other candidates lost 0, 0, 0, 1, 5, 1 and 0 of the 80 pushes, 0-29 off the band (long() with the "
              "same seed: its pick lost 3 of 80); on the evaluation seeds (data/ablations/ppo_checkpoints.csv) no "
              "candidate fell in a push and the pick lost none of 40, none off the band, drift 2.7 deg; trained in "
              "1,616 s (rollouts 1,073 s, updates 543 s), the rule 366 s", commit="d2add7f4bfa7"),
    _longfall(2, load="on 2 cores, other jobs beside it",
              walk_falls=0, walk_vx_min_mps=0.495, walk_vx_max_mps=0.498, push_falls=1, push_met_bar=79,
              notes="picked: 7.0 million steps (heading drift 0.5 deg); the other candidates lost 1, 1, 3, 0, 8, "
              "10 and 12 of the 80 pushes (long() with the same seed: its pick lost 6 of 80); trained in 2,308 s "
              "with the test suite sharing the cores for about 17 minutes (rollouts 1,592 s, updates 715 s), "
              "the rule 345 s", commit="f07820f72503"),
]

# --------------------------------------------------------------------------------------
# go1study.planner: variants of tuned() and refined()
# --------------------------------------------------------------------------------------
def _walks(n):
    return _WALKS.format(n=n, last=n - 1)


_LIGHT = "planning_warmstart=True; planning_frictionloss=True"   # refined() before its lighter model
PLANNER = [
    # Exploration and friction cone, 5 walks of 20 s.
    {"variant": "exploration 0.05", "base": "tuned", "changed_fields": "exploration=0.05", "walks_n": 5,
     "walk_falls": 5, "source": _walks(5), "commit": "22afac08d682"},
    {"variant": "exploration 0.1", "base": "tuned", "changed_fields": "exploration=0.1", "walks_n": 5,
     "walk_falls": 3, "source": _walks(5), "commit": "22afac08d682"},
    {"variant": "exploration 0.1, elliptic cone", "base": "tuned",
     "changed_fields": "exploration=0.1; planning_cone=elliptic", "walks_n": 5, "walk_falls": 4,
     "notes": "the pyramidal cone makes a planning step about 1.45x cheaper", "source": _walks(5),
     "commit": "22afac08d682"},
    {"variant": "exploration 0.15 (the preset)", "base": "tuned", "changed_fields": "", "walks_n": 5,
     "walk_falls": 0, "chosen": True, "source": _walks(5), "commit": "22afac08d682"},
    {"variant": "exploration 0.2", "base": "tuned", "changed_fields": "exploration=0.2", "walks_n": 5,
     "walk_falls": 1, "source": _walks(5), "commit": "22afac08d682"},
    {"variant": "no noise on the first knot", "base": "tuned", "changed_fields": "perturb_first_knot=False",
     "walks_n": 5, "walk_falls": 5, "notes": "every walk falls within 3 s", "source": _walks(5),
     "commit": "22afac08d682"},
    {"variant": "keep 8 elites, antithetic noise", "base": "tuned",
     "changed_fields": "exploration=0.1; keep_elites=8; antithetic=True", "walks_n": 5, "walk_falls": 5,
     "source": _walks(5), "commit": "22afac08d682"},
    # Against the 150 N pushes: the 9 trials tuned() misses.
    {"variant": "the preset", "base": "tuned", "changed_fields": "", "push_n": 9, "push_falls": 3,
     "source": _PUSH9, "commit": "0ec01c29bb6f"},
    {"variant": "velocity weight 3", "base": "tuned", "changed_fields": "cost.velocity.weight=3", "push_n": 9,
     "push_falls": 3, "source": _PUSH9, "commit": "0ec01c29bb6f"},
    {"variant": "balance weight 2", "base": "tuned", "changed_fields": "cost.balance.weight=2", "push_n": 9,
     "push_falls": 3, "notes": "all 3 in seed 2's walk, before its push", "source": _PUSH9,
     "commit": "0ec01c29bb6f"},
    {"variant": "48 candidates", "base": "tuned", "changed_fields": "n_samples=48", "push_n": 9, "push_falls": 3,
     "source": _PUSH9, "commit": "0ec01c29bb6f"},
    {"variant": "64 candidates", "base": "tuned", "changed_fields": "n_samples=64", "push_n": 9, "push_falls": 6,
     "notes": "three are seed 2's walk, which falls at 2.5 s, before its push", "source": _PUSH9,
     "commit": "c5b06623c638"},
    {"variant": "horizon 0.4 s, 5 knots", "base": "tuned", "changed_fields": "horizon_s=0.4; n_knots=5",
     "push_n": 9, "push_falls": 1, "walks_n": 3, "walk_falls": 2, "notes": "the walks fall at about 16 s",
     "source": _PUSH9 + "; " + _walks(3), "commit": "0ec01c29bb6f"},
    {"variant": "horizon 0.4 s, velocity weight 3", "base": "tuned",
     "changed_fields": "horizon_s=0.4; cost.velocity.weight=3", "push_n": 9, "push_falls": 6, "source": _PUSH9,
     "commit": "0ec01c29bb6f"},
    {"variant": "wide exploration 0.3", "base": "tuned", "changed_fields": "wide_exploration=0.3", "push_n": 9,
     "push_falls": 3, "walks_n": 3, "walk_falls": 2, "source": _PUSH9 + "; " + _walks(3), "commit": "0ec01c29bb6f"},
    {"variant": "wide exploration 0.3 beside exploration 0.1", "base": "tuned",
     "changed_fields": "exploration=0.1; wide_exploration=0.3", "push_n": 9, "push_falls": 4, "walks_n": 3,
     "walk_falls": 0, "source": _PUSH9 + "; " + _walks(3), "commit": "0ec01c29bb6f"},
    {"variant": "one cross-entropy iteration (warm start, joint friction)", "base": "refined",
     "changed_fields": _LIGHT, "push_n": 9, "push_falls": 1, "source": _PUSH9, "commit": "c5b06623c638"},
    {"variant": "16 candidates + one iteration", "base": "refined",
     "changed_fields": _LIGHT + "; n_samples=16", "push_n": 9, "push_falls": 3,
     "notes": "tuned()'s compute (32 rollouts); all 3 are seed 1's walk at 3.5 s", "source": _PUSH9,
     "commit": "c5b06623c638"},
    {"variant": "one iteration, replan every 0.02 s", "base": "refined",
     "changed_fields": _LIGHT + "; replan_period_s=0.02", "push_n": 9, "push_falls": 4, "walks_n": 3,
     "walk_falls": 3, "notes": "tuned()'s compute per simulated second", "source": _PUSH9 + "; " + _walks(3),
     "commit": "c5b06623c638"},
    {"variant": "one iteration, 0.015 s planning step", "base": "refined",
     "changed_fields": _LIGHT + "; planning_timestep_s=0.015", "push_n": 9, "push_falls": 1, "push_met_bar": 7,
     "notes": "20 steps a rollout", "source": _PUSH9, "commit": "a4b6b13290b5"},
    {"variant": "one iteration, 0.02 s planning step", "base": "refined",
     "changed_fields": _LIGHT + "; planning_timestep_s=0.02", "walks_n": 1, "walk_falls": 1,
     "notes": "falls in a plain walk at 2.4 s", "source": _walks(1), "commit": "a4b6b13290b5"},
    {"variant": "16 refinement samples, joint friction kept", "base": "refined",
     "changed_fields": "refine_samples=16; planning_frictionloss=True", "push_n": 9, "push_falls": 1,
     "realtime_factor_min": 0.43, "realtime_factor_max": 0.57, "source": _PUSH9, "commit": "e52f26faeaf1"},
    # All 20 pushes, walks and speed.
    {"variant": "the preset", "base": "tuned", "changed_fields": "", "push_n": 20, "push_falls": 3,
     "push_met_bar": 11, "walks_n": 5, "walk_falls": 0, "realtime_factor_min": 0.89, "realtime_factor_max": 0.90,
     "notes": "real-time factor from the same benchmark runs as refined()'s (0.73-0.78 on a slower day)",
     "source": _PUSH20 + "; " + _RTF, "commit": "e52f26faeaf1"},
    {"variant": "the preset", "base": "refined", "changed_fields": "", "push_n": 20, "push_falls": 0,
     "push_met_bar": 20, "walks_n": 10, "walk_falls": 0, "vx_min_mps": 0.484, "vx_max_mps": 0.499,
     "realtime_factor_min": 0.54, "realtime_factor_max": 0.61, "plan_ms_min": 16.0, "plan_ms_max": 17.8,
     "chosen": True, "notes": "walks: seeds 0-9, vy variance 0.0026-0.0043 m^2/s^2, schedule agreement 0.61-0.67; "
     "held-out pushes (seeds 5-9): 2 of 20 fall, 18 meet the bar; longest replan 29.8 ms",
     "source": _PUSH20 + "; " + _RTF, "commit": "e52f26faeaf1"},
    {"variant": "one iteration with warm start and joint friction", "base": "refined", "changed_fields": _LIGHT,
     "push_n": 20, "push_falls": 1, "push_met_bar": 19, "walks_n": 5, "walk_falls": 0, "vx_min_mps": 0.484,
     "vx_max_mps": 0.501, "realtime_factor_min": 0.41, "realtime_factor_max": 0.42, "plan_ms_min": 23.5,
     "plan_ms_max": 23.5, "notes": "the push that falls: +y, seed 4, at 7.7 s; tuned() ran at 0.73-0.78 beside it",
     "source": _PUSH20 + "; " + _RTF, "commit": "c5b06623c638"},
    {"variant": "16 refinement samples", "base": "refined", "changed_fields": "refine_samples=16", "push_n": 20,
     "push_falls": 1, "push_met_bar": 18, "walks_n": 5, "walk_falls": 1, "realtime_factor_min": 0.47,
     "realtime_factor_max": 0.58, "notes": "48 rollouts a replan; falls: -y seed 1 at 5.8 s, walk seed 4 at 13.8 s; "
     "tuned() 0.62-0.66 and the warm-start refinement 0.30-0.33 in the same run", "source": _PUSH20 + "; " + _RTF,
     "commit": "a4b6b13290b5"},
    {"variant": "refine on demand (ratio 2, hold 0.5 s)", "base": "refined",
     "changed_fields": "refine_cost_ratio=2; refine_hold_s=0.5; planning_frictionloss=True", "push_n": 20,
     "push_falls": 2, "push_met_bar": 14, "walks_n": 5, "walk_falls": 1,
     "notes": "refines in 6-21 % of the replans of the walks; falls: walk seed 1 at 9.2 s, -y seed 3, -x seed 0; "
     "the ratio's scale: along a push trial of tuned() the best cost sits at 6-17, 25-30 at a small stumble, "
     "260-600 at a bad one, about 100 under the push (cost trace recorded at 4374104ab87f)",
     "source": _PUSH20, "commit": "028e250c2f5b"},
    # Rollout speed of the planning model.
    {"variant": "cold solver start", "base": "tuned", "changed_fields": "planning_warmstart=False",
     "rollout_batch_ms": 10.0, "base_rollout_batch_ms": 11.3,
     "notes": "2 threads (base 10.8-11.8 ms); one thread 16.9-17.9 ms (base 20.8-21.1); 2.8 instead of 3.9 "
     "Newton iterations per step; after 30 steps positions agree to about 1e-5, velocities to 1e-3",
     "source": _ROLLOUT, "commit": "a4b6b13290b5"},
    {"variant": "no joint friction in the planning model", "base": "tuned",
     "changed_fields": "planning_frictionloss=False", "rollout_batch_ms": 9.3, "base_rollout_batch_ms": 11.8,
     "notes": "2 threads; 6.2 instead of 18.2 constraint rows per step; joints up to 0.09 rad and the trunk "
     "9 mm apart after the 0.3 s horizon", "source": _ROLLOUT, "commit": "4374104ab87f"},
]


# --------------------------------------------------------------------------------------
# go1study.costs.walking(): the contact_schedule term
# --------------------------------------------------------------------------------------
def _cost(variant, base, changed, n, falls, agree, *, fall_s="", commit, **values):
    return {"variant": variant, "planner": base, "changed_fields": changed, "walks_n": n, "walk_falls": falls,
            "fall_times_s": fall_s, "schedule_agreement_min": agree[0], "schedule_agreement_max": agree[1],
            "source": _walks(n) + "; schedule agreement: go1study.metrics.gait_pattern", "commit": commit, **values}


_CS = "cost.contact_schedule.weight={:g}"
COSTS = [
    _cost("walking() as is", "tuned", "", 3, 0, (0.56, 0.58), chosen=True, commit="0ec01c29bb6f"),
    _cost("contact_schedule 0.1", "tuned", _CS.format(0.1), 3, 1, (0.61, 0.62), fall_s="2.6",
          notes="agreement of the two walks that lasted", commit="0ec01c29bb6f"),
    _cost("contact_schedule 0.3", "tuned", _CS.format(0.3), 3, 2, (0.69, 0.70), fall_s="5.4; 8.2",
          commit="0ec01c29bb6f"),
    _cost("contact_schedule 1.0", "tuned", _CS.format(1.0), 3, 1, (0.70, 0.77), fall_s="5.7", commit="0ec01c29bb6f"),
    _cost("contact_schedule 0.3, horizon 0.4 s", "tuned", _CS.format(0.3) + "; horizon_s=0.4", 3, 1, (0.60, 0.64),
          fall_s="8.5", commit="0ec01c29bb6f"),
    _cost("contact_schedule 0.3, 48 candidates", "tuned", _CS.format(0.3) + "; n_samples=48", 3, 1, (0.67, 0.69),
          fall_s="15.1", commit="bac008dd894e"),
    _cost("contact_schedule 1.0, 48 candidates", "tuned", _CS.format(1.0) + "; n_samples=48", 5, 3, (0.75, 0.80),
          fall_s="14.5-19.2", commit="bac008dd894e"),
    _cost("contact_schedule 1.0 with refinement", "refined (warm start, joint friction)", _LIGHT + "; "
          + _CS.format(1.0), 5, 1, (0.875, 0.904), fall_s="19.05", diag_pairs_min=0.79, diag_pairs_max=0.86,
          commit="8ffd6d190813"),
    _cost("contact_schedule 0.5 with refinement", "refined (warm start, joint friction)", _LIGHT + "; "
          + _CS.format(0.5), 5, 0, (0.85, 0.88), diag_pairs_min=0.74, diag_pairs_max=0.81, vx_min_mps=0.503,
          vx_max_mps=0.516, push_n=20, push_falls=2, push_met_bar=16,
          notes="the refinement alone: 1 push falls, 19 meet the bar, agreement 0.64-0.70", commit="8ffd6d190813"),
]
