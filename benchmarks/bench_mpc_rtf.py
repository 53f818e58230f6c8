"""Real-time factor of the MPC controller through the shared runner, on a walk and on a push trial.

Runs ``planner.study()`` (the comparison's MPC), ``planner.tuned()``, ``planner.paper()`` and
``planner.refined()`` (one cross-entropy iteration per replan), or the ``--presets`` named, each on a flat walk and on one
150 N push trial of notebook 08, ``--repeats`` times, the presets taking turns so that a change of
the machine's speed hits them alike. Per preset and trial it prints the median real-time factor
(simulated seconds per wall second, planning included) with the range of the repeats, the median
and the longest wall time of a replan, the share of replans that ran more than one round (more
rounds or a refinement), and the share of planning spent in rollouts. The last line is the lower
of the study planner's two medians. Run it with nothing else on the machine: these are wall-clock
numbers, and this machine's speed drifts by 30-40 % over a day, so compare presets within one run.

    python benchmarks/bench_mpc_rtf.py [--duration 4] [--threads N] [--presets study,tuned] [--repeats 3] [--push-seed 1]
                                       [--push-direction -y] [--push-start S] [--after-push 2.5]
"""

from __future__ import annotations

import argparse
import dataclasses

import numpy as np

import go1study  # noqa: F401  (sets the GL backend before mujoco loads)
from go1study import experiments, planner
from go1study._validate import check_choice
from go1study.runner import run


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--duration", type=float, default=4.0, help="simulated seconds of the walk")
    p.add_argument("--threads", type=int, default=None, help="rollout threads (default: all cores)")
    p.add_argument("--presets", default="study,tuned,paper,refined",
                   help=f"comma-separated presets of go1study.planner ({', '.join(planner.PRESETS)}), study among them")
    p.add_argument("--repeats", type=int, default=3, help="runs of each preset and trial, taking turns")
    p.add_argument("--push-seed", type=int, default=1, help="seed of the push trial (it sets the push time)")
    p.add_argument("--push-direction", default="-y", choices=experiments.PUSH_DIRECTIONS)
    p.add_argument("--push-start", type=float, default=None,
                   help="push start (s) instead of the seed's time, and a trial that ends --after-push after it")
    p.add_argument("--after-push", type=float, default=2.5, help="simulated seconds kept after the push (s)")
    args = p.parse_args()
    if args.repeats < 1:
        p.error(f"--repeats must be at least 1, got {args.repeats}")
    timing = {} if args.push_start is None else {"earliest_s": args.push_start, "spread_s": 0.0, "duration_s": 0.0}
    names = [n for n in args.presets.split(",") if n]
    for n in names:
        check_choice("--presets", n, planner.PRESETS)
    if "study" not in names:
        p.error(f"--presets must include study (its last line is the study planner's), got {args.presets!r}")
    configs = {n: planner.PRESETS[n]() for n in names}
    scenarios = {
        f"walk {args.duration:g} s": experiments.walk_scenario(0, duration_s=args.duration),
        f"push {args.push_direction} seed {args.push_seed}": experiments.push_scenario(
            args.push_seed, args.push_direction, after_push_s=args.after_push, **timing),
    }
    runs = {(name, trial): [] for name in configs for trial in scenarios}
    for _ in range(args.repeats):
        for name, cfg in configs.items():
            cfg = dataclasses.replace(cfg, nthread=args.threads)
            for trial, scenario in scenarios.items():
                ctl = planner.MPCController(cfg)
                traj = run(ctl, scenario)
                runs[name, trial].append((traj, ctl.describe(), cfg.threads))
                ctl.close()
    study_rtf = []
    for (name, trial), done in runs.items():
        rtf = np.array([traj.meta["realtime_factor"] for traj, _, _ in done])
        plan_ms = np.median([d["plan_ms_mean"] for _, d, _ in done])
        traj, d, threads = done[0]
        if name == "study":
            study_rtf.append(float(np.median(rtf)))
        fell = f"fell at {traj.failure_time_s:.2f} s" if traj.failed else "no fall"
        print(f"{name}, {trial}: {threads} threads, real-time factor {np.median(rtf):.2f} (median of {len(rtf)}, "
              f"{rtf.min():.2f}-{rtf.max():.2f}), {plan_ms:.1f} ms per replan (longest "
              f"{max(d['plan_ms_max'] for _, d, _ in done):.1f}), more than one round in {100 * d['extra_fraction']:.0f} % of "
              f"replans, rollout share {d['rollout_fraction']:.2f}, {fell}")
    print(f"study planner real-time factor: {min(study_rtf):.2f}")

if __name__ == "__main__":
    main()
