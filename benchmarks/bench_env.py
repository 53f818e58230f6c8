"""Batched training env steps per second against raw ``mj_step`` doing the same physics, on one thread.

The batched env (:class:`go1study.batchenv.BatchedVecEnv`, ``rl.tuned()``'s env with its training
pushes, 16 envs by default) steps under uniformly random actions. The raw loop then replays the same
physics with plain MuJoCo: one ``MjData`` per env, started from the batch's states, the same joint
targets and push forces, ``mj_step(model, data, nstep=n_substeps)`` per env and control step in a
Python loop, and each env set to the batch's post-reset state wherever the batch reset it. Both run
in this process on one thread: the batch is one single-threaded ``Rollout``, the shape that
:func:`go1study.batchenv.make` runs once per core. Blocks of the two loops are interleaved and the
median of each is reported; the ratio is the median over blocks of each pair's ratio (a batched
block and its raw replay run back to back), so that a background load slows both alike. For reference it also
times the Gymnasium env (``gym.make("go1study/Go1Walk-v0")``) stepped one env at a time. The last
line is the ratio batched/raw (bar 0.75, goal 0.9).

    python benchmarks/bench_env.py [--steps 100] [--repeats 11] [--n-envs 16]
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
from go1study import batchenv, rl


def batched_block(venv: batchenv.BatchedVecEnv, actions: np.ndarray):
    """Seconds for ``len(actions)`` batched steps, and what the raw loop needs to replay them."""
    n = venv.num_envs
    state0, warm0 = venv._state.copy(), venv._warm.copy()
    controls = np.empty((len(actions), n, venv._control.shape[2]))
    resets = []  # (step, env, post-reset state)
    t0 = time.perf_counter()
    for k, a in enumerate(actions):
        venv.step_async(a)
        _, _, dones, _ = venv.step_wait()
        controls[k] = venv._control[:, 0]
        for i in np.flatnonzero(dones):
            resets.append((k, i, venv._state[i].copy()))
    seconds = time.perf_counter() - t0
    return seconds, (state0, warm0, controls, resets)


def raw_block(model: mujoco.MjModel, datas: list, replay, nstep: int, trunk: int) -> float:
    """Seconds for the same physics with one ``mj_step(nstep)`` call per env and control step."""
    state0, warm0, controls, resets = replay
    spec = batchenv._STATE
    for i, d in enumerate(datas):
        mujoco.mj_setState(model, d, state0[i], spec)
        d.qacc_warmstart[:] = warm0[i]
    by_step: dict[int, list] = {}
    for k, i, s in resets:
        by_step.setdefault(k, []).append((i, s))
    nu, step = model.nu, mujoco.mj_step
    t0 = time.perf_counter()
    for k in range(len(controls)):
        ck = controls[k]
        for i, d in enumerate(datas):
            d.ctrl[:] = ck[i, :nu]
            d.xfrc_applied[trunk, :3] = ck[i, nu + 6 * trunk: nu + 6 * trunk + 3]
            step(model, d, nstep=nstep)
        for i, s in by_step.get(k, ()):
            mujoco.mj_setState(model, datas[i], s, spec)
    return time.perf_counter() - t0


def gym_block(env: gym.Env, actions: np.ndarray) -> float:
    t0 = time.perf_counter()
    for a in actions:
        _, _, terminated, truncated, _ = env.step(a)
        if terminated or truncated:
            env.reset()
    return time.perf_counter() - t0


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--steps", type=int, default=100, help="control steps of the batch per timed block")
    parser.add_argument("--repeats", type=int, default=11, help="interleaved blocks of each loop")
    parser.add_argument("--n-envs", type=int, default=16, help="envs in the batch")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    if args.steps < 1 or args.repeats < 1 or args.n_envs < 1:
        parser.error(f"--steps, --repeats and --n-envs must be >= 1, got {args.steps}, {args.repeats}, {args.n_envs}")

    config = rl.tuned().env
    venv = batchenv.BatchedVecEnv(args.n_envs, config)
    venv.seed(args.seed)
    venv.reset()
    model, nstep, trunk = venv.model, config.n_substeps, venv.layout.trunk_body
    datas = [mujoco.MjData(model) for _ in range(args.n_envs)]
    env = gym.make("go1study/Go1Walk-v0", config=config)
    env.reset(seed=args.seed)
    rng = np.random.default_rng(args.seed)
    warm = rng.uniform(-1, 1, (min(20, args.steps), args.n_envs, 12)).astype(np.float32)
    _, replay = batched_block(venv, warm)  # warm-up (caches, first-call costs)
    raw_block(model, datas, replay, nstep, trunk)

    batch_rates, raw_rates, gym_rates, n_resets = [], [], [], 0
    for _ in range(args.repeats):
        actions = rng.uniform(-1, 1, (args.steps, args.n_envs, 12)).astype(np.float32)
        seconds, replay = batched_block(venv, actions)
        batch_rates.append(actions.shape[0] * args.n_envs / seconds)
        n_resets += len(replay[3])
        raw_rates.append(actions.shape[0] * args.n_envs / raw_block(model, datas, replay, nstep, trunk))
        flat = actions.reshape(-1, 12)[: args.steps * 4]
        gym_rates.append(len(flat) / gym_block(env, flat))
    venv.close()
    env.close()

    batch_sps, raw_sps, gym_sps = (statistics.median(r) for r in (batch_rates, raw_rates, gym_rates))
    fmt = lambda rates: ", ".join(f"{r:,.0f}" for r in rates)  # noqa: E731
    print(f"go1study {go1study.__version__}, mujoco {mujoco.__version__}, python {platform.python_version()}, "
          f"rl.tuned()'s env (training pushes), {nstep} substeps of {model.opt.timestep:g} s per env step, one thread")
    print(f"{args.repeats} interleaved blocks of {args.steps} steps x {args.n_envs} envs; {n_resets} env resets in all")
    print(f"env steps/s (BatchedVecEnv, {args.n_envs} envs, random actions, reset on done): {batch_sps:,.0f}  "
          f"(blocks: {fmt(batch_rates)})")
    print(f"raw mj_step(nstep={nstep}) steps/s, the same physics env by env:    {raw_sps:,.0f}  "
          f"(blocks: {fmt(raw_rates)})")
    print(f"for reference, Go1Walk-v0 through gym.make, one env: {gym_sps:,.0f} steps/s "
          f"(ratio {gym_sps / raw_sps:.2f})")
    ratios = [b / r for b, r in zip(batch_rates, raw_rates)]
    print(f"block ratios: {', '.join(f'{x:.2f}' for x in ratios)}")
    print(f"ratio env/raw: {statistics.median(ratios):.2f}")


if __name__ == "__main__":
    main()
