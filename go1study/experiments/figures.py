"""Trajectories for plots and videos: tidy time series, push-aligned signals, the push figure, frames."""

from __future__ import annotations

from collections.abc import Iterable, Sequence

import mujoco
import numpy as np
import pandas as pd

from go1study import model as go1
from go1study._validate import check_positive
from go1study.experiments.scenarios import push_direction, trial_push
from go1study.runner import Trajectory

def timeseries(trajs: Iterable[Trajectory], columns: Sequence[str] = ("vx", "vy"), *,
               align_to_push: bool = False) -> pd.DataFrame:
    """One tidy frame of several trajectories: ``controller``, ``seed``, ``t`` and ``columns``.

    With ``align_to_push``, ``t_from_push_s`` is time since the trial's push start,
    and ``direction`` the push's direction.
    """
    parts = []
    for traj in trajs:
        f = traj.frame[["t", *columns]].copy()
        f.insert(0, "controller", traj.meta.get("label", traj.meta["controller"].get("controller")))
        f.insert(1, "seed", traj.meta["seed"])
        f.insert(2, "scene", traj.meta["scenario"]["scene"]["name"])
        if align_to_push:
            push = trial_push(traj)
            f["t_from_push_s"] = f["t"] - push.start_s
            f["direction"] = push_direction(push.force_n)
        parts.append(f)
    if not parts:
        raise ValueError("no trajectories given")
    return pd.concat(parts, ignore_index=True)


#: One colour per controller in every figure.
PALETTE = {"RL": "tab:blue", "MPC": "tab:orange", "stand": "tab:gray"}


def palette(labels: Iterable[str]) -> dict[str, str]:
    """:data:`PALETTE` for the given controller labels, other labels in matplotlib's cycle."""
    labels = list(dict.fromkeys(labels))
    return {c: PALETTE.get(c, f"C{i + 2}") for i, c in enumerate(labels)}


def push_aligned(trajs: Iterable[Trajectory], *, baseline_s: float = 1.0) -> pd.DataFrame:
    """Push trials on a common clock, with the signals the push figures show.

    Columns: ``controller``, ``seed``, ``direction``, ``t_from_push_s`` (time
    since the push start), ``push_end_s`` (its end on that clock), ``vx``, ``vy``,
    ``v_along_mps`` (CoM velocity along the push axis), and ``deviation_m`` (CoM
    position along the push axis minus its straight-line trend over the
    ``baseline_s`` before the push, as in ``metrics.position_deviation``).
    """
    check_positive("baseline_s", baseline_s)
    parts = []
    for traj in trajs:
        push = trial_push(traj)
        direction = push_direction(push.force_n)
        axis = direction[1]
        f = traj.frame
        t = f["t"].to_numpy()
        pre = (t >= push.start_s - baseline_s) & (t < push.start_s)
        if pre.sum() < 2:
            raise ValueError(f"need two samples in the {baseline_s} s before the push at {push.start_s} s")
        slope, icpt = np.polyfit(t[pre], f[axis].to_numpy()[pre], 1)
        parts.append(pd.DataFrame({
            "controller": traj.meta.get("label", "?"), "seed": traj.meta["seed"], "direction": direction,
            "t_from_push_s": np.round(t - push.start_s, 6), "push_end_s": push.duration_s,
            "vx": f["vx"].to_numpy(), "vy": f["vy"].to_numpy(), "v_along_mps": f[f"v{axis}"].to_numpy(),
            "deviation_m": f[axis].to_numpy() - (slope * t + icpt)}))
    if not parts:
        raise ValueError("no trajectories given")
    return pd.concat(parts, ignore_index=True)


def plot_push_response(aligned: pd.DataFrame, *, directions: Sequence[str], before_s: float = 1.0,
                       after_s: float = 2.5, paper_deviation: dict | None = None, force_n: float | None = None):
    """Velocity along the push and position deviation through the push, one column per direction.

    Lines are means over seeds, bands one standard deviation. ``paper_deviation``
    (``{"+x": {"RL": 0.4, "MPC": 0.65}}``) draws the paper's deviations as dashed lines.

    Returns:
        The matplotlib figure.
    """
    import matplotlib.pyplot as plt
    import seaborn as sns

    fig, axes = plt.subplots(2, len(directions), figsize=(5.5 * len(directions), 6.5), sharex=True, squeeze=False)
    window = aligned[(aligned["t_from_push_s"] >= -before_s) & (aligned["t_from_push_s"] <= after_s)]
    colours = palette(aligned["controller"])
    for j, d in enumerate(directions):
        part = window[window["direction"] == d]
        axis = d[1]
        for i, (col, label) in enumerate([("v_along_mps", f"CoM v{axis} (m/s)"),
                                          ("deviation_m", f"{axis} − pre-push trend (m)")]):
            ax = axes[i, j]
            if not part.empty:
                ax.axvspan(0.0, float(part["push_end_s"].iloc[0]), color="tab:red", alpha=0.15, label="push")
                sns.lineplot(data=part, x="t_from_push_s", y=col, hue="controller", palette=colours,
                             errorbar="sd", ax=ax)
            if col == "deviation_m" and paper_deviation and d in paper_deviation:
                sign = 1.0 if d[0] == "+" else -1.0
                for ctrl, value in paper_deviation[d].items():
                    ax.axhline(sign * value, color=colours.get(ctrl, PALETTE.get(ctrl, "k")), linestyle="--",
                               label=f"paper {ctrl}: {value:g}")
            title = f"push along {d.replace('-', '−')}" + (f", {force_n:g} N" if force_n else "")
            ax.set(xlabel="time since the push starts (s)", ylabel=label,
                   title=f"{title}: {'velocity' if i == 0 else 'position deviation'}")
            if ax.get_legend() is not None:
                ax.legend(loc="best", fontsize="small")
    fig.tight_layout()
    return fig


def trajectory_model(traj: Trajectory) -> mujoco.MjModel:
    """The MjModel a trajectory was simulated on (for videos), rebuilt from its metadata."""
    sc = traj.meta["scenario"]
    scene = go1.SceneConfig(**sc["scene"])
    model_cfg = go1.ModelConfig(**sc["model"])
    return go1.make_model(scene, model_cfg)


def video(traj: Trajectory, *, fps: float = 20.0, width: int = 320, height: int = 240, start_s: float = 0.0,
          duration_s: float | None = None, camera: str = "follow") -> list[np.ndarray]:
    """Frames of a trajectory between ``start_s`` and ``start_s + duration_s`` (for ``mediapy.show_video``).

    Software rendering costs about 0.3 s a frame on 2 cores: ``duration_s × fps`` frames.
    """
    from go1study import render

    f = traj.frame
    end = f["t"].iloc[-1] if duration_s is None else start_s + duration_s
    part = f[(f["t"] >= start_s - 1e-9) & (f["t"] <= end + 1e-9)]
    if part.empty:
        raise ValueError(f"no rows between {start_s} s and {end} s (the trial spans "
                         f"{f['t'].iloc[0]:g}..{f['t'].iloc[-1]:g} s)")
    return render.render_trajectory(trajectory_model(traj), part, fps=fps, width=width, height=height,
                                    camera=camera)


