# ---
# jupyter:
#   jupytext:
#     text_representation:
#       extension: .py
#       format_name: percent
#   kernelspec:
#     display_name: Python (go1study)
#     language: python
#     name: go1study
# ---

# %% [markdown]
# # 02 · Training the PPO walker
#
# **What you will learn.** How the RL side of the study is trained: PPO from stable-baselines3 on
# the env of notebook 01, with named presets — `rl.paper()`, the hyperparameters the paper
# states; `rl.tuned()`, what trains a walking, push-robust policy here; and `rl.longfall()`, the
# study's recipe (`rl.STUDY_RECIPE`): `rl.tuned()` with a stronger heading penalty and a costly
# fall, trained twice as long, with candidate checkpoints judged on tuning seeds by a rule — the
# reward terms that decide the gait, the training loop and its learning curves. Notebook 03
# evaluates the policies through the same closed loop as the MPC.
#
# **How long it takes.** By default the notebook reads the shipped policy
# (`data/policies/ppo_longfall`) and takes seconds. With `RETRAIN = True` it retrains two presets
# from scratch on a 2-core machine: `rl.longfall()` (7.5 million steps, its envs stepped and its
# policy run on both cores) takes about 27 minutes alone (its `meta.json` below records the
# shipped policy's own time), and the checkpoint rule's trials on tuning seeds about 6 minutes
# more; `rl.paper()` (1 million steps, one env, so many small updates) about 17 minutes:
# **about 50 minutes**. A folder that
# already holds a policy trained with the same config is reused. Fast mode (`GO1STUDY_FAST=1`)
# trains `rl.fast()`, 2 048 steps on 2 envs: seconds.

# %% tags=["parameters"]
from go1study import fastmode, rl

#: Train here (True) or read the shipped policy (False). Fast mode trains the tiny rl.fast()
#: preset, which proves the loop and does not walk.
RETRAIN = fastmode.pick(False, True)
#: The presets trained when RETRAIN is set, by name (rl.PRESETS has the others: rl.heading(), a
#: stronger heading penalty, and rl.randomized(), the domain-randomized recipe of notebook 11).
TRAIN_PRESETS = fastmode.pick({"longfall": rl.longfall(), "paper": rl.paper()}, {"fast": rl.fast()})

# %%
import dataclasses
import json

import matplotlib.pyplot as plt
import pandas as pd
import seaborn as sns

from go1study import checkpoints, configdoc, paths, tuning
from go1study.io import config_hash

pd.set_option("display.max_colwidth", 100)
sns.set_theme(style="whitegrid")
SHIPPED = rl.default_policy_dir()
#: Policies trained here: outputs/ in full mode (never data/, which holds the shipped one), the cache in fast mode.
TRAIN_ROOT = fastmode.pick(paths.output_dir() / "policies", paths.cache_dir() / "policies")

# %% [markdown]
# ## Hyperparameters
#
# One frozen dataclass, `rl.PPOConfig`, holds everything that defines a training run. The paper
# states four PPO settings (learning rate, rollout length, clip range, timesteps) and MlpPolicy;
# `rl.paper()` keeps stable-baselines3's defaults for the rest. `rl.tuned()` and `rl.longfall()`
# are ours, and the last column is what the shipped policy in `data/policies/ppo_longfall` was trained with
# (read from its `config.json`).

# %%
PAPER_STATES = {"learning_rate", "n_steps", "clip_range", "total_timesteps"}
shipped_cfg = rl.load_config(SHIPPED)
docs = configdoc.field_docs(rl.PPOConfig)
fields = [f.name for f in dataclasses.fields(rl.PPOConfig) if f.name != "env"]
pd.DataFrame({
    "field": fields,
    "stated by the paper": ["yes" if f in PAPER_STATES else "no (SB3 default)" for f in fields],
    "rl.paper()": [getattr(rl.paper(), f) for f in fields],
    "rl.tuned()": [getattr(rl.tuned(), f) for f in fields],
    "rl.longfall()": [getattr(rl.longfall(), f) for f in fields],
    "shipped policy": [getattr(shipped_cfg, f) for f in fields],
    "doc": [docs[f] for f in fields],
}, dtype=object)

# %% [markdown]
# Both presets train on `go1study/Go1Walk-v0`. `rl.paper()` uses the env's defaults; `rl.tuned()`
# adds random pushes during training, the main lever for push robustness (the paper does not say
# how its policy was made robust). The env settings that differ:

# %%
env_rows = []
for name, cfg in {"paper": rl.paper(), "tuned": rl.tuned(), "shipped": shipped_cfg}.items():
    env = cfg.env
    env_rows.append({"preset": name, "control_dt_s": env.control_dt_s, "action_scale_rad": env.action_scale_rad,
                     "episode_s": env.episode_s, "pushes": env.push.enabled, "push_min_force_n": env.push.min_force_n,
                     "push_max_force_n": env.push.max_force_n, "push_duration_s": env.push.duration_s,
                     "push_interval_s": env.push.interval_s, "physics_step_s": env.model.timestep_s,
                     "kp": env.model.kp})
pd.DataFrame(env_rows).set_index("preset").T

# %% [markdown]
# ## The reward
#
# The reward of each control step is a weighted sum of the terms below, clipped at zero (staying
# alive is always worth something), plus an `alive` bonus on top of the clip, so that surviving a
# push still pays while every other term is clipped away. A failure ends the episode with the
# `termination` penalty. A weight of 0 disables a term. Positive terms reward tracking the command
# (a wide velocity kernel that gets the robot moving and a narrow one, `tracking_fine`, that pays
# for the last few cm/s) and the trot schedule, twice: each foot's height against the schedule
# (`gait`) and each foot's load from its touch sensor (`contact_schedule`: loaded in the stance
# half, unloaded in the swing half). The feet follow the same 2 Hz clock the planner's gait cost
# uses, and the policy sees the clock in its observation. Negative terms penalize vertical
# bouncing, tilting, crouching, heading drift, torque, jerky actions and straying from the home
# pose. The values of the shipped policy, of `rl.tuned()` (`rl.longfall()` raises the heading
# penalty from -1 to -20 and the cost of a fall from 2 to 300) and what each term measures:

# %%
reward = configdoc.config_table(shipped_cfg.env.reward).rename(columns={"value": "shipped policy"})
reward.insert(2, "rl.tuned()", [getattr(rl.tuned().env.reward, f) for f in reward["field"]])
reward

# %% [markdown]
# ## Training
#
# `rl.train(cfg, out_dir)` builds the vectorized env, trains with a progress bar and writes a
# self-describing folder: `model.zip` (the SB3 model), `vecnormalize.pkl` (observation
# statistics, needed to run the policy), `config.json`, `meta.json` (seed, timesteps, wall time,
# versions, git commit) and `learning_curve.csv` (one row per rollout); `rl.POLICY_FILES` lists
# them. The same from a shell: `python -m go1study.rl train --preset longfall --out DIR`.
#
# A config with `checkpoint_timesteps` (as `rl.longfall()`) also saves a full policy folder at each of
# those steps under `DIR/checkpoints/`; `checkpoints.choose(DIR)` then runs every candidate on walks
# and pushes of tuning seeds and keeps the best by the rule of notebook 03 (the shell command runs
# it after training).
#
# `rl.tuned()` and its variants step their 16 envs in two shares at once, one in this process and one in a worker
# process, each share's physics in one `mujoco.rollout` call per control step (`vec_env="batched"`,
# `go1study.batchenv`): the same env as `Go1Walk-v0` to the constraint solver's tolerance. Each
# share's process also runs the policy on its own envs (a numpy copy of the network) for 16 control
# steps at a time (`rollouts="workers"`, `go1study.sampling`), so the two cores do not wait for
# each other on every step: stable-baselines3's own loop asks the policy for all 16 envs in this
# process at every step. The rollout holds what that loop would store; the observation statistics
# the policy normalizes with are refreshed every 16 steps rather than every step.
# `python benchmarks/bench_train.py` times the ways side by side (`--vec-env workers,batched
# --rollouts sb3,workers`).
# A folder that already holds a policy trained with the same config is reused (`tuning.ensure_trained`).

# %%
trained = {}
if RETRAIN:
    for name, cfg in TRAIN_PRESETS.items():
        out, now = tuning.ensure_trained(cfg, TRAIN_ROOT / f"ppo_{name}_{config_hash(cfg)}")
        if cfg.checkpoint_timesteps:
            checkpoints.choose(out)  # the rule on tuning seeds (a no-op when it already chose)
        meta = json.loads((out / "meta.json").read_text())
        trained[name] = out
        print(f"rl.{name}(): {'trained' if now else 'loaded from'} {out}: {meta.get('trained_timesteps', meta['total_timesteps']):,} steps in "
              f"{meta['wall_time_s']:.0f} s ({meta['steps_per_s']:,.0f} steps/s)")
else:
    print(f"RETRAIN is False: reading the shipped policy in {SHIPPED}")

# %% [markdown]
# The shipped policy's own record (`meta.json`):

# %%
shipped_meta = json.loads((SHIPPED / rl.POLICY_FILES["meta"]).read_text())
pd.Series(shipped_meta).to_frame("shipped policy")

# %% [markdown]
# ## Learning curves
#
# Mean episode return (reward summed over an episode, over the last 100 episodes) against
# training steps and wall time. Episodes last at most 20 s (1 000 steps): a rising return means
# longer episodes (fewer falls) and better tracking.

# %%
curves = [pd.read_csv(SHIPPED / rl.POLICY_FILES["curve"]).assign(run=f"shipped (rl.{rl.STUDY_RECIPE}())")]
curves += [pd.read_csv(path / rl.POLICY_FILES["curve"]).assign(run=f"trained here: rl.{name}()")
           for name, path in trained.items()]
curves = pd.concat(curves, ignore_index=True)
curves["wall_min"] = curves["wall_s"] / 60
fig, axes = plt.subplots(1, 2, figsize=(12, 4))
sns.lineplot(data=curves, x="timesteps", y="ep_reward_mean", hue="run", ax=axes[0])
sns.lineplot(data=curves, x="wall_min", y="ep_reward_mean", hue="run", ax=axes[1], legend=False)
axes[0].set(xlabel="environment steps", ylabel="mean episode return", title="PPO learning curves by steps")
axes[1].set(xlabel="wall time (min)", ylabel="mean episode return", title="PPO learning curves by wall time")
fig.tight_layout()
plt.show()

# %% [markdown]
# Notebook 03 runs a policy folder through the closed loop (set its `POLICY_DIR` to one trained
# here to evaluate it instead of the shipped one).
#
# ## Try it
#
# 1. Train `dataclasses.replace(rl.tuned(), env=dataclasses.replace(rl.tuned().env, push=go1env.PushConfig()))`
#    (no pushes during training; `from go1study import env as go1env`). Predict: does the
#    standardized walk change much in notebook 03, and which push directions start to fail?
# 2. Set the `gait` reward weight to 0 (`RewardConfig(gait=0.0)`) and retrain. Without the trot
#    schedule, what gait does PPO find — and what does the knee's share of torque do?
# 3. Halve `total_timesteps` of `rl.tuned()`. Where on the learning curve does the return stop
#    rising, and is the return a good predictor of push survival (see "What was tried" in notebook 03)?

# %% [markdown] tags=["solution"]
# ### Solutions
#
# Each exercise changes one field of the training config; the cell below builds the three
# variants of `rl.tuned()` and, with `RETRAIN` set, trains them (fast mode:
# `rl.fast()`, seconds each; a full-size run takes about 10 minutes each on 2 cores). The measured
# rows of `data/ablations/ppo_recipe.csv` answer what a full run shows:
#
# 1. Without training pushes the walk hardly changes, but pushes fail more often: the recipe's
#    rows with pushes of 0-200 N instead of 100-200 N already fail 6 to 13 of 20 push trials, where
#    the shipped recipe fails none. Pushes during training are what teach the recovery.
# 2. Without the gait term nothing asks for a trot: look at `diag_pairs_*` and the knee's share in
#    notebook 03 for the policy trained here; the recipe table holds no such run (it is the one to
#    train yourself).
# 3. The return flattens well before the end, but push survival keeps changing: 3e6 steps fail 2
#    of 20 pushes, the shipped 3.75e6 none, 4.5e6 and 5e6 one each. The return is a poor predictor
#    of push survival; hence the push trials in notebook 03.

# %% tags=["solution"]
from go1study import ablations
from go1study import env as go1env

base = fastmode.pick(rl.tuned(), rl.fast())
variants = {
    "no training pushes": dataclasses.replace(base, env=dataclasses.replace(base.env, push=go1env.PushConfig())),
    "gait weight 0": dataclasses.replace(
        base, env=dataclasses.replace(base.env, reward=dataclasses.replace(base.env.reward, gait=0.0))),
    "half the steps": dataclasses.replace(base, total_timesteps=base.total_timesteps // 2),
}
solution_runs = {}
if RETRAIN:
    for label, cfg in variants.items():
        out, _ = tuning.ensure_trained(cfg, TRAIN_ROOT / f"ppo_variant_{config_hash(cfg)}")
        curve = pd.read_csv(out / rl.POLICY_FILES["curve"])
        solution_runs[label] = {"steps": int(curve["timesteps"].iloc[-1]), "last mean return": curve["ep_reward_mean"].iloc[-1],
                                "folder (POLICY_DIR in notebook 03)": str(out)}
display(pd.DataFrame(solution_runs).T)
recipe = ablations.read("ppo_recipe")
recipe[recipe["variant"].str.contains("pushes 0-200|the preset at")][
    ["variant", "total_timesteps", "walk_falls", "push_n", "push_falls", "push_met_bar"]]
