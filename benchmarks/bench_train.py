"""PPO training env steps per second against raw steps of the same vectorized env, in one run.

The raw loop steps the vectorized env that training uses (``rl.tuned()`` by
default: 16 Go1 envs in one ``DummyVecEnv`` behind ``VecNormalize``) with
uniformly random actions and no learning; it runs once before and once after
training and the mean is reported, so that a background load slows both
alike. Training is ``go1study.rl.train`` for ``--timesteps`` steps (its
``meta.json`` records steps/s over ``model.learn``), into a temporary folder.
The last line is the ratio training/raw: the share of training time that is
simulation rather than learning.

``--vec-env workers,batched`` (the default) repeats the whole measurement for
each vectorized env in the same run (the first is the reference) and prints
each one's training steps/s and its speedup over the first, before the ratio
line of the last one. ``workers`` splits the envs over one process per core
(:class:`go1study.vecenv.WorkerVecEnv`) and trains the same numbers as
``dummy``; ``batched`` steps each process's share in one C call per control
step (:mod:`go1study.batchenv`). ``--rollouts sb3,workers`` (the default) does the same for
each way of collecting rollouts: stable-baselines3's loop, or the env workers running the policy
themselves (:mod:`go1study.sampling`, only with ``batched``). ``--preset tuned,wide`` does the same for each preset (with every
vectorized env named), so two recipes' training speeds are compared in one run; each training also
prints how its wall time splits into rollouts and policy updates (its ``meta.json``).

    python benchmarks/bench_train.py [--timesteps 100000] [--raw-steps 16000] [--preset tuned,wide] [--vec-env batched]
        [--rollouts sb3,workers]
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import platform
import tempfile
import time

import mujoco
import numpy as np
import stable_baselines3
import torch

import go1study
from go1study import rl, training


def raw_steps_per_s(cfg: rl.PPOConfig, n_env_steps: int, seed: int) -> float:
    """Env steps/s of the training vec env under random actions (all envs together)."""
    venv = training.make_vec_env(cfg)  # the very vec env rl.train builds
    try:
        venv.seed(seed)
        venv.reset()
        rng = np.random.default_rng(seed)
        n = venv.num_envs
        calls = max(1, n_env_steps // n)
        actions = rng.uniform(-1.0, 1.0, (calls, n, 12)).astype(np.float32)
        for a in actions[: min(10, calls)]:  # warm-up
            venv.step(a)
        t0 = time.perf_counter()
        for a in actions:
            venv.step(a)  # auto-resets finished envs, as during training
        return calls * n / (time.perf_counter() - t0)
    finally:
        venv.close()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--timesteps", type=int, default=100_000, help="PPO training steps (all envs together)")
    parser.add_argument("--raw-steps", type=int, default=16_000, help="env steps of each raw block")
    parser.add_argument("--preset", default="tuned",
                        help=f"comma-separated presets measured side by side (of {', '.join(sorted(rl.PRESETS))})")
    parser.add_argument("--n-envs", type=int, default=None, help="override the preset's number of envs")
    parser.add_argument("--n-steps", type=int, default=None, help="override the preset's rollout length per env")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--vec-env", default="workers,batched",
                        help="comma-separated vectorized envs to measure side by side (dummy, workers, batched, "
                             "subproc); the first is the reference")
    parser.add_argument("--rollouts", default="sb3,workers",
                        help="comma-separated rollout collections to measure side by side (sb3, workers); "
                             "workers needs --vec-env batched")
    args = parser.parse_args()
    if args.timesteps < 1 or args.raw_steps < 1:
        parser.error(f"--timesteps and --raw-steps must be >= 1, got {args.timesteps} and {args.raw_steps}")

    presets = args.preset.split(",")
    for name in presets:
        if name not in rl.PRESETS:
            parser.error(f"--preset: {name!r} is not one of {', '.join(sorted(rl.PRESETS))}")
    kinds = args.vec_env.split(",")
    for kind in kinds:
        if kind not in ("dummy", "workers", "batched", "subproc"):
            parser.error(f"--vec-env: {kind!r} is not one of dummy, workers, batched, subproc")
    collections = args.rollouts.split(",")
    for how in collections:
        if how not in ("sb3", "workers"):
            parser.error(f"--rollouts: {how!r} is not one of sb3, workers")
    runs = [(p, k, r) for p in presets for k in kinds for r in collections if r == "sb3" or k == "batched"]
    if not runs:
        parser.error("--rollouts workers runs only with --vec-env batched")
    overrides = {"total_timesteps": args.timesteps, "seed": args.seed}
    if args.n_envs is not None:
        overrides["n_envs"] = args.n_envs
    if args.n_steps is not None:
        overrides["n_steps"] = args.n_steps
    cfg = dataclasses.replace(rl.PRESETS[presets[0]](), **overrides)
    torch.set_num_threads(cfg.torch_threads)

    print(f"go1study {go1study.__version__}, mujoco {mujoco.__version__}, sb3 {stable_baselines3.__version__}, "
          f"torch {torch.__version__} ({cfg.torch_threads} thread), python {platform.python_version()}")
    first = None
    for name, kind, how in runs:
        c = dataclasses.replace(rl.PRESETS[name](), vec_env=kind, rollouts=how, **overrides)
        if how == "workers":
            kind = "batched+worker_rollouts"
        if c.batch_size > c.n_steps * c.n_envs:
            c = dataclasses.replace(c, batch_size=c.n_steps * c.n_envs)
        raw, train, meta = measure(c, args.raw_steps, args.seed)
        workers = f", {training.worker_count(c)} workers" if c.vec_env in ("workers", "batched") else ""
        print(f"preset {name}: {c.n_envs} envs ({kind}{workers}), n_steps {c.n_steps}, batch {c.batch_size}, "
              f"{c.n_epochs} epochs, net {list(c.net_arch)}, obs norm {c.normalize_obs}, "
              f"update threads {c.update_threads if c.update_threads is not None else c.torch_threads}")
        print(f"  raw vec-env steps/s (random actions, no learning): {raw[0]:,.0f}  "
              f"(before training {raw[1]:,.0f}, after {raw[2]:,.0f}; {args.raw_steps} steps each)")
        print(f"  PPO training env steps/s (rl.train, {meta['total_timesteps']} steps in {meta['wall_time_s']:.1f} s): "
              f"{train:,.0f}")
        print(f"  of its wall time: rollouts {meta['rollout_wall_s']:.1f} s, policy updates {meta['update_wall_s']:.1f} s")
        if first is None:
            first = (f"{name} {kind}", train)
        else:
            print(f"  training speedup {name} {kind}/{first[0]}: {train / first[1]:.2f}")
    print(f"ratio train/raw: {train / raw[0]:.2f}")


def measure(cfg: rl.PPOConfig, raw_steps: int, seed: int):
    """(raw mean, before, after), training steps/s and the run's meta for one config."""
    raw_before = raw_steps_per_s(cfg, raw_steps, seed)
    with tempfile.TemporaryDirectory(prefix="bench_train_") as tmp:
        out = rl.train(cfg, tmp, progress=False)
        meta = json.loads((out / "meta.json").read_text())
    raw_after = raw_steps_per_s(cfg, raw_steps, seed)
    return (0.5 * (raw_before + raw_after), raw_before, raw_after), float(meta["steps_per_s"]), meta

if __name__ == "__main__":
    main()
