"""Tune PPO with Optuna from the command line: ``python -m go1study.tuning ppo --trials N --timesteps T``."""

from __future__ import annotations

import pandas as pd

from go1study.tuning.ppo import trials_frame, tune_ppo


def main(argv=None) -> None:
    """``python -m go1study.tuning ppo --trials N --timesteps T [--storage URL] [--study-name NAME]``."""
    import argparse

    p = argparse.ArgumentParser(prog="python -m go1study.tuning",
                                description="Tune PPO with Optuna; the study resumes from its SQLite file.")
    sub = p.add_subparsers(dest="cmd", required=True)
    t = sub.add_parser("ppo", help="tune PPO with Optuna (resumes the study in its SQLite file)")
    t.add_argument("--trials", type=int, required=True, help="trials to run now")
    t.add_argument("--timesteps", type=int, required=True, help="training steps per trial")
    t.add_argument("--storage", default=None, help="Optuna storage URL (default: sqlite file in the cache)")
    t.add_argument("--study-name", default="ppo")
    t.add_argument("--seed", type=int, default=0)
    t.add_argument("--eval-seconds", type=float, default=5.0, help="evaluation length per seed (s)")
    t.add_argument("--eval-seeds", type=int, default=1, help="evaluation episodes per trial")
    args = p.parse_args(argv)
    study = tune_ppo(args.trials, args.timesteps, storage=args.storage, study_name=args.study_name, seed=args.seed,
                     eval_seeds=tuple(range(args.eval_seeds)), eval_duration_s=args.eval_seconds)
    frame = trials_frame(study)
    with pd.option_context("display.width", 160, "display.max_columns", 30):
        print(frame.to_string(index=False))
    if any(tr.value is not None for tr in study.trials):
        print(f"best trial {study.best_trial.number}: score {study.best_value:.3f}, params {study.best_params}")
