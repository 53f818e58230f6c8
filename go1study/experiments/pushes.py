"""The push experiment: every controller, direction and seed, its table and its videos."""

from __future__ import annotations

import functools
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path

import pandas as pd

from go1study._validate import check_positive
from go1study.experiments import trials
from go1study.experiments.figures import video
from go1study.experiments.results import write_results
from go1study.experiments.scenarios import push_direction, push_scenario, trial_push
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
    path: Path
    """Where the trials table was written."""


def push_study(name: str, controllers: Sequence[ControllerSpec], directions: Sequence[str], seeds: Sequence[int],
               *, force_n: float = 150.0, duration_push_s: float = 0.2, earliest_s: float = 4.0,
               spread_s: float = 2.0, after_push_s: float = 3.0, band_mps: float | None = None,
               progress: bool = True) -> PushStudy:
    """The push experiment of notebooks 05 and 06: every controller, direction and seed, cached.

    Each trial is :func:`push_scenario` (the push starts at the seed's :func:`push_time`, the
    same moment for every controller). The summaries (:func:`push_summary` with ``band_mps``,
    default ``PUSH_RESPONSE["band"]``) are written to the results table ``name`` together
    with every setting.
    """
    band = PUSH_RESPONSE["band"] if band_mps is None else check_positive("band_mps", band_mps)
    scenarios = [push_scenario(seed, d, force_n=force_n, duration_push_s=duration_push_s, duration_s=0.0,
                               earliest_s=earliest_s, spread_s=spread_s, after_push_s=after_push_s)
                 for d in directions for seed in seeds]
    plan = pd.DataFrame([{"seed": sc.seed, "direction": push_direction(sc.pushes[0].force_n),
                          "push_start_s": sc.pushes[0].start_s, "push_end_s": sc.pushes[0].end_s,
                          "trial_length_s": sc.duration_s} for sc in scenarios])
    trajectories: list = []
    table = trials.sweep(controllers, scenarios, keep=trajectories, progress=progress,
                   summarize=functools.partial(push_summary, band_mps=band))
    path = write_results(name, table, config={
        "seeds": list(seeds), "directions": list(directions), "force_n": force_n,
        "push_duration_s": duration_push_s, "earliest_s": earliest_s, "spread_s": spread_s,
        "after_push_s": after_push_s, "push_response": {**PUSH_RESPONSE, "band": band},
        "controllers": list(controllers)})
    return PushStudy(scenarios=plan, trials=table, trajectories=trajectories, path=path)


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
    """Videos, one per controller, of one seed's push along ``direction``: label -> frames."""
    width, height = size
    videos = {}
    for traj in trajectories:
        push = trial_push(traj)
        if traj.meta["seed"] == seed and push_direction(push.force_n) == direction:
            videos[traj.meta["label"]] = video(traj, fps=fps, width=width, height=height,
                                               start_s=max(0.0, push.start_s - before_s), duration_s=duration_s)
    return videos


