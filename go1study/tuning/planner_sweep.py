"""The planner's grid sweep: :class:`~go1study.planner.PlannerConfig` variants walked over seeds, cached.

:func:`sweep_planner` runs every combination of a grid (candidates × horizon × exploration ×
knots, or any other fields) over seeds through :func:`go1study.experiments.run_many`, so every
trial is cached by the hash of its config and scenario and an interrupted sweep resumes.
:func:`summarize_sweep` folds the seeds; :func:`choose` picks the best config.
"""

from __future__ import annotations

import dataclasses
import itertools
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path

import numpy as np
import pandas as pd

from go1study import metrics
from go1study import planner as plannerlib
from go1study._validate import check_positive, check_real

#: Columns of :func:`sweep_planner`'s frame besides the grid's own.
SWEEP_COLUMNS = ("label", "seed", "duration_s", "mean_vx_mps", "vx_tracking_error_mps", "vy_variance", "fell",
                 "failure_time_s", "plan_ms_mean", "rollout_fraction", "realtime_factor", "trial_key")
_PLANNER_FIELDS = tuple(f.name for f in dataclasses.fields(plannerlib.PlannerConfig) if f.name != "cost")


def _check_grid(grid) -> dict[str, list]:
    if not isinstance(grid, Mapping) or not grid:
        raise TypeError(f"grid must be a non-empty dict of PlannerConfig field -> list of values, got {grid!r}")
    out = {}
    for key, values in grid.items():
        if key not in _PLANNER_FIELDS:
            raise ValueError(f"grid key {key!r} is not a PlannerConfig field; allowed: {list(_PLANNER_FIELDS)}")
        if isinstance(values, (str, bytes)) or not isinstance(values, Iterable):
            raise TypeError(f"grid[{key!r}] must be a list of values, got {values!r}")
        values = list(values)
        if not values:
            raise ValueError(f"grid[{key!r}] must not be empty")
        out[key] = values
    return out


def grid_configs(base: plannerlib.PlannerConfig,
                 grid: Mapping[str, Sequence]) -> list[tuple[dict, plannerlib.PlannerConfig]]:
    """Every combination of ``grid`` applied to ``base``: a list of ``(values, config)`` pairs."""
    if not isinstance(base, plannerlib.PlannerConfig):
        raise TypeError(f"base must be a PlannerConfig (see go1study.planner.tuned()), got {base!r}")
    grid = _check_grid(grid)
    keys = list(grid)
    return [(dict(zip(keys, combo)), dataclasses.replace(base, **dict(zip(keys, combo))))
            for combo in itertools.product(*(grid[k] for k in keys))]


def sweep_label(values: Mapping) -> str:
    """A short readable name of one grid point, e.g. ``n_samples=16 horizon_s=0.3``."""
    return " ".join(f"{k}={v:g}" if isinstance(v, float) else f"{k}={v}" for k, v in values.items())


def sweep_planner(base: plannerlib.PlannerConfig, grid: Mapping[str, Sequence], *, seeds: Sequence[int] = (0,),
                  duration_s: float = 4.0, after_s: float | None = None, root: str | Path | None = None,
                  progress: bool = True, executor=None) -> pd.DataFrame:
    """Run every grid point of planner settings over ``seeds`` (cached) and tabulate the walks.

    Each trial is ``experiments.run_cached(experiments.mpc(cfg, label=...),
    experiments.walk_scenario(seed, duration_s=duration_s))``: a straight walk at
    0.5 m/s on flat ground, cached by the hash of the planner config and the
    scenario, so a rerun loads finished trials and an interrupted sweep resumes.

    Args:
        base: the config every grid point starts from (e.g. :func:`go1study.planner.tuned`).
        grid: PlannerConfig field -> values, e.g. ``{"n_samples": [16, 32], "horizon_s": [0.2, 0.3]}``.
        seeds: scenario seeds of each grid point.
        duration_s: simulated length of each walk (s).
        after_s: start-up time skipped in the velocity statistics (default: a quarter of
            the walk, at most 2 s).
        root: cache folder of the trials (default ``cache_dir()/trials``, shared with the
            experiments).
        progress: show a tqdm bar over trials.
        executor: where the trials run (:mod:`go1study.executor`; default ``GO1STUDY_EXECUTOR``'s).

    Returns:
        One row per (grid point, seed): the grid values, then :data:`SWEEP_COLUMNS`:
        ``vx_tracking_error_mps`` is |mean vx − command| after ``after_s``; ``fell`` the
        paper's failure; ``plan_ms_mean`` the wall time per replan (ms) and
        ``realtime_factor`` simulated over wall seconds, both as measured when the trial ran.
    """
    from go1study import experiments

    check_positive("duration_s", duration_s)
    if isinstance(seeds, (int, np.integer)) or not all(isinstance(s, (int, np.integer)) for s in seeds):
        raise TypeError(f"seeds must be a list of ints, got {seeds!r}")
    after = min(2.0, 0.25 * duration_s) if after_s is None else check_real("after_s", after_s, min_value=0.0)
    if after >= duration_s:
        raise ValueError(f"after_s must be < duration_s={duration_s}, got {after}")
    points = grid_configs(base, grid)
    jobs = [(values, cfg, int(seed)) for values, cfg in points for seed in seeds]
    pairs = [(experiments.mpc(cfg, label=sweep_label(values)), experiments.walk_scenario(seed, duration_s=duration_s))
             for values, cfg, seed in jobs]
    trajectories = experiments.run_many(pairs, root=None if root is None else Path(root), executor=executor,
                                        progress=progress, desc="planner sweep")
    for spec, _ in pairs[::max(1, len(seeds))]:
        experiments.release(spec)  # free each grid point's rollout threads (a later run rebuilds them)
    rows = []
    for (values, cfg, seed), (spec, scenario), traj in zip(jobs, pairs, trajectories):
        f, ctl = traj.frame, traj.meta["controller"]
        t = f["t"].to_numpy()
        mean_vx = metrics.mean_forward_velocity(t, f["vx"], after_s=after)
        rows.append({**values, "label": spec.label, "seed": seed, "duration_s": duration_s, "mean_vx_mps": mean_vx,
                     "vx_tracking_error_mps": abs(mean_vx - scenario.command_vx_mps),
                     "vy_variance": metrics.lateral_velocity_variance(t, f["vy"], after_s=after),
                     "fell": traj.failed, "failure_time_s": traj.failure_time_s,
                     "plan_ms_mean": ctl.get("plan_ms_mean", np.nan),
                     "rollout_fraction": ctl.get("rollout_fraction", np.nan),
                     "realtime_factor": traj.meta["realtime_factor"],
                     "trial_key": experiments.trial_key(spec, scenario)})
    return pd.DataFrame(rows, columns=list(_check_grid(grid)) + list(SWEEP_COLUMNS))


def _grid_keys(df: pd.DataFrame) -> list[str]:
    keys = [c for c in df.columns if c in _PLANNER_FIELDS]
    if not keys:
        raise ValueError(f"df has no PlannerConfig field columns; pass the frame of sweep_planner (columns: "
                         f"{list(df.columns)})")
    return keys


def summarize_sweep(df: pd.DataFrame) -> pd.DataFrame:
    """One row per grid point, seeds folded: falls, fall rate, mean tracking error, compute, real-time factor."""
    if not isinstance(df, pd.DataFrame) or df.empty:
        raise ValueError("df must be a non-empty DataFrame from sweep_planner")
    keys = _grid_keys(df)
    return (df.groupby(keys, as_index=False, sort=True)
            .agg(label=("label", "first"), seeds=("seed", "nunique"), falls=("fell", "sum"),
                 fall_rate=("fell", "mean"), vx_tracking_error_mps=("vx_tracking_error_mps", "mean"),
                 mean_vx_mps=("mean_vx_mps", "mean"), vy_variance=("vy_variance", "mean"),
                 plan_ms_mean=("plan_ms_mean", "mean"), realtime_factor=("realtime_factor", "mean"))
            .astype({"falls": int}))


def choose(df: pd.DataFrame, *, tracking_tolerance_mps: float = 0.02) -> pd.Series:
    """The best grid point of a sweep: fewest falls, then tracking error, then compute.

    Among the grid points with the fewest falls (over all seeds), those whose mean
    tracking error is within ``tracking_tolerance_mps`` of the best count as equally
    good, and the one with the least wall time per replan wins (ties: lower error).

    Args:
        df: the frame of :func:`sweep_planner` (one row per trial).
        tracking_tolerance_mps: velocity errors closer than this are treated as a tie (m/s).

    Returns:
        The winner's row of :func:`summarize_sweep` (grid values, falls, error, compute).
        Build its config with :func:`config_of`.
    """
    check_real("tracking_tolerance_mps", tracking_tolerance_mps, min_value=0.0)
    s = summarize_sweep(df)
    s = s[s["falls"] == s["falls"].min()]
    s = s[s["vx_tracking_error_mps"] <= s["vx_tracking_error_mps"].min() + tracking_tolerance_mps]
    return s.sort_values(["plan_ms_mean", "vx_tracking_error_mps"]).iloc[0]


def config_of(base: plannerlib.PlannerConfig, row: pd.Series | Mapping) -> plannerlib.PlannerConfig:
    """``base`` with the grid values of a sweep row (e.g. :func:`choose`'s winner) applied."""
    values = {k: row[k] for k in _PLANNER_FIELDS if k in row}
    if not values:
        raise ValueError(f"row has no PlannerConfig field; got keys {list(row.keys())}")
    clean = {}
    for k, v in values.items():
        v = v.item() if hasattr(v, "item") else v
        clean[k] = int(v) if isinstance(v, float) and k in ("n_samples", "n_knots", "solver_iterations",
                                                            "refine_iterations", "n_elite", "nthread") else v
    return dataclasses.replace(base, **clean)
