"""Tuning both controllers: Optuna for PPO (as the paper did), a cached grid sweep for the planner.

* :mod:`~go1study.tuning.ppo`: :func:`tune_ppo` samples a :class:`PPOSearchSpace` around
  :func:`go1study.rl.tuned`, trains each trial and scores it with :func:`evaluate_policy`;
  the study lives in an SQLite file, so it resumes and several processes can share it::

      python -m go1study.tuning ppo --trials 20 --timesteps 300000

  Optuna is an optional extra: ``pip install -e '.[tune]'`` (``make venv`` installs it).
* :mod:`~go1study.tuning.planner_sweep`: :func:`sweep_planner` runs a grid of
  :class:`~go1study.planner.PlannerConfig` variants over seeds, every trial cached;
  :func:`summarize_sweep` folds the seeds, :func:`choose` picks the best config.
* :mod:`~go1study.tuning.cli`: the command line above.
"""

from go1study.tuning.cli import main
from go1study.tuning.planner_sweep import (
    SWEEP_COLUMNS,
    choose,
    config_of,
    grid_configs,
    summarize_sweep,
    sweep_label,
    sweep_planner,
)
from go1study.tuning.ppo import (
    PPOSearchSpace,
    config_from_params,
    default_storage,
    ensure_trained,
    evaluate_policy,
    require_optuna,
    suggest_ppo_config,
    tracking_score,
    trained_with,
    trials_frame,
    tune_ppo,
)

__all__ = ["SWEEP_COLUMNS", "PPOSearchSpace", "choose", "config_from_params", "config_of", "default_storage",
           "ensure_trained", "evaluate_policy", "grid_configs", "main", "require_optuna", "suggest_ppo_config",
           "summarize_sweep", "sweep_label", "sweep_planner", "tracking_score", "trained_with", "trials_frame",
           "tune_ppo"]
