"""PPO training: the vectorized env, the learning curve, and the policy folder it writes.

:func:`train` runs stable-baselines3's PPO with a :class:`go1study.rl.PPOConfig` on the env it
names (``dummy``, ``workers``, ``batched`` or ``subproc``; with ``rollouts="workers"``, PPO whose
rollouts the batched env's workers collect, :mod:`go1study.sampling`), times its rollouts and its
policy updates apart, and writes a folder that :class:`go1study.rl.PPOController` loads. ``python -m
go1study.rl train`` is its command line.
"""

from __future__ import annotations

import dataclasses
import io
import json
import os
import pickle
import time
from pathlib import Path

import numpy as np

from go1study import env as go1env
from go1study import rl
from go1study.io import atomic_write_bytes, atomic_write_text, config_to_dict


#: How the policy's Adam steps: its multi-tensor loop, the same numbers as the default per-tensor
#: loop in less time.
ADAM_KWARGS = {"foreach": True}


def worker_count(cfg: rl.PPOConfig) -> int:
    """Worker processes ``cfg`` trains with under ``vec_env="workers"`` or ``"batched"``: ``n_workers``, or
    one per core."""
    n = cfg.n_workers or (os.cpu_count() or 1)
    return max(1, min(n, cfg.n_envs))


def make_vec_env(cfg: rl.PPOConfig):
    """The vectorized env ``cfg`` trains on, behind ``VecNormalize`` when it normalizes."""
    from stable_baselines3.common.env_util import make_vec_env as sb3_make_vec_env
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv, VecMonitor, VecNormalize

    if cfg.rollouts == "workers":
        from go1study import sampling

        venv = sampling.make(cfg.env, cfg.n_envs, n_workers=worker_count(cfg), seed=cfg.seed)
        return VecNormalize(venv, norm_obs=cfg.normalize_obs, norm_reward=cfg.normalize_reward, gamma=cfg.gamma,
                            clip_obs=10.0)
    if cfg.vec_env == "batched":
        from go1study import batchenv

        venv = VecMonitor(batchenv.make(cfg.env, cfg.n_envs, n_workers=worker_count(cfg), seed=cfg.seed))
    else:
        kwargs = {}
        if cfg.vec_env == "workers":
            from go1study.vecenv import WorkerVecEnv

            cls = WorkerVecEnv
            kwargs["n_workers"] = worker_count(cfg)
        else:
            cls = DummyVecEnv if cfg.vec_env == "dummy" else SubprocVecEnv
        venv = sb3_make_vec_env(go1env.Go1WalkEnv, n_envs=cfg.n_envs, seed=cfg.seed, vec_env_cls=cls,
                                env_kwargs={"config": cfg.env}, vec_env_kwargs=kwargs)
    if cfg.normalize_obs or cfg.normalize_reward:
        venv = VecNormalize(venv, norm_obs=cfg.normalize_obs, norm_reward=cfg.normalize_reward,
                            gamma=cfg.gamma, clip_obs=10.0)
    return venv


class _CurveCallback:
    """Collects the learning curve (one row per rollout) and drives a tqdm bar."""

    def __new__(cls, total, progress, threads=(1, 1), snapshot=None):
        import torch
        from stable_baselines3.common.callbacks import BaseCallback

        class Callback(BaseCallback):
            def __init__(self):
                super().__init__()
                self.rows = []
                self.bar = None
                self.t0 = self.mark = time.perf_counter()
                self.wall = {"rollout_wall_s": 0.0, "update_wall_s": 0.0}

            def _lap(self, phase):
                now = time.perf_counter()
                self.wall[phase] += now - self.mark
                self.mark = now

            def _on_training_start(self):
                if progress:
                    from tqdm.auto import tqdm

                    self.bar = tqdm(total=total, unit="step", desc="PPO", smoothing=0.1)

            def _on_step(self):
                if self.bar is not None:
                    self.bar.update(self.training_env.num_envs)
                return True

            def _on_rollout_start(self):
                self._lap("update_wall_s")  # since the last rollout (or the start): its update
                torch.set_num_threads(threads[0])
                if snapshot is not None:  # the model after every update so far, as the final save
                    snapshot(self.model, self.num_timesteps, self.rows)
                    self.mark = time.perf_counter()  # saving is neither rollout nor update

            def _on_rollout_end(self):
                self._lap("rollout_wall_s")
                torch.set_num_threads(threads[1])
                buf = self.model.ep_info_buffer
                self.rows.append({
                    "timesteps": self.num_timesteps,
                    "wall_s": time.perf_counter() - self.t0,
                    "ep_reward_mean": float(np.mean([e["r"] for e in buf])) if buf else np.nan,
                    "ep_length_mean": float(np.mean([e["l"] for e in buf])) if buf else np.nan,
                    "episodes": len(buf),
                })

            def _on_training_end(self):
                self._lap("update_wall_s")
                torch.set_num_threads(threads[0])
                if self.bar is not None:
                    self.bar.close()

        return Callback()


def train(cfg: rl.PPOConfig, out_dir: str | Path, *, progress: bool = True) -> Path:
    """Train PPO with ``cfg`` and save the policy folder to ``out_dir``.

    Args:
        cfg: the run's :class:`PPOConfig`.
        out_dir: folder to write (created; existing files are replaced atomically).
        progress: show a tqdm bar.

    Returns:
        ``out_dir`` as a Path.
    """
    import pandas as pd
    import torch
    from stable_baselines3 import PPO

    if not isinstance(cfg, rl.PPOConfig):
        raise TypeError(f"cfg must be a PPOConfig (see go1study.rl.tuned()), got {cfg!r}")
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    torch.set_num_threads(cfg.torch_threads)
    venv = make_vec_env(cfg)
    policy_kwargs = {"net_arch": {"pi": list(cfg.net_arch), "vf": list(cfg.net_arch)},
                     "log_std_init": cfg.log_std_init, "optimizer_kwargs": dict(ADAM_KWARGS)}
    if cfg.rollouts == "workers":
        from go1study.sampling import WorkerPPO

        algorithm = WorkerPPO
    else:
        algorithm = PPO
    model = algorithm("MlpPolicy", venv, learning_rate=learning_rate_schedule(cfg), n_steps=cfg.n_steps,
                batch_size=cfg.batch_size, n_epochs=cfg.n_epochs, gamma=cfg.gamma, gae_lambda=cfg.gae_lambda,
                clip_range=cfg.clip_range, ent_coef=cfg.ent_coef, vf_coef=cfg.vf_coef,
                max_grad_norm=cfg.max_grad_norm, policy_kwargs=policy_kwargs, seed=cfg.seed, device="cpu",
                verbose=0)
    update_threads = cfg.torch_threads if cfg.update_threads is None else cfg.update_threads or (os.cpu_count() or 1)
    from go1study.runner import git_commit

    commit = git_commit()  # the code that trains: a commit made during a long run is not it
    t0 = time.perf_counter()
    pending = list(cfg.checkpoint_timesteps)

    def snapshot(model, timesteps, rows):
        while pending and timesteps >= pending[0]:
            pending.pop(0)
            save_policy(checkpoint_dir(out, timesteps), model, venv, cfg, time.perf_counter() - t0, pd.DataFrame(rows),
                        commit=commit)

    callback = _CurveCallback(cfg.total_timesteps, progress, (cfg.torch_threads, update_threads),
                              snapshot if pending else None)
    # The policy's Normal distribution checks its arguments on every step by default; they come from
    # the network, and the checks cost time on every step. The numbers do not change.
    validate = torch.distributions.Distribution._validate_args
    torch.distributions.Distribution.set_default_validate_args(False)
    try:
        model.learn(total_timesteps=cfg.total_timesteps, callback=callback)
    finally:
        torch.distributions.Distribution.set_default_validate_args(validate)
    wall = time.perf_counter() - t0
    save_policy(out, model, venv, cfg, wall, pd.DataFrame(callback.rows), callback.wall, commit=commit)
    venv.close()
    return out


def learning_rate_schedule(cfg: rl.PPOConfig):
    """The step size stable-baselines3 gets: ``cfg.learning_rate``, or a linear schedule of the
    training's remaining fraction down to ``cfg.learning_rate_final``."""
    if cfg.learning_rate_final is None:
        return cfg.learning_rate
    from stable_baselines3.common.utils import LinearSchedule

    return LinearSchedule(cfg.learning_rate, cfg.learning_rate_final, 1.0)


def checkpoint_dir(out: str | Path, timesteps: int) -> Path:
    """The folder of the snapshot a training run into ``out`` saved after ``timesteps`` steps."""
    return Path(out) / "checkpoints" / f"step_{int(timesteps):09d}"


def checkpoint_dirs(out: str | Path) -> list[Path]:
    """Every snapshot a training run into ``out`` saved, in the order of their timesteps."""
    root = Path(out) / "checkpoints"
    return sorted(d for d in root.glob("step_*") if (d / rl.POLICY_FILES["weights"]).is_file()) if root.is_dir() else []


def save_policy(out: Path, model, venv, cfg: rl.PPOConfig, wall_s: float, curve, phases: dict | None = None, *,
                commit: str | None = None) -> None:
    """Write a policy folder (:data:`go1study.rl.POLICY_FILES`): weights, normalization, config, meta, curve;
    ``commit`` is the code's git commit (default: the checkout's now)."""
    import mujoco
    import stable_baselines3
    import torch

    import go1study
    from go1study.io import atomic_write_csv
    from go1study.runner import git_commit

    out.mkdir(parents=True, exist_ok=True)
    # Through memory and a unique temporary file each, so that two runs writing the same folder at
    # once (two notebooks training the same config, say) cannot move each other's files.
    weights = io.BytesIO()
    model.save(weights)
    atomic_write_bytes(out / rl.POLICY_FILES["weights"], weights.getvalue())
    if hasattr(venv, "obs_rms"):
        atomic_write_bytes(out / rl.POLICY_FILES["normalization"], pickle.dumps(venv))  # as VecNormalize.save
    atomic_write_text(out / rl.POLICY_FILES["config"], json.dumps(config_to_dict(cfg), indent=2))
    meta = {"seed": cfg.seed, "total_timesteps": int(model.num_timesteps), "wall_time_s": wall_s,
            "steps_per_s": model.num_timesteps / wall_s, **(phases or {}), "package_version": go1study.__version__,
            "git_commit": commit or git_commit(), "sb3_version": stable_baselines3.__version__,
            "torch_version": torch.__version__, "mujoco_version": mujoco.__version__,
            "cpu_count": os.cpu_count()}
    atomic_write_text(out / rl.POLICY_FILES["meta"], json.dumps(meta, indent=2))
    atomic_write_csv(out / rl.POLICY_FILES["curve"], curve)


def main(argv=None) -> None:
    """``python -m go1study.rl train --preset long --out DIR [--timesteps N] [--seed S] [--checkpoint-every N]``:
    train a preset (:data:`go1study.rl.PRESETS`), then judge its candidates (:mod:`go1study.checkpoints`)."""
    import argparse

    p = argparse.ArgumentParser(prog="python -m go1study.rl", description=main.__doc__)
    sub = p.add_subparsers(dest="cmd", required=True)
    t = sub.add_parser("train", help="train a PPO policy")
    t.add_argument("--preset", choices=sorted(rl.PRESETS), default=rl.STUDY_RECIPE)
    t.add_argument("--out", required=True)
    t.add_argument("--timesteps", type=int, default=None)
    t.add_argument("--seed", type=int, default=None)
    t.add_argument("--checkpoint-every", type=int, default=None,
                   help="save a snapshot every N steps (replaces the preset's checkpoint_timesteps)")
    t.add_argument("--no-choose", action="store_true",
                   help="keep the final policy and leave the saved checkpoints unjudged (go1study.checkpoints)")
    args = p.parse_args(argv)
    cfg = rl.PRESETS[args.preset]()
    if args.timesteps is not None:
        kept = tuple(t for t in cfg.checkpoint_timesteps if t < args.timesteps)
        if kept != cfg.checkpoint_timesteps:
            print(f"--timesteps {args.timesteps}: the preset's candidates at or after it are left out "
                  f"({len(cfg.checkpoint_timesteps) - len(kept)} of {len(cfg.checkpoint_timesteps)})")
        cfg = dataclasses.replace(cfg, total_timesteps=args.timesteps, checkpoint_timesteps=kept)
    if args.seed is not None:
        cfg = dataclasses.replace(cfg, seed=args.seed)
    if args.checkpoint_every is not None:
        if args.checkpoint_every < 1:
            p.error(f"--checkpoint-every must be a positive number of steps, got {args.checkpoint_every}")
        cfg = dataclasses.replace(cfg, checkpoint_timesteps=tuple(range(args.checkpoint_every, cfg.total_timesteps,
                                                                        args.checkpoint_every)))
    out = train(cfg, args.out)
    print(f"saved policy to {out}")
    if cfg.checkpoint_timesteps and not args.no_choose:
        from go1study import checkpoints

        print(checkpoints.choose(out).to_string(index=False))
