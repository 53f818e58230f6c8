"""Rollout speed of the lean planning model against the same scene compiled whole, side by side in one run.

:func:`go1study.planner.sampler.planning_model` leaves out of the planning model what a rollout
computes and never reads (the visual meshes and the accelerometer). This script measures what that
saves: a :class:`go1study.planner.PredictiveSampler` (``planner.study()`` by default) replans along a
closed-loop walk, and after every replan its candidates (the same initial states and controls) are
rolled out again with one ``mujoco.rollout.Rollout`` on each model, the two taking turns, so that a
change of the machine's speed hits them alike. It checks that both models give the same states bit
for bit, and prints steps/s for each; the last line is ``ratio lean/full: X``.

    python benchmarks/bench_planning_model.py [--replans 100] [--preset study] [--threads N]
"""

from __future__ import annotations

import argparse
import dataclasses
import time

import mujoco
import numpy as np
from mujoco import rollout as mj_rollout

import go1study  # noqa: F401  (sets the GL backend before mujoco loads)
from go1study import model as go1
from go1study import planner as plannerlib


def timed_rollout(pool, model, data, sampler, state, sens) -> float:
    """Wall seconds of one batch rollout of the sampler's last candidates on ``model``."""
    n = sampler.N
    t0 = time.perf_counter()
    pool.rollout([model] * n, data, sampler.init_state[:n], sampler.ctrl[:n], state=state, sensordata=sens,
                 nstep=sampler.H)
    return time.perf_counter() - t0


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--replans", type=int, default=100, help="replans along the walk (after 3 warm-up replans)")
    parser.add_argument("--preset", choices=sorted(plannerlib.PRESETS), default="study")
    parser.add_argument("--threads", type=int, default=None, help="rollout threads (default: all cores)")
    args = parser.parse_args()
    if args.replans < 1:
        parser.error(f"--replans must be >= 1, got {args.replans}")
    cfg = dataclasses.replace(plannerlib.PRESETS[args.preset](), nthread=args.threads)
    scene, model_cfg = go1.scene("flat"), go1.ModelConfig()
    sampler = plannerlib.PredictiveSampler(cfg, scene, model_cfg=model_cfg, seed=0)
    sampler.set_goal(0.5)
    lean = sampler.model
    full = go1.make_model(scene, sampler.model_cfg)
    full.opt.disableflags = lean.opt.disableflags
    real = go1.make_model(scene, model_cfg)
    data = mujoco.MjData(real)
    go1.reset_to_home(real, data)
    threads = cfg.threads
    pool = mj_rollout.Rollout(nthread=threads if threads > 1 else None)
    datas = {id(m): [mujoco.MjData(m) for _ in range(threads)] for m in (lean, full)}
    shape = sampler.state_out.shape
    out = {id(m): (np.zeros(shape), np.zeros((*shape[:2], m.nsensordata))) for m in (lean, full)}
    period = max(1, int(round(cfg.replan_period_s / model_cfg.timestep_s)))
    wall = {id(lean): 0.0, id(full): 0.0}
    for i in range(args.replans + 3):
        sampler.plan(data)
        order = (lean, full) if i % 2 else (full, lean)
        for m in order:
            seconds = timed_rollout(pool, m, datas[id(m)], sampler, *out[id(m)])
            if i >= 3:  # the first replans warm the thread pool up
                wall[id(m)] += seconds
        if not np.array_equal(out[id(lean)][0], out[id(full)][0]):
            raise SystemExit(f"replan {i}: the lean planning model's states differ from the full model's")
        for _ in range(period):
            data.ctrl[:] = sampler.action(data.time)
            mujoco.mj_step(real, data)
    pool.close()
    sampler.close()
    steps = args.replans * sampler.N * sampler.H
    print(f"preset {args.preset}: {sampler.N} candidates x {sampler.H} steps, {threads} threads, "
          f"{args.replans} replans along a walk of {data.time:.2f} s; states identical bit for bit")
    print(f"full model: {full.ngeom} geoms, {full.nsensor} sensors, "
          f"{steps / wall[id(full)]:,.0f} steps/s")
    print(f"lean model: {lean.ngeom} geoms, {lean.nsensor} sensors, {steps / wall[id(lean)]:,.0f} steps/s")
    print(f"ratio lean/full: {wall[id(full)] / wall[id(lean)]:.2f}")


if __name__ == "__main__":
    main()
