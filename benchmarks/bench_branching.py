"""Push trials that share their walk (go1study.branching) against the same trials run alone.

Runs one seed's push trials, as the largest-push curves do (every direction, several forces, the
push at the seed's time after notebook 08's walk), first each trial alone with
``go1study.runner.run`` and then branched from one shared walk with ``go1study.branching.run``,
in one process on the same controller, and checks that every branched trajectory equals its
trial run alone. The last line is the wall-time ratio of the two. Run it with nothing else on the
machine: these are wall-clock numbers.

    python benchmarks/bench_branching.py [--controller mpc|ppo] [--planner study] [--seed 100]
                                         [--forces 150,300] [--directions +x,-x,+y,-y] [--after-push 3]
"""

from __future__ import annotations

import argparse
import time

import pandas as pd

import go1study  # noqa: F401  (sets the GL backend before mujoco loads)
from go1study import branching, experiments, planner, runner
from go1study._validate import check_choice


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--controller", default="mpc", choices=("mpc", "ppo"))
    p.add_argument("--planner", default="study", help=f"MPC preset ({', '.join(planner.PRESETS)})")
    p.add_argument("--seed", type=int, default=100, help="the trials' seed (it sets the push time)")
    p.add_argument("--forces", default="150,300", help="comma-separated push forces (N)")
    p.add_argument("--directions", default="+x,-x,+y,-y", help="comma-separated push directions")
    p.add_argument("--earliest", type=float, default=None, help="push-start window's start (s; default notebook 08's)")
    p.add_argument("--after-push", type=float, default=None, help="walking kept after the push (s; default 08's)")
    args = p.parse_args()
    check_choice("--planner", args.planner, planner.PRESETS)
    directions = [d for d in args.directions.split(",") if d]
    for d in directions:
        check_choice("--directions", d, experiments.PUSH_DIRECTIONS)
    forces = [float(f) for f in args.forces.split(",") if f]
    timing = experiments.PushTrialConfig().timing()
    if args.earliest is not None:
        timing.update(earliest_s=args.earliest, spread_s=0.0)
    if args.after_push is not None:
        timing["after_push_s"] = args.after_push
    scenarios = [experiments.push_scenario(args.seed, d, force_n=f, **timing) for d in directions for f in forces]
    spec = experiments.mpc(planner.PRESETS[args.planner]()) if args.controller == "mpc" else experiments.ppo()
    controller = experiments.make_controller(spec)

    t0 = time.perf_counter()
    alone = [runner.run(controller, sc) for sc in scenarios]
    t_alone = time.perf_counter() - t0
    branching.forget()
    t0 = time.perf_counter()
    branched = [branching.run(controller, sc, share="bench") for sc in scenarios]
    t_branched = time.perf_counter() - t0
    for sc, a, b in zip(scenarios, alone, branched):
        pd.testing.assert_frame_equal(a.frame, b.frame, check_exact=True)
    push_s = scenarios[0].pushes[0].start_s
    print(f"{spec.label}, seed {args.seed}: {len(scenarios)} push trials of {scenarios[0].duration_s:.2f} s, the push at "
          f"{push_s:.2f} s; alone {t_alone:.1f} s, branched {t_branched:.1f} s; every branched trajectory equals "
          f"its trial run alone")
    print(f"ratio branched/alone wall time: {t_branched / t_alone:.2f}")


if __name__ == "__main__":
    main()
