"""Simulated steps per second inside planning against raw ``mj_step`` on the planning model, in one run.

A :class:`go1study.planner.PredictiveSampler` (``planner.tuned()`` by default)
replans ``--replans`` times along a closed-loop walk: the real simulation
advances one replan period with the planner's action between replans, so the
planner sees the contact-rich states it sees in a trial. Planning throughput is
``rollouts × horizon_steps / (wall time inside plan())``.

The baseline replays, after every replan, the same candidates' initial state
and controls with a plain single-thread loop of ``mj_setState`` and
``mj_step`` on the planning model: the same physics, no thread pool, no
Python cost code. Its steps/s times the planner's thread count is what the
rollouts would reach with perfect scaling and no overhead. Interleaving the
two makes a background load slow both alike. The last line is the ratio
planning/(raw × threads); the issue's goal is at least 0.8. The rollout
fraction (``stats["rollout_wall_s"] / stats["plan_wall_s"]``) says how much of
planning is spent inside ``mujoco.rollout``.

    python benchmarks/bench_planner.py [--replans 50] [--preset tuned] [--threads N] [--samples N] [--horizon S]
"""

from __future__ import annotations

import argparse
import dataclasses
import platform
import time

import mujoco
import numpy as np

import go1study
from go1study import model as go1
from go1study import planner as plannerlib


def replay_raw(planner: plannerlib.PredictiveSampler, data: mujoco.MjData) -> tuple[int, float]:
    """Step the last replan's candidates single-threaded with bare mj_step; (steps, seconds)."""
    m, spec = planner.model, mujoco.mjtState.mjSTATE_FULLPHYSICS
    init, ctrl = planner.init_state, planner.ctrl
    n, h = ctrl.shape[:2]
    step, set_state = mujoco.mj_step, mujoco.mj_setState
    t0 = time.perf_counter()
    for i in range(n):
        set_state(m, data, init[i], spec)
        for k in range(h):
            data.ctrl[:] = ctrl[i, k]
            step(m, data)
    return n * h, time.perf_counter() - t0


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--replans", type=int, default=50, help="replans to time (after 3 warm-up replans)")
    parser.add_argument("--preset", choices=sorted(plannerlib.PRESETS), default="tuned")
    parser.add_argument("--threads", type=int, default=None, help="rollout threads (default: the preset's, all cores)")
    parser.add_argument("--samples", type=int, default=None, help="override n_samples")
    parser.add_argument("--horizon", type=float, default=None, help="override horizon_s (s)")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    if args.replans < 1:
        parser.error(f"--replans must be >= 1, got {args.replans}")

    cfg = plannerlib.PRESETS[args.preset]()
    overrides = {k: v for k, v in {"nthread": args.threads, "n_samples": args.samples,
                                   "horizon_s": args.horizon}.items() if v is not None}
    cfg = dataclasses.replace(cfg, **overrides)
    scene, model_cfg = go1.scene("flat"), go1.ModelConfig()
    sampler = plannerlib.PredictiveSampler(cfg, scene, model_cfg=model_cfg, seed=args.seed)
    sampler.set_goal(0.5)
    real = go1.make_model(scene, model_cfg)
    data = mujoco.MjData(real)
    go1.reset_to_home(real, data)
    raw_data = mujoco.MjData(sampler.model)
    period = max(1, int(round(cfg.replan_period_s / model_cfg.timestep_s)))
    ctrl_every = max(1, int(round(cfg.control_dt_s / model_cfg.timestep_s)))

    def advance():
        for k in range(period):
            if k % ctrl_every == 0:
                data.ctrl[:] = sampler.action(data.time)
            mujoco.mj_step(real, data)

    for _ in range(3):  # warm-up: thread pool start, first-call costs
        sampler.plan(data)
        advance()
    sampler.reset_stats()
    raw_steps, raw_wall = 0, 0.0
    for _ in range(args.replans):
        sampler.plan(data)
        n, sec = replay_raw(sampler, raw_data)
        raw_steps, raw_wall = raw_steps + n, raw_wall + sec
        advance()
    sampler.close()

    s = sampler.stats
    threads = cfg.threads
    plan_sps = s["rollouts"] * sampler.H / s["plan_wall_s"]
    raw_sps = raw_steps / raw_wall
    print(f"go1study {go1study.__version__}, mujoco {mujoco.__version__}, python {platform.python_version()}; "
          f"preset {args.preset}: {cfg.n_samples} samples x {sampler.H} steps of {cfg.planning_timestep_s:g} s, "
          f"{cfg.n_knots} {cfg.interpolation} knots, {threads} threads, feet-only collisions "
          f"{cfg.feet_only_collisions}")
    print(f"{s['replans']} replans along a closed-loop walk of {data.time:.2f} s; "
          f"{1e3 * s['plan_wall_s'] / s['replans']:.1f} ms per replan")
    print(f"rollout fraction of planning time: {s['rollout_wall_s'] / s['plan_wall_s']:.2f}")
    print(f"planning simulated steps/s (rollouts x horizon_steps / plan wall): {plan_sps:,.0f}")
    print(f"raw single-thread mj_step steps/s on the planning model: {raw_sps:,.0f}  "
          f"(x {threads} threads = {raw_sps * threads:,.0f})")
    print(f"ratio planning/(raw x threads): {plan_sps / (raw_sps * threads):.2f}")


if __name__ == "__main__":
    main()
