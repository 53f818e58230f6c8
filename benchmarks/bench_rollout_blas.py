"""Rollout collection by the env workers with numpy's BLAS on one thread against BLAS's own choice.

Builds the workers that ``rl.net256()``'s training collects with (16 batched envs over one process
per core, :func:`go1study.sampling.make`) and a fresh policy of the recipe's size, then times
``PolicyShare.collect`` on every share at once, ``--steps`` control steps a block, in blocks that
alternate between the two settings (each setting first in every other pair), so that a background
load and the order slow both alike. It prints each
setting's median env steps per second over its blocks; the last line is the ratio one thread /
BLAS's choice. ``--net 128`` times the 128-unit policy of the other recipes instead.

    python benchmarks/bench_rollout_blas.py [--net 256] [--steps 64] [--repeats 7] [--workers 2]
"""

from __future__ import annotations

import argparse
import os
import statistics
import time

import torch
from stable_baselines3.common.policies import ActorCriticPolicy

import go1study  # noqa: F401  (sets the GL backend before mujoco loads)
from go1study import rl, sampling


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--net", type=int, default=256, help="units of each of the policy's two hidden layers")
    p.add_argument("--steps", type=int, default=64, help="control steps of every env per block")
    p.add_argument("--repeats", type=int, default=7, help="blocks of each setting")
    p.add_argument("--workers", type=int, default=os.cpu_count() or 1, help="processes, this one included")
    args = p.parse_args()
    for name in ("net", "steps", "repeats", "workers"):
        if getattr(args, name) < 1:
            p.error(f"--{name} must be at least 1, got {getattr(args, name)}")
    cfg = rl.net256()
    venv = sampling.make(cfg.env, cfg.n_envs, n_workers=args.workers, seed=0)
    venv.reset()
    policy = ActorCriticPolicy(venv.observation_space, venv.action_space, lambda _: 3e-4,
                               net_arch={"pi": [args.net] * 2, "vf": [args.net] * 2}, log_std_init=cfg.log_std_init)
    with torch.no_grad():
        params = sampling.numpy_policy(policy)
    settings = {"one BLAS thread": 1, "BLAS's own threads": None}
    rates = {name: [] for name in settings}
    n_shares = len(venv.shares)
    for r in range(args.repeats):
        order = list(settings.items())
        for name, blas in order if r % 2 == 0 else order[::-1]:  # each setting first in every other pair
            t0 = time.perf_counter()
            venv.call_shares("collect", [(params, None, cfg.gamma, args.steps, blas)] * n_shares)
            rates[name].append(args.steps * cfg.n_envs / (time.perf_counter() - t0))
    venv.close()
    print(f"{cfg.n_envs} envs over {n_shares} processes, a policy of 2 x {args.net} units, "
          f"{args.repeats} blocks of {args.steps} steps per setting")
    for name, r in rates.items():
        print(f"{name}: {statistics.median(r):,.0f} env steps/s (blocks: {', '.join(f'{x:,.0f}' for x in r)})")
    one, own = (statistics.median(rates[n]) for n in settings)
    print(f"ratio one thread/own threads: {one / own:.2f}")


if __name__ == "__main__":
    main()
