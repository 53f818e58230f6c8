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
# # 01 · The environment and the closed-loop runner
#
# **What you will learn.** What the PPO policy sees and does in the Gymnasium env
# `go1study/Go1Walk-v0` (its action and observation spaces, the observation's layout, the reward
# terms), and how every experiment runs a controller: one closed loop, `runner.run(controller,
# scenario)`, that applies pushes, logs a tidy DataFrame and flags failures. We push a standing
# robot and watch its centre of mass react.
#
# **How long it takes.** About 2 minutes on a 2-core machine without a GPU (mostly the video);
# a few seconds in fast mode (`GO1STUDY_FAST=1`).

# %% tags=["parameters"]
from go1study import fastmode

#: The push on the standing robot: force (N) along +y, start and duration (s).
#: 40 N for 0.2 s is survived; about 60 N tips the standing robot over sideways.
PUSH_FORCE_N = 40.0
PUSH_START_S = 1.0
PUSH_DURATION_S = 0.2
#: Length of the trial (simulated s).
DURATION_S = fastmode.pick(4.0, 2.0)
#: Random env steps for the reward-term statistics.
RANDOM_STEPS = fastmode.pick(500, 50)
#: Video: frame rate and size in pixels (width, height).
VIDEO_FPS = fastmode.pick(30, 5)
VIDEO_SIZE = fastmode.pick((480, 360), (96, 72))

# %%
import gymnasium as gym
import matplotlib.pyplot as plt
import mediapy as media
import numpy as np
import pandas as pd
import seaborn as sns

import go1study  # noqa: F401  (registers go1study/Go1Walk-v0)
from go1study import configdoc, metrics, render, runner
from go1study import env as go1env
from go1study import model as go1
from go1study.controllers import StandController

pd.set_option("display.max_colwidth", 110)
sns.set_theme(style="whitegrid")

# %% [markdown]
# ## The env and its configuration
#
# Everything that defines the env is one frozen dataclass, `EnvConfig`, built by
# `go1env.default_config()`; override fields with `gym.make(..., command_vx_mps=0.8)` or
# `dataclasses.replace`. Control runs at 50 Hz: each step sets 12 joint targets and advances the
# physics by `n_substeps` steps in a single `mujoco.mj_step(model, data, nstep)` call.

# %%
env = gym.make("go1study/Go1Walk-v0")
config = env.unwrapped.config
print(f"control at {1 / config.control_dt_s:.0f} Hz = {config.n_substeps} physics steps of "
      f"{config.model.timestep_s} s; commanded velocity {config.command_vx_mps} m/s along +x")
configdoc.config_table(config)

# %% [markdown]
# ## Spaces
#
# An action is 12 numbers in [−1, 1]: joint targets as scaled offsets from the home pose,
# `target = home + action_scale_rad · action`. The observation is proprioception plus the command.

# %%
print("action space:     ", env.action_space)
print("observation space:", env.observation_space)

# %%
start = np.cumsum([0] + [size for _, size in go1env.OBS_LAYOUT])
obs_layout = pd.DataFrame({
    "block": [name for name, _ in go1env.OBS_LAYOUT],
    "size": [size for _, size in go1env.OBS_LAYOUT],
    "first_index": start[:-1],
    "last_index": start[1:] - 1,
})
obs, _ = env.reset(seed=0)
obs_layout["values_after_reset"] = [np.round(obs[a:b], 3).tolist() for a, b in zip(start[:-1], start[1:])]
obs_layout

# %% [markdown]
# ## Reward terms
#
# The reward is a weighted sum of these terms (a weight of 0 disables one); the PPO notebook
# tunes them. Each field's docstring says what the term measures.

# %%
configdoc.config_table(config.reward)

# %% [markdown]
# The size of each weighted term under random actions, as the env reports them in `info`
# (a term with a large spread dominates what the policy learns first):

# %%
rng = np.random.default_rng(0)
rows = []
for step in range(RANDOM_STEPS):
    obs, reward, terminated, truncated, info = env.step(rng.uniform(-1, 1, 12).astype(np.float32))
    rows.append({"step": step, "reward": reward, **info.get("reward_terms", {})})
    if terminated or truncated:
        env.reset()
terms = pd.DataFrame(rows)
terms.drop(columns="step").describe().T[["mean", "std", "min", "max"]].round(4)

# %%
env.close()

# %% [markdown]
# ## The runner: a standing robot, pushed
#
# Experiments do not step the env: they call `runner.run(controller, scenario)`. A controller is
# anything with `control_dt_s`, `reset(...)` and `act(...)` (PPO and the planner provide adapters);
# `StandController` holds the home pose. A `Scenario` names the scene, the duration, the command,
# the seed and a list of pushes (world-frame force in N at the trunk's centre of mass, with a start
# and a duration in s).

# %%
push = runner.push_along("+y", force_n=PUSH_FORCE_N, start_s=PUSH_START_S, duration_s=PUSH_DURATION_S)
scenario = runner.Scenario(scene="flat", duration_s=DURATION_S, pushes=(push,))
configdoc.config_table(scenario)

# %%
traj = runner.run(StandController(), scenario)
print(f"failed: {traj.failed} ({traj.failure_reason}); simulated {traj.meta['sim_time_s']:.1f} s "
      f"in {traj.meta['wall_time_s']:.2f} s ({traj.meta['realtime_factor']:.0f}x real time)")

# %% [markdown]
# The trajectory is a tidy DataFrame, one row per log period (`scenario.log_dt_s`, 0.02 s): time,
# CoM position and velocity, roll/pitch/yaw, the trunk's height above the ground, 12 joint
# positions, velocities and torques, the applied push, foot contacts, the failure flag, and the full
# `qpos` for replay. The rows around the push:

# %%
frame = traj.frame
frame.loc[(frame["t"] > PUSH_START_S - 0.05) & (frame["t"] < PUSH_START_S + PUSH_DURATION_S + 0.1),
          ["t", "vx", "vy", "vz", "roll", "push_fy", "contact_FL", "contact_RR", "failed", "tau_FL_hip"]].round(3)

# %% [markdown]
# `traj.meta` records how the numbers were made: the scenario, the controller, the seed, the
# package version and git commit, and timing.

# %%
{k: v for k, v in traj.meta.items() if k != "scenario"}

# %% [markdown]
# ## The CoM velocity through the push
#
# An impulse `J = F·Δt` on a free body of mass `m` changes its velocity by `J/m`. The standing
# robot is not free: friction at its feet and its servos resist the push for all of its 0.2 s, so
# the lateral velocity peaks well below `J/m` (the dashed line) and then returns to zero.
# Overshoot and settling time follow `metrics.push_response`, whose definitions are:
#
# * the signal is first smoothed by a trailing mean over `smooth_s` seconds;
# * the reference is the mean of the raw signal over the second before the push;
# * **overshoot** = peak |smoothed v − reference| from the push start to `window_s` after the push end;
# * **settling time** = time from the push end until the smoothed signal enters the band
#   |v − reference| ≤ `band` and stays there until the end of the window (∞ if it does not).

# %%
mass = traj.meta["model_mass_kg"]
impulse_mps = PUSH_FORCE_N * PUSH_DURATION_S / mass
response = metrics.push_response(frame["t"], frame["vy"], push_start_s=push.start_s, push_end_s=push.end_s,
                                 band=0.05, window_s=min(2.0, DURATION_S - push.end_s))
print(f"J/m = {PUSH_FORCE_N:.0f} N x {PUSH_DURATION_S} s / {mass:.2f} kg = {impulse_mps:.3f} m/s; "
      f"overshoot {response['overshoot']:.3f} m/s, settling time {response['settling_time_s']:.2f} s")

# %%
long = frame.melt(id_vars="t", value_vars=["vx", "vy", "vz"], var_name="component", value_name="velocity_mps")
fig, ax = plt.subplots(figsize=(8, 4))
ax.axvspan(push.start_s, push.end_s, color="tab:red", alpha=0.15, label=f"push {PUSH_FORCE_N:.0f} N along +y")
sns.lineplot(data=long, x="t", y="velocity_mps", hue="component", ax=ax)
ax.axhline(impulse_mps, color="gray", linestyle="--", label=f"impulse / mass = {impulse_mps:.2f} m/s")
ax.set(xlabel="time (s)", ylabel="CoM velocity (m/s)",
       title="Standing Go1: CoM velocity through a lateral push (flat ground)")
ax.legend(loc="upper right")
plt.show()

# %% [markdown]
# ## Video
#
# The same trial replayed offscreen at the video rate; the red arrow marks the push while it acts.

# %%
width, height = VIDEO_SIZE
frames = render.render_trajectory(go1.make_model(scenario.scene), frame, fps=VIDEO_FPS, width=width, height=height)
media.show_video(frames, fps=VIDEO_FPS)

# %% [markdown]
# ## Try it
#
# 1. Raise `PUSH_FORCE_N` in the parameters cell until `traj.failed` becomes true (try 60 N).
#    Predict first: which part of the robot touches the ground first, and would the failure flag
#    clear if the robot got back up? (Read `Trajectory`'s docstring.)
# 2. Run the same push on `scene="slippery"`. The impulse is the same; predict whether the peak
#    lateral velocity and the settling time go up or down, and why friction matters here.
# 3. Push along `"+x"` instead of `"+y"` with the same force. The trunk is longer than it is wide:
#    which direction do you expect to be harder to recover from?

# %% [markdown] tags=["solution"]
# ### Solutions
#
# 1. Around 60 N the standing robot tips over sideways: the trunk or a thigh on the pushed side
#    meets the ground first (`failure_reason` names the geom). The flag never clears: `failed` is
#    "has failed at or before this row", so a robot that gets up again still counts as a fall.
# 2. Same impulse, less grip: on the slippery floor the feet slide, less of the push is resisted
#    by friction, so the peak lateral velocity is higher and it takes longer to settle.
# 3. Along +x the support polygon is long (the legs are spread along the trunk), so the same push
#    moves the robot less and it recovers more easily than along +y, where the stance is narrow.

# %% tags=["solution"]
def pushed(force_n, scene_name="flat", direction="+y"):
    p = runner.push_along(direction, force_n=force_n, start_s=PUSH_START_S, duration_s=PUSH_DURATION_S)
    return p, runner.run(StandController(), runner.Scenario(scene=scene_name, duration_s=DURATION_S, pushes=(p,)))


rows = []
for force_n in (PUSH_FORCE_N, 60.0, 80.0):
    _, trial = pushed(force_n)
    rows.append({"force_n": force_n, "failed": trial.failed, "failure_time_s": trial.failure_time_s,
                 "failure_reason": trial.failure_reason, "failed_in_last_row": bool(trial.frame["failed"].iloc[-1])})
pd.DataFrame(rows)

# %% tags=["solution"]
rows = []
for scene_name, direction in [("flat", "+y"), ("slippery", "+y"), ("flat", "+x")]:
    p, trial = pushed(PUSH_FORCE_N, scene_name, direction)
    axis = "vy" if direction.endswith("y") else "vx"
    f = trial.frame
    r = metrics.push_response(f["t"], f[axis], push_start_s=p.start_s, push_end_s=p.end_s, band=0.05,
                              window_s=min(2.0, DURATION_S - p.end_s))
    rows.append({"scene": scene_name, "push": direction, "failed": trial.failed, "peak_speed_mps": f[axis].abs().max(),
                 "overshoot_mps": r["overshoot"], "settling_time_s": r["settling_time_s"]})
pd.DataFrame(rows).round(3)
