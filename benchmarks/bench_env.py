"""Env steps per second through the Gymnasium API against raw ``mj_step`` on the same model.

Both loops advance the same ``MjModel`` (``env.unwrapped.model``) by the env's
control period, ``mj_step(model, data, nstep=n_substeps)`` per step, with the
same sequence of joint targets; the raw loop resets its own ``MjData`` to the
home pose wherever the env reset, so both simulate the same kind of states.
Blocks of the two loops are interleaved and the median of each is reported,
so that a background load slows both alike. The last line is the ratio
(the issue's goal is at least 0.75).

    python benchmarks/bench_env.py [--steps 2000] [--repeats 5] [--scene flat]
"""

from __future__ import annotations

import argparse
import platform
import statistics
import time

import gymnasium as gym
import mujoco
import numpy as np

import go1study
from go1study import model as go1


def env_block(env: gym.Env, actions: np.ndarray) -> tuple[float, list[int]]:
    """Seconds for ``len(actions)`` env steps (resetting on done), and the step indices of the resets."""
    resets = []
    t0 = time.perf_counter()
    for i, action in enumerate(actions):
        _, _, terminated, truncated, _ = env.step(action)
        if terminated or truncated:
            env.reset()
            resets.append(i)
    return time.perf_counter() - t0, resets


def raw_block(model: mujoco.MjModel, data: mujoco.MjData, ctrls: np.ndarray, nstep: int,
              resets: list[int]) -> float:
    """Seconds for the same number of raw ``mj_step(nstep)`` calls, resetting where the env did."""
    reset_at = set(resets)
    step, ctrl = mujoco.mj_step, data.ctrl
    t0 = time.perf_counter()
    for i in range(len(ctrls)):
        ctrl[:] = ctrls[i]
        step(model, data, nstep=nstep)
        if i in reset_at:
            mujoco.mj_resetDataKeyframe(model, data, 0)
    return time.perf_counter() - t0


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--steps", type=int, default=2000, help="env steps per timed block")
    parser.add_argument("--repeats", type=int, default=5, help="interleaved blocks of each loop")
    parser.add_argument("--scene", default="flat", choices=go1.SCENES)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    if args.steps < 1 or args.repeats < 1:
        parser.error(f"--steps and --repeats must be >= 1, got {args.steps} and {args.repeats}")

    env = gym.make("go1study/Go1Walk-v0", scene=go1.scene(args.scene))
    inner = env.unwrapped
    model, nstep = inner.model, inner.config.n_substeps
    rng = np.random.default_rng(args.seed)
    actions = rng.uniform(-1.0, 1.0, (args.steps, 12)).astype(np.float32)
    ctrls = go1.HOME_JOINTS + inner.config.action_scale_rad * actions.astype(np.float64)
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, 0)

    env.reset(seed=args.seed)
    _, resets = env_block(env, actions[: min(200, args.steps)])  # warm-up (caches, first-call costs)
    raw_block(model, data, ctrls[: min(200, args.steps)], nstep, resets)

    env_rates, raw_rates, n_resets = [], [], 0
    for _ in range(args.repeats):
        env.reset(seed=args.seed)
        seconds, resets = env_block(env, actions)
        env_rates.append(args.steps / seconds)
        n_resets += len(resets)
        mujoco.mj_resetDataKeyframe(model, data, 0)
        raw_rates.append(args.steps / raw_block(model, data, ctrls, nstep, resets))
    env.close()

    env_sps, raw_sps = statistics.median(env_rates), statistics.median(raw_rates)
    print(f"go1study {go1study.__version__}, mujoco {mujoco.__version__}, python {platform.python_version()}, "
          f"scene {args.scene}, {nstep} substeps of {model.opt.timestep:g} s per env step")
    print(f"{args.repeats} interleaved blocks of {args.steps} steps; {n_resets} env resets in all")
    print(f"env steps/s (gym.make, random actions, reset on done): {env_sps:,.0f}  "
          f"(blocks: {', '.join(f'{r:,.0f}' for r in env_rates)})")
    print(f"raw mj_step(nstep={nstep}) steps/s:                      {raw_sps:,.0f}  "
          f"(blocks: {', '.join(f'{r:,.0f}' for r in raw_rates)})")
    print(f"ratio env/raw: {env_sps / raw_sps:.2f}")


if __name__ == "__main__":
    main()
