"""Real-time factor of the MPC controller through the shared runner, on a walk and on a push trial.

Runs ``planner.tuned()``, ``planner.paper()`` and ``planner.refined()`` (one cross-entropy
iteration per replan), each on a flat walk and on one 150 N push trial of notebook 08, and
prints per run simulated seconds per wall second (planning included), the mean and the longest
wall time of a replan, the share of replans that ran a refinement, and the share of planning
spent in rollouts. The last line is the lowest real-time factor of ``tuned()``, the comparison's
MPC. Run it with nothing else on the machine: these are wall-clock numbers, and this machine's
speed drifts by 10-20 % over a day, so compare presets within one run.

    python benchmarks/bench_mpc_rtf.py [--duration 4] [--threads N] [--push-seed 1] [--push-direction -y]
                                       [--push-start S] [--after-push 2.5]
"""

from __future__ import annotations

import argparse
import dataclasses

import go1study  # noqa: F401  (sets the GL backend before mujoco loads)
from go1study import experiments, planner
from go1study.runner import run


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--duration", type=float, default=4.0, help="simulated seconds of the walk")
    p.add_argument("--threads", type=int, default=None, help="rollout threads (default: all cores)")
    p.add_argument("--push-seed", type=int, default=1, help="seed of the push trial (it sets the push time)")
    p.add_argument("--push-direction", default="-y", choices=experiments.PUSH_DIRECTIONS)
    p.add_argument("--push-start", type=float, default=None,
                   help="push start (s) instead of the seed's time, and a trial that ends --after-push after it")
    p.add_argument("--after-push", type=float, default=2.5, help="simulated seconds kept after the push (s)")
    args = p.parse_args()
    timing = {} if args.push_start is None else {"earliest_s": args.push_start, "spread_s": 0.0, "duration_s": 0.0}
    configs = {
        "study": planner.study(),
        "tuned": planner.tuned(),
        "paper": planner.paper(),
        "refined": planner.refined(),
    }
    scenarios = {
        f"walk {args.duration:g} s": experiments.walk_scenario(0, duration_s=args.duration),
        f"push {args.push_direction} seed {args.push_seed}": experiments.push_scenario(
            args.push_seed, args.push_direction, after_push_s=args.after_push, **timing),
    }
    study_rtf = []
    for name, cfg in configs.items():
        cfg = dataclasses.replace(cfg, nthread=args.threads)
        for trial, scenario in scenarios.items():
            ctl = planner.MPCController(cfg)
            traj = run(ctl, scenario)
            d = ctl.describe()
            ctl.close()
            rtf = traj.meta["realtime_factor"]
            if name == "study":
                study_rtf.append(rtf)
            fell = f"fell at {traj.failure_time_s:.2f} s" if traj.failed else "no fall"
            print(f"{name}, {trial}: {cfg.threads} threads, real-time factor {rtf:.2f}, "
                  f"{d['plan_ms_mean']:.1f} ms per replan (longest {d['plan_ms_max']:.1f}), "
                  f"refined {100 * d['refined_fraction']:.0f} % of replans, rollout share "
                  f"{d['rollout_fraction']:.2f}, {fell}")
    print(f"study planner real-time factor: {min(study_rtf):.2f}")


if __name__ == "__main__":
    main()
