# ---
# jupyter:
#   jupytext:
#     text_representation:
#       extension: .py
#       format_name: percent
#       format_version: '1.3'
#       jupytext_version: 1.19.7
#   kernelspec:
#     display_name: Python 3
#     language: python
#     name: python3
# ---

# %% [markdown]
# # 06 · How reliably the MPC walks, and what compute buys
#
# **What you will learn.** Why a predictive-sampling planner falls on a long walk, read from the
# second before each fall: which feet were on the ground against the trot schedule, what the
# winning plan predicted against what then happened, and which part of the robot touched the
# ground. How much MuJoCo MPC really plans between two physics steps, and how the study emulates
# that in simulated time (rounds of predictive sampling per replan). And the MPC's counterpart of
# a learning curve: falls and tracking against the planner's compute. The study's MPC is chosen
# here, and its reliability bars are checked on the evaluation seeds.
#
# **How long it takes.** By default the notebook reads the tables that `python -m
# go1study.reliability curve` and `... bars` wrote (`data/ablations/mpc_compute.csv` on tuning
# seeds and `data/results/mpc_reliability.csv` on evaluation seeds, and the feet on the ground
# at each push's start that `... feet` wrote to `data/ablations/mpc_push_feet.csv`), reruns one
# recorded fall, three 20 s walks and, in the worked answers, a few walks: 6 minutes on 2 cores in
# full mode (361 s measured alone). `RERUN = True` repeats the sweeps (cached trial by trial, so
# an interrupted run resumes): about 2 hours on 2 cores. Fast mode (`GO1STUDY_FAST=1`) runs the same code on trials a second or two long.

# %% tags=["parameters"]
from go1study import fastmode, seeds

FAST = fastmode.is_fast()
#: Rerun the sweeps instead of reading the shipped tables (fast mode always runs its tiny ones).
RERUN = fastmode.pick(False, True)
#: The fall looked at in detail: the planner before this notebook's changes, on a tuning seed.
FALL_PRESET, FALL_SEED = "tuned", fastmode.pick(1, 0)
#: A fall of the planner with foot placement (the study's before the calf term), on a tuning seed.
CALF_PLANNER, CALF_SEED = "tuned_fp20", fastmode.pick(4, 0)
#: Evaluation seeds of the bars, and tuning seeds of the compute curve.
EVAL_SEEDS = seeds.evaluation_seeds()
CURVE_SEEDS = fastmode.pick((1, 2, 3), (1,))
#: The compute curve's trials: 60 s flat walks and the lateral pushes.
CURVE_CONDITIONS = fastmode.pick(("flat_60s", "push_+y", "push_-y"), ("flat_60s", "push_+y"))
#: Pairs of curve planners whose flat-walk fall rates are put to a test (falls per minute walked).
RATE_PAIRS = fastmode.pick((("tuned_fp20_cc", "tuned_fp20"), ("tuned_fp20_sw", "tuned_fp20"),
                            ("tuned_fp20_sw_v3_hd3_ramp1", "tuned_fp20"), ("tuned_fp20", "tuned")),
                           (("tuned_fp20", "tuned"),))
#: The steady-speed comparison: a flat walk of this length (s) on this tuning seed, read from this time on (s).
STEADY_SEED, STEADY_S, STEADY_AFTER_S = fastmode.pick(7, 0), fastmode.pick(20.0, 1.5), fastmode.pick(5.0, 0.5)
#: Video frame rate and size in pixels (width, height).
VIDEO_FPS = fastmode.pick(25, 5)
VIDEO_SIZE = fastmode.pick((480, 360), (96, 72))

# %%
import dataclasses

import matplotlib.pyplot as plt
import mediapy as media
import numpy as np
import pandas as pd
import seaborn as sns

from go1study import costs, experiments, falls, metrics, planner, reliability, stats
from go1study import model as go1
from go1study import reliability_report as report

pd.set_option("display.max_colwidth", 80)
sns.set_theme(style="whitegrid")
TRIALS = reliability.default_config()

# %% [markdown]
# ## How much MuJoCo MPC plans between two physics steps
#
# MuJoCo MPC plans on its own threads, as fast as the computer allows, while the physics runs in
# real time: its planning loop repeats one *iteration* of predictive sampling (N rollouts of the
# horizon around the current best plan, the best plan itself among them) and the controller
# always uses the newest winner. So the number of iterations per physics step is the planning
# speed (model steps per second across its threads) divided by the steps of one iteration
# (N × horizon steps), times the physics step. With the authors' 10 candidates × 35 steps and a
# 0.01 s physics step:

# %%
rate = report.rollout_rate(planner.paper(), duration_s=fastmode.pick(1.0, 0.2))
speeds = pd.DataFrame({
    "machine": ["this machine (measured, paper() settings)", "desktop, low end", "desktop, high end"],
    "model steps per s": [rate["steps_per_s"], 1e5, 1e6],
})
speeds["iterations per 0.01 s physics step"] = report.mjpc_iterations_per_step(speeds["model steps per s"])
speeds.round(1)

# %% [markdown]
# A multi-core desktop runs some 10⁵–10⁶ Go1 steps per second across its threads, so MuJoCo MPC
# ran roughly **3 to 30 iterations of predictive sampling per physics step** on the authors'
# machine; about 10 is the middle of that range (in geometric terms), and that is the value the
# study takes as "the paper's setup". Our planner replans every 0.01 s of *simulated* time, and
# `PlannerConfig.iterations` sets how many rounds of predictive sampling each replan runs, each
# around the previous round's winner (which stays candidate 0). One round per replan is the
# weakest end of MuJoCo MPC's range.

# %% [markdown]
# ## Why the planner fell
#
# The study's planner before this notebook, `planner.tuned()` (32 candidates, one round per
# replan), fell in most 60 s walks on flat ground. Every trial of the reliability study runs with
# the planner recording what it saw and predicted at each replan (`MPCController(record=True)`),
# so each fall is analysed by `go1study.falls`: foot contacts against the trot schedule, the
# winning plan's predicted cost against the cost then incurred over the same horizon, the trunk
# pose the plan predicted at the end of its horizon against where the trunk really was, and which
# geom touched. `falls.classify` gives one cause per fall with fixed thresholds:

# %%
print(falls.classify.__doc__)
falls.RULES

# %% [markdown]
# The sweep below ran `tuned()` on three tuning seeds with the recorder on; its falls, with the
# features each cause was read from:

# %%
if RERUN:
    curve_trials = reliability.sweep(report.curve_planners(), CURVE_CONDITIONS, CURVE_SEEDS, cfg=TRIALS)
else:
    curve_trials = report.read_compute_table()
before = curve_trials[(curve_trials["planner"] == "tuned") & (curve_trials["condition"] == "flat_60s")]
before[["seed", "failed", "failure_time_s", "fall_cause", "fall_geom_body", "fall_hind_stance", "fall_front_stance",
        "fall_heading_change_deg", "fall_warning_lead_s", "fall_peak_replay_tilt_rad", "fall_leg_contact_before_fall",
        "leg_contact_fraction", "mean_vx_mps"]]

# %% [markdown]
# Two things stand out. The legs touch each other in the simulation (a hind foot against a front
# calf, the two hind calves together) in a share of all replans, not only before a fall, while
# the planning model, which keeps only the feet's contacts to be cheap, lets them pass through
# each other. And given the very actions that were applied, the planning model drifts from the
# simulation within one horizon. `planning_model_errors` replays those actions from the recorded
# states on candidate planning models:

# %%
fall = reliability.recorded_trial(planner.PRESETS[FALL_PRESET](), "flat_60s", FALL_SEED, TRIALS,
                                  stop_on_failure=True)
errors = report.planning_model_errors(fall, planner.PRESETS[FALL_PRESET]())
print(f"legs touching each other in {100 * errors.attrs['leg_contact_fraction']:.1f} % of the replans; "
      f"errors after one {errors.attrs['horizon_s']} s horizon:")
errors.round(2)

# %% [markdown]
# That run is one of the falls of the table above, rerun with the recorder on (the simulation is
# deterministic, so it falls at the same instant):

# %%
if fall.fall is None:
    print(f"{FALL_PRESET} seed {FALL_SEED}: no fall in {fall.trajectory.meta['sim_time_s']:.1f} s")
else:
    print(f"{FALL_PRESET} seed {FALL_SEED}: fell at {fall.fall['failure_time_s']:.2f} s, cause: {fall.cause}")
    display(pd.Series(fall.fall).to_frame("value"))
    falls.plot_fall(fall.trajectory.frame, fall.plan_log, fall.fall)
    plt.show()

# %%
if fall.fall is not None:
    t_end = fall.fall["failure_time_s"]
    frames = experiments.video(fall.trajectory, fps=VIDEO_FPS, width=VIDEO_SIZE[0], height=VIDEO_SIZE[1],
                               start_s=max(0.0, t_end - 2.0), duration_s=2.2)
    media.show_video(frames, fps=VIDEO_FPS)

# %% [markdown]
# ### A calf on the ground beside a sunken foot
#
# With `foot_placement` in the cost (`tuned_fp20`, the study's planner before the last change
# below), most falls left were classed `unforeseen` or `model_mismatch` at small roll and pitch, and
# the geom that touched was a lower calf. `falls.calf_log` reads, from the recorded true states,
# how close each lower calf's capsule came to the ground, how far each foot had sunk into it, and
# what the cost's `shin_clearance` term measured (a point higher up the shank, above the *lowest
# foot's* bottom) in the last second of one such fall:

# %%
calf_fall = reliability.recorded_trial(report.curve_planners()[CALF_PLANNER], "flat_60s", CALF_SEED, TRIALS,
                                       stop_on_failure=True)
calf = falls.calf_log(calf_fall.records, calf_fall.scenario.model, go1.Layout(go1.make_model(calf_fall.scenario.scene)))
if calf_fall.fall is None:
    print(f"{CALF_PLANNER} seed {CALF_SEED}: no fall in {calf_fall.trajectory.meta['sim_time_s']:.1f} s")
else:
    t_fall = calf_fall.fall["failure_time_s"]
    leg = str(calf_fall.fall["geom_body"]).split("_")[0]
    print(f"{CALF_PLANNER} seed {CALF_SEED}: fell at {t_fall:.2f} s, {calf_fall.fall['geom_body']} on the ground")
    last = calf[(calf["t"] >= t_fall - 1.0) & (calf["leg"] == leg)]
    fig, axes = plt.subplots(1, 3, figsize=(15, 3.5), sharex=True)
    for ax, col, label in zip(axes, ["calf_bottom_m", "foot_sink_m", "shin_above_lowest_foot_m"],
                              ["lower calf's bottom above the ground (cm)", "foot sunk into the ground (cm)",
                               "what shin_clearance measures (cm)"]):
        ax.plot(last["t"], 100 * last[col])
        ax.set_xlabel("time (s)")
        ax.set_ylabel(label)
    axes[0].axhline(0.0, color="0.3", lw=1)
    axes[2].axhline(100 * costs.CostParams().shin_clearance_m, color="C3", lw=1, ls="--")
    fig.suptitle(f"The {leg} leg in the second before the fall")
    fig.tight_layout()
    plt.show()
    display(calf[(calf["t"] >= t_fall - 0.05)].round(3))

# %% [markdown]
# The foot hit the ground fast enough to sink centimetres into it within one 0.01 s step (the
# contact acts only once the sphere is inside the floor), and the leg was stretched far from
# vertical, so the lower calf, which ends 4 cm above the foot's centre, lay on the ground: the
# paper's failure. The planning model keeps only the feet's contacts, so the calf's contact
# costs nothing there, and the one term that could see it measured from the lowest foot, which
# had sunk too. `calf_clearance` measures the calf's bottom from the terrain under it (the
# heightfield on uneven ground) and costs it within 3 cm. The `_cc` planners of the curve below
# add it, the study's planner among them; because the walker with the stride held in was slower
# than the command, `_cc_v2` also weighs the velocity term twice and `_cc_cold_vi` (the study's)
# adds integral action on the speed instead.

# %% [markdown]
# ## Falls against compute
#
# The sweep behind the study's choice runs on tuning seeds: 60 s walks on flat ground and the
# 150 N pushes along +y and −y (where the study's MPC falls most) for `paper()`-style planners
# (the authors' 10 candidates and cost) and `tuned()`-style ones (32 candidates and the walking
# cost), each at several rounds per replan, and the cost changes that the fall analysis pointed to
# (the suffixes are listed in `report.curve_planners`' help, printed below). Compute is counted as rollouts per simulated second (candidates ×
# rounds per replan ÷ replan period); the real-time factor is what each costs on this machine.

# %%
print(report.curve_planners.__doc__)
report.falls_by_condition(curve_trials)[["planner", "condition", "falls_k_of_n", "causes", "mean_vx_mps",
                                              "realtime_factor"]]

# %%
curve = report.compute_curve(curve_trials)
# The trials' own real-time factors were measured while many trials shared the cores: measure each
# planner's speed here instead, alone, on a short walk with every core.
planners = report.curve_planners()
curve["realtime_factor"] = [report.rollout_rate(planners[p], duration_s=fastmode.pick(1.0, 0.2))["realtime_factor"]
                            if p in planners else np.nan for p in curve["planner"]]
curve["family"] = np.where(curve["planner"].str.startswith("paper"), "paper()-style", "tuned()-style")
curve["fell"] = curve["walk_falls"] / curve["walks"]
curve["push_fell"] = curve["push_falls"] / curve["pushes"].where(curve["pushes"] > 0)
fig, axes = plt.subplots(1, 4, figsize=(18, 4))
for ax, y in zip(axes, ["fell", "push_fell", "vx_rms_error_mps", "realtime_factor"]):
    sns.scatterplot(data=curve, x="rollouts_per_s", y=y, hue="family", style="family", s=80, ax=ax,
                    legend=ax is axes[0])
for ax, label in zip(axes, ["share of 60 s walks that fell", "share of lateral 150 N pushes that fell",
                            "RMS vx error of the walks that held (m/s)", "real-time factor on this machine (alone)"]):
    ax.set_xscale("log")
    ax.set_xlabel("rollouts per simulated second")
    ax.set_ylabel(label)
for _, r in curve.iterrows():
    axes[0].annotate(r["planner"], (r["rollouts_per_s"], r["fell"]), fontsize=7, xytext=(3, 3),
                     textcoords="offset points")
axes[3].axhline(1.0, color="0.5", lw=1, ls="--")
fig.suptitle(f"Falls, tracking and speed against the planner's compute (tuning seeds {list(CURVE_SEEDS)})")
fig.tight_layout()
plt.show()

# %% [markdown]
# How often the legs touched each other, and how far the planning model drifted from the
# simulation, for each planner of the curve:

# %%
curve_trials[curve_trials["condition"] == "flat_60s"].groupby("planner", sort=False).agg(
    walks=("seed", "size"), fell=("failed", "sum"), leg_contact_share=("leg_contact_fraction", "mean"),
    replay_tilt_p90_rad=("replay_tilt_error_p90_rad", "mean"), mean_vx_mps=("mean_vx_mps", "mean"),
).round(3)

# %% [markdown]
# A walk ends at its fall, so the time walked differs between planners, and some planners of the
# curve walked more tuning seeds than the curve's three: the fair measure is **falls per minute
# walked**, with Garwood's exact interval, and two planners are compared with the Poisson E-test
# (`stats.compare_fall_rates`):

# %%
curve[["planner", "walks", "walk_falls", "walk_min", "falls_per_min", "falls_per_min_low",
       "falls_per_min_high", "pushes", "push_falls", "pushes_back"]].round(3)

# %%
pd.DataFrame([{"a": a, "b": b, **dataclasses.asdict(report.compare_walk_falls(curve_trials, a, b))}
              for a, b in RATE_PAIRS])[["a", "b", "test_name", "diff", "ci_low", "ci_high", "p_value", "n_a", "n_b",
                                        "note"]].round(3)

# %% [markdown]
# What the sweep says, read from the tables above:
#
# * **Compute alone does not make the walker reliable.** More rounds per replan move the falls of
#   `tuned()` (and `paper()` still falls within seconds at ten rounds, the middle of MuJoCo MPC's
#   range): the search is not what is missing. Two rounds with a heavier velocity weight
#   (`tuned_fp20_v3_it2`) track the command best of all, and still fall in every long walk.
# * **A perfect planning model does not either.** `tuned_exact` plans in the simulation's own
#   model (every collision, the elliptic cone; its replay error is zero) and still falls: the
#   model's mismatch is real but not the cause of the falls.
# * **The legs striking each other is.** Every planner that walks with the walking cost lets its
#   legs touch in a share of its replans (more when it plans with every collision, because then
#   the contact costs it nothing). The `foot_placement` term, which keeps each foot near its place
#   under the hip, cuts those contacts several-fold; it is what the study's planner adds. Its price
#   is speed: with the stride limited to the tolerance the walker is slower than the command, and
#   asking for speed with a heavier velocity weight brings the falls back (`tuned_fp20_v2`, `_v3`)
#   unless the horizon grows with it (`_v3_h4`, at about three quarters of the speed).
# * **Lateral pushes want room to step.** The variants that let a pushed robot step wide, by
#   Raibert's rule (`_raibert`) or by looking further ahead (`_v3_h4`), held every lateral push of
#   the curve where `tuned_fp20` (then the study's planner) fell in half of them; neither walks every
#   long walk, and three tuning seeds are too few to choose between them: they are the next
#   candidates for the evaluation seeds, not the study's planner yet. A first-second ramp of the
#   velocity goal (`_ramp1`) removes the start-up fall of seed 3 and nothing else.
# * **Three seeds rank nothing.** The planner with foot placement (`tuned_fp20`) and `_sw`, which adds
#   `stance_width` (the left and right feet kept 18 cm apart: in the falls of `tuned_fp20` on the
#   evaluation seeds the two hind or the two front feet struck each other), each walked 19 tuning
#   seeds. `_sw` ends the feet's strikes and looked better on seeds 1–6 (2 falls against 4), yet
#   over the 19 seeds it fell in 10 walks against 7: no better (the E-test above). The study's
#   planner falls about once per two minutes walked, 0.47 per minute [0.19, 0.98]; the bar of no
#   fall in ten 60 s walks needs a rate several times lower. `_sw_v3_hd3_ramp1` (velocity and
#   heading weighed 3 times, a 1 s ramp) and the same over 0.4 s (`_h4`) walked 6 tuning seeds
#   each: they track the command better, and their fall rates' intervals overlap
#   `tuned_fp20`'s. None of these changes is the study's planner.
# * **A calf on the ground beside a sunken foot was most of the rest.** `_cc` adds
#   `calf_clearance` (the section above) and nothing else: on tuning seeds 1–6 none of its 6 walks
#   and none of its 12 lateral pushes fell, where `tuned_fp20` fell in 4 of the same 6 walks
#   (seeds 3–6) and in 3 of its 6 pushes (seeds 1–3). Its walks are a little slower than the
#   command (mean vx about 0.45 m/s); `_cc_v2` asks for speed with the velocity term weighed twice,
#   tracks better (about 0.48) and falls again (1 of 6 walks, 3 of 12 pushes). `_cc_sw` adds
#   `stance_width` too: the legs then almost never touch (in under 0.1 % of the replans against
#   about 1.5 %), but it walks slower still (about 0.42–0.43 m/s) and fell in 1 of its 12 pushes.
#   `_cc` was the study's planner until the next change.
# * **Integral action brings the walk up to the command.** `_cc_cold_vi` is `_cc` with two settings
#   more: before each replan the velocity goal becomes the command plus an offset that integrates
#   the measured speed error (gain 1/s, only while the error is under 0.2 m/s, so the start and a
#   push do not wind it up), and the planning model's solver starts cold (the same physics to the
#   solver's tolerance, in fewer solver iterations). On tuning seeds 1–6 none of its 6 walks and
#   none of its 24 pushes (all four directions) fell, and it walked at 0.485–0.496 m/s where `_cc`
#   walked at about 0.45; on tuning seeds 1–40, 1 of its 160 pushes fell. Exploring with 0.1
#   instead of 0.15 (`_e10`) did as well on seeds 1–6 (no falls), and planning without the joints'
#   dry friction (`_nofl`, cheaper rollouts) fell in 7 of its 30 trials, 5 of them on seed 6 at the
#   same instant 3 s in. `_cc_cold_vi` is `planner.oneround()`, the study's planner at one round.
# * **A steadier speed costs falls.** After a push `_cc_cold_vi` had vx back within 0.1 m/s of the
#   command within 2 s (and kept it there) in only 1 of its 24 pushes on seeds 1–6 and 12 of its
#   160 on seeds 1–40 (`pushes_back` in the fall-rate table): its speed wanders even unpushed (the
#   section "How steady the walk's speed is" below). Weighing the velocity term 5 times (`_v5`), or
#   3 times with its norm sharpened to 0.03 m/s (`_v3p03`), steadies the speed and brings 12 and 9
#   of the 24 pushes of seeds 1–6 back in time, but the planner then trades balance for speed:
#   `_v5` fell in 2 of its 6 walks and 5 of its 24 pushes (four with the legs touching), `_v3p03`
#   in 2 of 6 and 7 of 24. Weighing it 3 times with the study's norm (`_v3`), also exploring with
#   0.1 (`_v3_e10`), brings 12 and 13 of the 24 back, and falls in 2 and 1 of the 6 walks and 2
#   and 1 of the 24 pushes. A quadratic velocity term of weight 10 (`_vq10`: about the study's
#   cost up to 0.1 m/s off the goal, 3 times it at 0.5 m/s) was meant to pull harder only after a
#   push; it brought 2 of 24 back and fell in 3 of its 24 pushes. Compute changes the trade:
#   `_v3_e10` with two rounds of predictive sampling per replan (`_v3_e10_it2`, twice the rollouts
#   per second, about 0.2 of real time per one-thread worker) fell in none of its 6 walks and 24
#   pushes and brought 23 of the 24 back within 2 s. It is `planner.study()`, the study's MPC;
#   its bars on the evaluation seeds are below. The same two rounds at the one-round planner's
#   compute do not hold: with 16 candidates a round (`_v3_e10_it2_n16`) none of its 30 trials fell
#   but 18 of its 24 pushes came back within 2 s (median settling 1.1 s against 0.4), and with a
#   replan every 0.02 s (`_v3_e10_it2_rp2`) 4 of its 24 pushes fell and 12 came back, both at
#   0.26–0.42 of real time per one-thread worker. A coarser planning step over the same horizon
#   (`_v3_e10_it2_dt15` and `_dt20`: 0.015 or 0.02 s, two thirds or half the steps per rollout)
#   costs recovery too: 16 and 9 of their 24 pushes came back within 2 s, and one of each fell.
#   So does running the second round only on demand (`_od2`: while the first round's best cost is
#   above twice its running baseline and for 0.5 s after; `_od15h1`: 1.5 times and 1 s, so more
#   often): 15 and 16 of the 24 came back, one `_od2` push fell. The second round at every replan
#   is what brings the pushes back, not the extra search once a push has come. The cheapest
#   reliable setting found plans twice the one-round planner's rollouts.
# * **Neither remedy of the legs' strikes holds the lateral pushes.** On tuning seeds 41–80, where
#   `_cc_cold_vi` fell in 6 of its 80 lateral pushes (most with the legs touching), adding
#   `stance_width` (`_cc_cold_vi_sw`) fell in 5 and Raibert's rule (`_cc_cold_vi_raibert`) in 4;
#   with `stance_width` the legs no longer touched before a fall, and the falls became the
#   planning model's (`model_mismatch`). Differences of one or two falls in 80 rank nothing.
# * **Nor does a trot with all four feet down between the swings.** Pushes that meet the walk on
#   one foot or none fall most often (the section "Tuning seeds against evaluation seeds" below), so
#   `_cc_cold_vi_d60` plans with a schedule whose feet stand 60 % of the cycle instead of half of it
#   (`CostParams.duty_factor`). It walked its 3 tuning-seed walks without a fall and fell in 4 of its
#   80 lateral pushes on seeds 41–80 against `_cc_cold_vi`'s 6; at 65 % (`_d65`) one of its 3
#   walks fell, and its pushes were not run. No better either, by this count. Holding the feet
#   closer to the schedule with the `gait` term weighed twice (`_cc_cold_vi_g300`) did worse: 11
#   of the same 80 lateral pushes fell (its walks were not run).

# %% [markdown]
# ## The study's MPC on the evaluation seeds
#
# `planner.study()` (`_v3_e10_it2` of the curve: two rounds of predictive sampling per replan) is
# the preset the study's comparison notebooks use; `planner.oneround()` (`_cc_cold_vi`, one round)
# was the study's before it. Both are measured on the evaluation seeds 100–109, which no tuning
# run saw: 60 s walks on flat ground, the paper's four 150 N × 0.2 s pushes (push time from the
# seed, 3 s watched after), and 20 s walks on slippery and on uneven ground (each uneven trial on
# a heightfield drawn from its own seed).

# %%
# Fast mode: the same planners with 8 candidates over 0.2 s, as the curve's.
EVAL_PLANNERS = {n: dataclasses.replace(c, n_samples=fastmode.pick(c.n_samples, 8),
                                        horizon_s=fastmode.pick(c.horizon_s, 0.2))
                 for n, c in {"study": planner.study(), "oneround": planner.oneround()}.items()}
if RERUN:
    eval_trials = reliability.sweep(EVAL_PLANNERS, reliability.CONDITIONS, EVAL_SEEDS, cfg=TRIALS)
else:
    eval_trials = experiments.read_results("mpc_reliability")
seeds.check_evaluation_seeds(eval_trials, name="mpc_reliability")
report.falls_by_condition(eval_trials)[["planner", "condition", "falls_k_of_n", "causes", "mean_vx_mps",
                                        "realtime_factor"]]

# %%
pd.concat([report.bars(eval_trials, name, TRIALS).assign(planner=name) for name in EVAL_PLANNERS
           if name in set(eval_trials["planner"])], ignore_index=True)

# %% [markdown]
# The two planners' pushes side by side, each count with Fisher's exact test (`stats.fisher_falls`,
# the difference of the shares with Newcombe's interval): pushes that fell, and pushes whose vx was
# not back within 0.1 m/s of the command within 2 s (a fall counts as not back):

# %%
def _not_back(trials, name):
    p = trials[(trials["planner"] == name) & trials["condition"].isin(reliability.PUSH_CONDITIONS)]
    return int((~p["met_push_bar"].fillna(False).astype(bool)).sum()), len(p)


if {"study", "oneround"} <= set(eval_trials["planner"]):
    print(pd.DataFrame([{"count": what, "a": "study", "b": "oneround", **dataclasses.asdict(stats.fisher_falls(
        *count(eval_trials, "study"), *count(eval_trials, "oneround")))}
        for what, count in (("fell", report.push_falls), ("not back within 2 s", _not_back))])[
        ["count", "a", "b", "test_name", "diff", "ci_low", "ci_high", "p_value", "n_a", "n_b", "note"]].round(4)
        .to_string(index=False))

# %% [markdown]
# What the bars say, read from the tables above. `planner.study()` meets every bar on the
# evaluation seeds: none of its 10 walks of 60 s fell, each walked at 0.498–0.501 m/s after its
# first 2 s; none of its 40 pushes fell, and vx was back within 0.1 m/s of the command within 2 s
# in 39 of them (the bar asks for 38). On slippery ground and on the evaluation heightfields no
# walk fell. The one-round planner walked as well (0.485–0.499 m/s) and fell in 4 of the 40
# pushes (seed 103 along +x, 100 and 108 along +y, 109 along −y; a calf, a hip or the trunk on the
# ground within 0.4 s of the push's end); of the 36 it held, vx was back in time in 4. Between
# the two, the recovery is the clear difference (not back within 2 s: 1 of 40 against 36 of 40,
# Fisher's p ≈ 1e-16); the falls, 0 of 40 against 4 of 40, are not told apart by 40 pushes each
# (p ≈ 0.12, the difference's interval reaching just past zero). The second round per replan costs
# twice the rollouts: about 0.17 of real time per one-thread worker against about 0.4 (the
# `realtime_factor` column), which is the price of the study's MPC.

# %% [markdown]
# ### Tuning seeds against evaluation seeds
#
# The one-round planner's pushes on the tuning seeds of the compute curve (`_cc_cold_vi`:
# the four directions on seeds 1–40, the lateral ones on seeds 1–99) against these, falls as k of
# n with Fisher's exact test (`stats.fisher_falls`), all four directions and the lateral pushes
# alone, then the lateral falls per stretch of 20 seeds with Wilson intervals:

# %%
LATERAL = ("push_+y", "push_-y")
CURVE_STUDY = report.PUSH_FEET_PLANNER  # planner.oneround(), by its name on the compute curve
push_gap = pd.DataFrame([
    {"pushes": name, "a": "evaluation seeds", "b": "tuning seeds", **dataclasses.asdict(stats.fisher_falls(
        *report.push_falls(eval_trials, "oneround", conds), *report.push_falls(curve_trials, CURVE_STUDY, conds)))}
    for name, conds in (("all four", reliability.PUSH_CONDITIONS), ("lateral", LATERAL))])
push_gap[["pushes", "a", "b", "test_name", "diff", "ci_low", "ci_high", "p_value", "n_a", "n_b", "note"]].round(3)

# %%
both = pd.concat([curve_trials[curve_trials["planner"] == CURVE_STUDY].assign(planner="oneround"),
                  eval_trials[eval_trials["planner"] == "oneround"]])
report.falls_by_seed_stretch(both, "oneround", LATERAL).round(3)

# %% [markdown]
# Where a push meets the walk matters. `python -m go1study.reliability feet` walked the same
# planner on each seed up to its push's start, unpushed (the walk up to there is the pushed
# trial's: the planner never sees the push coming), and counted the feet on the ground there
# (`report.feet_at_push`, table `data/ablations/mpc_push_feet.csv`). The lateral falls against
# that count, and the pushes that met the walk on at most one foot against the others:

# %%
if RERUN:
    push_feet = report.feet_at_push(planner.oneround(), sorted(set(eval_trials["seed"])), TRIALS).assign(
        planner=CURVE_STUDY)
else:
    push_feet = pd.read_csv(report.PUSH_FEET_TABLE)
study_feet = push_feet[push_feet["planner"] == CURVE_STUDY]
by_feet = report.falls_by_feet_down(both, study_feet, "oneround", LATERAL)
print(by_feet.round(3).to_string(index=False))
lateral = report.pushes_with_feet(both, study_feet, "oneround", LATERAL)
few = lateral["feet_down"] <= 1
feet_gap = stats.fisher_falls(int(lateral[few]["failed"].sum()), int(few.sum()),
                              int(lateral[~few]["failed"].sum()), int((~few).sum()))
print(pd.DataFrame([{"a": "at most 1 foot down", "b": "2 or more", **dataclasses.asdict(feet_gap)}])[
    ["a", "b", "test_name", "diff", "ci_low", "ci_high", "p_value", "n_a", "n_b", "note"]].round(3).to_string(index=False))
print(lateral[lateral["failed"]][["seed", "condition", "feet_down", "fall_cause"]].to_string(index=False))
study_feet.assign(kind=np.where(study_feet["seed"] >= seeds.FIRST_EVALUATION_SEED, "evaluation", "tuning")).groupby(
    "kind")["feet_down"].value_counts(normalize=True).unstack().round(2)

# %% [markdown]
# What the seeds say, read from the tables above. On the tuning seeds the planner fell in 7 of its
# 278 pushes, on the evaluation seeds in 4 of 40 (Fisher's p ≈ 0.04; the lateral pushes alone, 7 of
# 198 against 3 of 20, p ≈ 0.05). The 1 fall in 160 pushes of tuning seeds 1–40, which looked like
# the planner's rate, came from a good stretch: seeds 41–60 fell in 5 of their 40 lateral pushes,
# about as often as the evaluation seeds, and seeds 81–99 in none of 38. The falls cluster on
# some seeds, and the feet say why in part: a lateral push that met the walk on at most one foot
# fell in 7 of 56, one that met it on two feet or more in 3 of 162 (p ≈ 0.003). The planner's
# trot is loose (on a quarter of the tuning seeds the push met it with at most one foot down,
# where a trot has two), the evaluation seeds drew more of those moments (4 of their 10 push
# starts), and each of their three lateral falls came at one of them. So the gap is mostly
# which moments of the gait the pushes met, and chance; no setting differs between the two kinds
# of seeds. Over both kinds, the planner fell in 10 of 218 lateral pushes: a rate read off one
# stretch of 160 pushes was too optimistic, and the bar's 1 in 40 (over all four directions) is
# not within its reach.

# %% [markdown]
# Does the trot whose feet stand 60 % of the cycle (`_cc_cold_vi_d60` of the curve) put more feet
# down where the pushes land? The share of its push starts by feet down on the tuning seeds it was
# walked on, beside the one-round planner on the same seeds, and its lateral falls by feet down:

# %%
D60 = "tuned_fp20_cc_cold_vi_d60"
d60_feet = push_feet[push_feet["planner"] == D60]
if len(d60_feet):
    same_seeds = push_feet[push_feet["seed"].isin(d60_feet["seed"]) & push_feet["planner"].isin([CURVE_STUDY, D60])]
    print(same_seeds.groupby("planner")["feet_down"].value_counts(normalize=True).unstack(fill_value=0).round(2))
    print(report.falls_by_feet_down(curve_trials, d60_feet, D60, LATERAL).round(3).to_string(index=False))
else:
    print(f"no walks of {D60} in the feet table: `python -m go1study.reliability feet --planners {D60}` writes them")

# %% [markdown]
# Read from the two tables above: planned to a 60 % schedule, the walk met more of the pushes on
# three or four feet (about 27 % of the push starts against 14 %), but about as many on one foot
# or none (about a third, as before); its four lateral falls came on one foot (two of them), on
# two and on three, too few to say more. The schedule in the cost is not the gait the planner
# walks: its feet leave the ground and land off the schedule, and a longer stance in the schedule
# does not remove the moments on one foot.

# %% [markdown]
# ### How steady the walk's speed is
#
# The recovery bar asks that vx, smoothed over 0.2 s, be back within 0.1 m/s of the command 2 s
# after the push and stay there. A walk that leaves that band with no push at all cannot meet it.
# Here the one-round planner (`planner.oneround()`), its variant with the velocity term weighed 5
# times (`_v5` of the curve), the study's MPC (two rounds) and the study's RL (policy 0) walk the
# same unpushed flat walk on a tuning seed: the smoothed vx
# against the band, its spread, the share of the time inside the band and the share of the raw
# speed's variance below the trot's cadence (`report.speed_steadiness`).

# %%
steady_scenario = dataclasses.replace(reliability.scenario("flat_60s", STEADY_SEED, TRIALS), duration_s=STEADY_S)
one_cfg = planner.oneround()
one_v5 = dataclasses.replace(one_cfg, cost=one_cfg.cost.with_weight("velocity", 5.0))
steady_specs = [experiments.mpc(one_cfg, "MPC, one round"), experiments.mpc(one_v5, "MPC, one round, velocity x5"),
                experiments.mpc(planner.study(), "MPC (study: two rounds)"),
                experiments.ppo(experiments.policy_folder("tuned", 0), "RL (tuned)")]
steady_runs = experiments.run_many([(spec, steady_scenario) for spec in steady_specs], progress=True,
                                   desc="steady walks")
print(pd.DataFrame([{"controller": spec.label, "failed": traj.failed,
                     **report.speed_steadiness(traj.frame, TRIALS, after_s=STEADY_AFTER_S)}
                    for spec, traj in zip(steady_specs, steady_runs)]).round(3).to_string(index=False))
fig, ax = plt.subplots(figsize=(11, 3.5))
for spec, traj in zip(steady_specs, steady_runs):
    f = traj.frame
    ax.plot(f["t"], metrics.trailing_mean(f["t"].to_numpy(), f["vx"].to_numpy(), 0.2), lw=1, label=spec.label)
ax.axhspan(TRIALS.command_vx_mps - TRIALS.back_band_mps, TRIALS.command_vx_mps + TRIALS.back_band_mps,
           color="0.85", zorder=0, label="the recovery bar's band")
ax.axvline(STEADY_AFTER_S, color="0.5", lw=1, ls=":")
ax.set_xlabel("time (s)")
ax.set_ylabel("vx, 0.2 s trailing mean (m/s)")
ax.set_title(f"An unpushed flat walk, tuning seed {STEADY_SEED}")
ax.legend(loc="lower right")
plt.show()

# %% [markdown]
# What the walk shows, read from the table and the plot above: unpushed, the one-round planner keeps
# its smoothed vx within the band only about 70 % of the time (standard deviation about 0.10 m/s),
# and most of its raw vx's variance lies below the trot's 2 Hz cadence (`slow_share`): a wander
# over strides, not the oscillation within one, with now and then a stumble that nearly stops it
# for a few tenths of a second (the dips to 0.1–0.2 m/s in the plot). The RL policy (`rl.tuned()`,
# training seed 0) stays inside the band the whole walk (about 0.01 m/s), its variance at the
# cadence and above. A push comes on
# top of that wander, so the 2 s recovery bar measures the MPC's speed regulation as much as its
# recovery. Weighing the velocity term 5 times steadies the speed (about 0.04 m/s, inside the band
# about 99 % of the time), but the compute curve above shows its price: more falls in the long
# walks and the pushes. The study's MPC, two rounds with the velocity term weighed 3 times, keeps
# the band about 97 % of the walk (about 0.04 m/s), less than half of its variance below the
# cadence: nearly as steady as that variant, without its falls (the bars above).

# %% [markdown]
# ## Try it
#
# 1. Rerun the detailed fall with `FALL_PRESET = "study"`: does the same seed still fall, and if
#    not, how do the hind feet's stance fractions compare with `tuned()`'s?
# 2. Give `planner.paper()` ten rounds per replan (`dataclasses.replace(planner.paper(),
#    iterations=10)`), the middle of MuJoCo MPC's range: predict whether the authors' cost, which
#    has no gait term, walks for 60 s.
# 3. Halve the one-round planner's candidates (`planner.oneround()`) and double its rounds (the
#    same rollouts per second):
#    predict which of the two spends its compute better, then run one 60 s walk of each with
#    `reliability.sweep`.

# %% [markdown] tags=["solution"]
# ### Solutions
#
# 1. The study planner's foot-placement term keeps the feet within 8 cm of their place under the
#    hips, so the hind feet cannot trail far behind; compare the stance fractions of the two
#    planners over the same seconds of the same walk (and whether it falls at all).
# 2. Ten rounds per replan still fall within seconds: the authors' cost has no gait or height
#    term, and more search around a cost that does not describe walking only finds a better way to
#    lunge. The compute curve's `paper_it10` rows are this experiment on three seeds.
# 3. Same rollouts per second, spent differently: one round of 32 explores more directions, two
#    rounds of 16 refine around the winner. Compare falls and tracking below.

# %% tags=["solution"]
mine = reliability.recorded_trial(planner.study(), "flat_60s", FALL_SEED, TRIALS, stop_on_failure=True)
# The same seconds of both walks: the five before tuned()'s fall (or the shorter walk's end).
t_end = min(fall.trajectory.frame["t"].iloc[-1], mine.trajectory.frame["t"].iloc[-1])
window = (max(0.0, t_end - 5.0), t_end)
pd.DataFrame({
    "tuned": falls.gait_window(fall.trajectory.frame, *window),
    "study": falls.gait_window(mine.trajectory.frame, *window),
}).round(2).assign(window=f"{window[0]:.1f}-{window[1]:.1f} s")

# %% tags=["solution"]
ten = dataclasses.replace(planner.paper(), iterations=10)
reliability.sweep({"paper, 10 rounds": ten}, ("flat_60s",), CURVE_SEEDS[:1], cfg=TRIALS)[
    ["planner", "seed", "failed", "failure_time_s", "fall_cause", "realtime_factor"]]

# %% tags=["solution"]
base = planner.oneround()
short = dataclasses.replace(TRIALS, walk_s=min(TRIALS.walk_s, 20.0))
split = {"32 x 1 round": base, "16 x 2 rounds": dataclasses.replace(base, n_samples=16, iterations=2)}
reliability.sweep(split, ("flat_60s",), CURVE_SEEDS[:1], cfg=short)[
    ["planner", "seed", "failed", "failure_time_s", "mean_vx_mps", "vx_rms_error_mps", "rollouts_per_s",
     "realtime_factor"]]
