"""The push experiment: every controller, direction and seed, its table and its videos."""

from __future__ import annotations

import functools
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import pandas as pd

from go1study.experiments import trials
from go1study.experiments.configs import PushStudyConfig
from go1study.experiments.figures import video
from go1study.experiments.results import write_results
from go1study.experiments.scenarios import push_direction, trial_push
from go1study.experiments.specs import ControllerSpec
from go1study.experiments.summaries import PUSH_RESPONSE, push_summary
from go1study.experiments.tables import summary_table
from go1study.runner import Trajectory

@dataclass
class PushStudy:
    """What :func:`push_study` returns: the trials' plan, their summaries and trajectories."""

    scenarios: pd.DataFrame
    """One row per push trial: seed, direction, push start and end, trial length."""
    trials: pd.DataFrame
    """One row per (controller, trial): :func:`~go1study.experiments.trials.trial_row` plus :func:`push_summary`."""
    trajectories: list
    """Every :class:`~go1study.runner.Trajectory`, for plots and videos."""
    paths: dict
    """Where the trials were written, by push axis: ``{"x": .../push_x.csv, "y": .../push_y.csv}``."""


def push_study(controllers: Sequence[ControllerSpec], config: PushStudyConfig | None = None, *,
               progress: bool = True) -> PushStudy:
    """The push experiment: every controller, direction and seed of ``config``, cached.

    Each trial is :func:`push_scenario` (the push starts at the seed's :func:`push_time`, the
    same moment for every controller), summarized by :func:`push_summary` within
    ``config.band_mps``. The trials along x go to the results table ``push_x``, those along y to
    ``push_y``, each with its config (default :meth:`PushStudyConfig.study`).
    """
    cfg = PushStudyConfig.study() if config is None else config
    if not isinstance(cfg, PushStudyConfig):
        raise TypeError(f"config must be an experiments.PushStudyConfig, got {cfg!r}")
    scenarios = [cfg.push.scenario(seed, d) for d in cfg.directions for seed in cfg.seeds]
    plan = pd.DataFrame([{"seed": sc.seed, "direction": push_direction(sc.pushes[0].force_n),
                          "push_start_s": sc.pushes[0].start_s, "push_end_s": sc.pushes[0].end_s,
                          "trial_length_s": sc.duration_s} for sc in scenarios])
    trajectories: list = []
    table = trials.sweep(controllers, scenarios, keep=trajectories, progress=progress,
                         summarize=functools.partial(push_summary, band_mps=cfg.band_mps))
    paths = {}
    for axis in dict.fromkeys(d[1] for d in cfg.directions):
        part = table[table["direction"].str[1] == axis].reset_index(drop=True)
        paths[axis] = write_results(f"push_{axis}", part, config=cfg, controllers=controllers,
                                    extra={"push_response": {**PUSH_RESPONSE, "band": cfg.band_mps}})
    return PushStudy(scenarios=plan, trials=table, trajectories=trajectories, paths=paths)


def push_table(trials: pd.DataFrame, directions: Sequence[str], labels: Sequence[str]) -> pd.DataFrame:
    """Mean ± std over seeds of the push response per direction and controller, with counts.

    Adds ``falls after the push`` and ``meets the push bar`` (no failure, and vx back within
    the band of the command within the window: ``push_summary``'s ``meets_push_bar``).
    """
    out = summary_table(trials, ["position_deviation_m", "velocity_overshoot_mps", "settling_time_s"],
                        by=["direction", "controller"], order={"direction": directions, "controller": labels})
    g = trials.groupby(["direction", "controller"])
    out["falls after the push"] = g["failed_after_push"].sum()
    out["meets the push bar"] = g["meets_push_bar"].sum()
    return out


def push_videos(trajectories: Iterable[Trajectory], *, seed: int, direction: str, fps: float,
                size: tuple[int, int], before_s: float = 0.5, duration_s: float = 2.2) -> dict:
    """Videos, one per controller label (its first trajectory), of one seed's push along
    ``direction``: label -> frames."""
    width, height = size
    videos = {}
    for traj in trajectories:
        push = trial_push(traj)
        if traj.meta["seed"] == seed and push_direction(push.force_n) == direction and traj.meta["label"] not in videos:
            videos[traj.meta["label"]] = video(traj, fps=fps, width=width, height=height,
                                               start_s=max(0.0, push.start_s - before_s), duration_s=duration_s)
    return videos


