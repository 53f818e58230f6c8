"""Real-time factor of the MPC controller through the shared runner.

Runs ``planner.tuned()``, ``planner.paper()`` and ``planner.refined()`` (one cross-entropy
iteration per replan) on a short flat walk and prints simulated seconds per wall second, planning
included, with the time per replan and the share of planning spent in rollouts. Run it with
nothing else on the machine: the real-time factor is a wall-clock number.

    python benchmarks/bench_mpc_rtf.py [--duration 4] [--threads N]
"""

from __future__ import annotations

import argparse
import dataclasses

import go1study  # noqa: F401  (sets the GL backend before mujoco loads)
from go1study import experiments, planner
from go1study.runner import run


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--duration", type=float, default=4.0, help="simulated seconds per run")
    p.add_argument("--threads", type=int, default=None, help="rollout threads (default: all cores)")
    args = p.parse_args()
    configs = {
        "tuned": planner.tuned(),
        "paper": planner.paper(),
        "refined (tuned + 1 cross-entropy iteration)": planner.refined(),
    }
    for name, cfg in configs.items():
        cfg = dataclasses.replace(cfg, nthread=args.threads)
        ctl = planner.MPCController(cfg)
        traj = run(ctl, experiments.walk_scenario(0, duration_s=args.duration))
        d = ctl.describe()
        fell = f"fell at {traj.failure_time_s:.2f} s" if traj.failed else "no fall"
        print(f"{name}: {cfg.threads} threads, real-time factor {traj.meta['realtime_factor']:.2f}, "
              f"{d['plan_ms_mean']:.1f} ms per replan, rollout share {d['rollout_fraction']:.2f}, {fell}")
        ctl.close()


if __name__ == "__main__":
    main()
