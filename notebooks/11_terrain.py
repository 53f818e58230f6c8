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
# # 11 · Slippery and uneven ground
#
# **What you will learn.** How the two controllers cope with ground they were not designed for: a
# slippery floor (foot friction 0.2 instead of 0.6) and uneven terrain (a seeded fractal
# heightfield). The paper tested only RL, trained on the standard floor: on the slippery floor it
# travelled a shorter distance, accelerated slowly and did not reach 0.5 m/s; on uneven terrain it
# travelled even less and its x and y fluctuated. We run both controllers. Note the asymmetry: the
# planner's internal model contains the same ground (its friction and heightfield), while the
# policy only ever saw the flat floor.
#
# **How long it takes.** On a 2-core machine, with `GO1STUDY_EXECUTOR=processes` (two trials at a
# time): 3 scenes × 10 evaluation seeds × 20 s per controller; the flat walks are those of notebook
# 07 and come from the cache if it ran. PPO (about 30× real time) needs about 20 s per policy; the
# study's MPC runs at about 0.2× real time per worker, so the terrain table took **about 30
# minutes** from an empty cache (measured). The domain-randomization section adds the reliability
# study's 20 s slippery and uneven walks for every shipped policy and the MPC, about 17 minutes
# more (an estimate: 20 MPC walks at that speed). A rerun with those trials cached took 765 s
# (measured), most of it the videos and the "Try it" solutions' new walks.
# Fast mode (`GO1STUDY_FAST=1`): 1 seed × 2 s, a smaller planner.

# %% tags=["parameters"]
from go1study import experiments, fastmode, reliability, rl, seeds
from go1study import model as go1

#: The walks (seeds, length, start-up), the foot friction of the slippery floor (the authors used
#: 0.1 to 0.3) and the height of the uneven terrain's bumps, peak to valley (m).
CONFIG = fastmode.pick(experiments.TerrainConfig.paper(), experiments.TerrainConfig.fast())
#: The grounds, by name (CONFIG.scenes(): flat, slippery, uneven).
SCENES = CONFIG.scenes()
#: The planner: go1study.planner.study(), or go1study.planner.fast() in fast mode.
MPC_PLANNER = experiments.study_planner()
#: Images and videos: size in pixels, frame rate and simulated seconds shown.
VIDEO = fastmode.pick(experiments.VideoConfig(duration_s=5.0), experiments.VideoConfig.fast())
#: Domain randomization: the trials (the reliability study's 20 s slippery and uneven walks, each
#: seed on a heightfield of its own), their seeds, and the shipped policies of the two recipes.
GROUND_TRIALS = fastmode.pick(reliability.ReliabilityConfig.paper(), reliability.ReliabilityConfig.fast())
GROUND_SEEDS = seeds.evaluation_seeds()
RECIPES = (rl.STUDY_RECIPE, "randomized")

# %%
import dataclasses  # noqa: F401  (the "Try it" exercises use it)
import functools

import matplotlib.pyplot as plt
import mediapy as media
import mujoco
import pandas as pd
import seaborn as sns

from go1study import render

sns.set_theme(style="whitegrid")
CONTROLLERS = experiments.study_controllers(MPC_PLANNER)
WALK = CONFIG.walk
width, height = VIDEO.size

# %% [markdown]
# ## The three grounds
#
# Each scene with the robot in its home pose, from the follow camera, and its settings:

# %%
images = {}
for name, scene in SCENES.items():
    scene_model = go1.make_model(scene)
    scene_data = mujoco.MjData(scene_model)
    go1.reset_to_home(scene_model, scene_data)
    images[name] = render.render_state(scene_model, scene_data, width=width, height=height)
media.show_images(images)
pd.DataFrame([vars(s) for s in SCENES.values()]).set_index("name")

# %% [markdown]
# ## Run
#
# The standardized walk on each ground, for every seed; one summary row per trial (see
# `experiments.walk_summary`). `distance_m` is the net horizontal displacement of the CoM over the
# whole walk; `mean_vx_mps` and `vy_variance` leave out the first `CONFIG.walk.warmup_s` seconds.

# %%
scenarios = [experiments.walk_scenario(seed, duration_s=WALK.duration_s, command_vx_mps=WALK.command_vx_mps,
                                       scene=scene)
             for scene in SCENES.values() for seed in WALK.seeds]
trajectories = []
trials = experiments.sweep(CONTROLLERS, scenarios, keep=trajectories,
                           summarize=functools.partial(experiments.walk_summary, after_s=WALK.warmup_s))
path = experiments.write_results("terrain", trials, config=CONFIG, controllers=CONTROLLERS, extra={"scenes": SCENES})
print(f"wrote {len(trials)} trials to {path}")
trials[["controller", "policy_seed", "scene", "seed", "failed", "failure_time_s", "distance_m", "mean_vx_mps", "vy_variance",
        "yaw_drift_deg"]].round(3)

# %% [markdown]
# ## Across seeds
#
# Mean ± standard deviation over seeds, and the number of trials with a failure (a non-foot part
# of the robot touched the ground at some point). The paper's statements are qualitative (RL only):
# shorter distance on slippery than on flat, even shorter on uneven, and more x/y fluctuation.

# %%
labels = experiments.labels(CONTROLLERS)
summary = experiments.summary_table(trials, ["distance_m", "mean_vx_mps", "vy_variance", "yaw_drift_deg"],
                                    by=["scene", "controller"], order={"scene": list(SCENES), "controller": labels})
summary["failures"] = trials.groupby(["scene", "controller"])["failed"].sum()
summary["paper (RL only)"] = [{"flat": "reference", "slippery": "shorter distance, < 0.5 m/s",
                               "uneven": "even shorter, x/y fluctuate"}[s] if c == "RL" else "not tested"
                              for s, c in summary.index]
summary

# %% [markdown]
# The RL rows pool the three trained policies of the study's recipe; per policy (training seed):

# %%
experiments.per_policy_table(trials, ["distance_m", "mean_vx_mps", "vy_variance"], by=["scene"],
                             sums={"failures": "failed"})

# %%
colours = experiments.palette(labels)
fig, ax = plt.subplots(figsize=(8, 4))
sns.barplot(data=trials, x="scene", y="distance_m", hue="controller", order=list(SCENES), palette=colours,
            errorbar="sd", capsize=0.1, ax=ax)
ax.axhline(WALK.command_vx_mps * WALK.duration_s, color="k", linestyle="--",
           label=f"{WALK.command_vx_mps:g} m/s × {WALK.duration_s:g} s")
ax.set(xlabel="ground", ylabel="distance travelled (m)", title=f"Distance in a {WALK.duration_s:g} s walk per ground "
       "(mean ± std over seeds)")
ax.legend(fontsize="small")
plt.show()

# %% [markdown]
# ## Over time
#
# Position and velocity of the CoM on each ground (mean over seeds, band: one standard deviation).
# The dashed line is the commanded 0.5 m/s.

# %%
long = experiments.timeseries(trajectories, ["x", "y", "vx", "vy"])
fig, axes = plt.subplots(3, len(SCENES), figsize=(5 * len(SCENES), 9), sharex=True, sharey="row", squeeze=False)
for j, name in enumerate(SCENES):
    part = long[long["scene"] == name]
    for i, (col, ylabel) in enumerate([("x", "CoM x (m)"), ("vx", "CoM vx (m/s)"), ("vy", "CoM vy (m/s)")]):
        ax = axes[i, j]
        sns.lineplot(data=part, x="t", y=col, hue="controller", palette=colours, errorbar="sd", ax=ax,
                     legend=(i == 0 and j == 0))
        if col == "vx":
            ax.axhline(WALK.command_vx_mps, color="k", linestyle="--")
        ax.set(xlabel="time (s)", ylabel=ylabel, title=f"{name}: {ylabel.split(' (')[0]}")
fig.tight_layout()
plt.show()

# %% [markdown]
# ## Videos on the uneven terrain
#
# The first seed of each controller (for RL, the policy of training seed 0), from the end of the start-up.

# %%
start_s = min(WALK.warmup_s, WALK.duration_s - VIDEO.duration_s)
first = {}
for traj in trajectories:
    if traj.meta["scenario"]["scene"]["name"] == "uneven" and traj.meta["seed"] == WALK.seeds[0]:
        first.setdefault(traj.meta["label"], traj)
videos = {label: experiments.video(traj, fps=VIDEO.fps, width=width, height=height, start_s=start_s,
                                   duration_s=VIDEO.duration_s) for label, traj in first.items()}
media.show_videos(videos, fps=VIDEO.fps)

# %% [markdown]
# ## Does domain randomization close the gap?
#
# The paper's conclusion proposes domain randomization for RL's weak generalization; nobody had
# measured it on this comparison. `rl.randomized()` is `rl.tuned()` trained on drawn physics:
# every episode draws foot friction (0.15–1.0), trunk mass (−1 to +2 kg) and centre of mass
# (±3 cm), motor strength (±15 %), servo gains, and in half of the episodes a heightfield from
# seeds no trial walks on (`go1study.randomization`, each range with its reason). Here it walks
# beside the study's RL recipe (every shipped training seed) and the study's MPC on the
# reliability study's grounds: 20 s on the slippery floor (friction 0.2, inside the training
# range) and 20 s on uneven ground, each evaluation seed on a heightfield of its own (never a
# training field). Falls are k of n with Fisher's exact test; distance, speed and lateral-velocity
# variance are compared over the walks that stayed up, with Welch's t.

# %%
from go1study.experiments import grounds, policies

shipped = [d for d in policies.shipped_policies() if policies.recipe_of(d) in RECIPES]
ground_specs = [experiments.ppo(d, label=f"RL ({policies.recipe_of(d)})") for d in shipped]
ground_specs.append(experiments.mpc(MPC_PLANNER, label="MPC"))
print("policies:", ", ".join(d.name for d in shipped))
if not any(policies.recipe_of(d) == "randomized" for d in shipped):
    print("no randomized policy is shipped yet: train one with `python -m go1study.rl train --preset randomized "
          "--out data/policies/ppo_randomized` (about an hour on 2 cores); the comparison below is RL against MPC")
ground = grounds.evaluate(ground_specs, seeds=GROUND_SEEDS, cfg=GROUND_TRIALS)
grounds.summary(ground)

# %% [markdown]
# Each recipe pools its training seeds above; the spread between the seeds of one recipe, falls
# per policy:

# %%
ground.assign(policy_seed=ground["policy_seed"].fillna(-1).astype(int)).pivot_table(
    index=["controller", "policy_seed"], columns="condition", values="failed", aggfunc="sum")

# %%
baseline = f"RL ({rl.STUDY_RECIPE})"
pairs = [("RL (randomized)", baseline), ("RL (randomized)", "MPC"), (baseline, "MPC")]
ground_tests = grounds.comparison(ground, pairs)
ground_tests.round(4)

# %%
fig, ax = plt.subplots(figsize=(8, 4))
sns.barplot(data=ground[~ground["failed"].astype(bool)], x="condition", y="distance_m", hue="controller",
            errorbar=("ci", 95), capsize=0.1, ax=ax)
ax.axhline(GROUND_TRIALS.command_vx_mps * GROUND_TRIALS.terrain_s, color="k", linestyle="--",
           label=f"{GROUND_TRIALS.command_vx_mps:g} m/s × {GROUND_TRIALS.terrain_s:g} s")
ax.set(xlabel="ground", ylabel="distance travelled (m)",
       title="Walks that stayed up: distance per ground (mean, 95 % interval)")
ax.legend(fontsize="small")
plt.show()

# %% [markdown]
# The answer, in words, from the tests above (a difference counts at p < 0.05; "no test" where a
# side has no trials):

# %%
grounds.gap_closed(ground_tests, randomized="RL (randomized)", baseline=baseline, mpc="MPC")

# %% [markdown]
# **What a full run showed**: evaluation seeds 100–109, the study's MPC (`planner.study()`) and
# the three shipped training seeds each of `rl.longfall()` (the study's recipe) and
# `rl.randomized()`. The randomized policies fell in none of their 30 slippery and 30 uneven walks,
# and neither did the MPC in its 10 and 10. The `longfall` policies fell in 5 of 30 slippery walks
# (training seed 1 in 5, the others in none) and in 17 of 30 uneven ones (10, 3 and 4). So
# randomization closes the gap in falls on uneven ground: fewer than `longfall` (Fisher p < 0.001),
# no difference from the MPC shown (p = 1, 0 of 30 against 0 of 10). On the slippery floor the 0
# against 5 of 30 is not a difference shown (p = 0.052). It does not close the gap in walking: on
# uneven ground the randomized walks covered 9.22 m [8.50, 9.94] in 20 s against the MPC's 9.96 m
# (Welch p = 0.046). On the slippery floor they went farther than the MPC, 10.2 m against 9.92 m,
# by running above the command (0.516 m/s). On flat ground the randomized seeds differ under the
# 150 N pushes: 17, 0 and 6 of 40 fall (notebook 03's table), so it is not a recipe for the
# flat-ground bars.

# %% [markdown]
# ## Try it
#
# 1. Make the floor slipperier, `CONFIG = dataclasses.replace(CONFIG, slippery_friction=0.1)`. Predict
#    first: which controller loses more distance, and does the planner's knowledge of the friction help it?
# 2. Double the bumps, `dataclasses.replace(CONFIG, terrain_amplitude_m=0.10)`. At what height do the
#    failures start, and do they come from the trunk or from a leg touching the ground (see
#    `failure_reason` in `trials`)?
# 3. Change the terrain's seed, `SCENES["uneven"] = go1.scene("uneven", terrain_seed=1, ...)`. Is the
#    distance on uneven ground a property of the controller, or of the particular heightfield?

# %% [markdown] tags=["solution"]
# ### Solutions
#
# On the first seed (a full answer runs them all).
#
# 1. The policy was trained at the standard friction and cannot tell the floor changed; the
#    planner plans in a model with the floor's own friction. Compare the `distance_m` of the
#    friction 0.1 rows with the slippery rows above: the one that loses more distance relied more
#    on grip.
# 2. `failure_reason` names the geom that touched the ground: a calf or knee geom means a leg
#    caught a bump, the trunk means the robot came down after a stumble.
# 3. Another heightfield with the same amplitude moves the distance by about as much as the
#    difference between the controllers on one field: a single heightfield is one sample of the
#    ground, not a property of it; average over terrain seeds before ranking.

# %% tags=["solution"]
SOLUTION_SEEDS = WALK.seeds[:1]
changed = {"friction 0.1": go1.scene("slippery", foot_friction=0.1),
           "bumps 0.10 m": go1.scene("uneven", terrain_amplitude_m=0.10),
           "terrain seed 1": go1.scene("uneven", terrain_seed=1, terrain_amplitude_m=CONFIG.terrain_amplitude_m)}
changed_trials = pd.concat([
    experiments.sweep(CONTROLLERS, [experiments.walk_scenario(seed, duration_s=WALK.duration_s,
                                                              command_vx_mps=WALK.command_vx_mps, scene=scene)
                                    for seed in SOLUTION_SEEDS],
                      summarize=functools.partial(experiments.walk_summary, after_s=WALK.warmup_s)).assign(ground=label)
    for label, scene in changed.items()], ignore_index=True)
as_run = trials[trials["seed"].isin(SOLUTION_SEEDS)].assign(ground=lambda t: t["scene"] + " (as above)")
pd.concat([as_run, changed_trials], ignore_index=True)[
    ["controller", "ground", "failed", "failure_reason", "distance_m", "mean_vx_mps"]].round(3)
