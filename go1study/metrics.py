"""Metrics of a trial, as pure functions of arrays (or of a trajectory frame).

The paper defines cost of transport and failure precisely, but not overshoot
or settling time; our definitions are in the docstrings below and every
notebook quotes them beside its numbers.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from go1study import gait
from go1study._validate import check_array, check_bool, check_positive, check_real
from go1study.model import LEGS

#: The paper's mass for the cost of transport (kg) and gravity (m/s²).
PAPER_MASS_KG = 12.0
GRAVITY = 9.81


def _same_length(**arrays) -> int:
    lengths = {k: len(v) for k, v in arrays.items()}
    if len(set(lengths.values())) != 1:
        raise ValueError(f"arrays must have the same length, got {lengths}")
    n = next(iter(lengths.values()))
    if n == 0:
        raise ValueError(f"arrays must not be empty, got lengths {lengths}")
    return n


def _check_frame(frame, columns: list[str]) -> None:
    if not isinstance(frame, pd.DataFrame):
        raise TypeError(f"frame must be a pandas DataFrame (a runner Trajectory.frame), got {type(frame).__name__}")
    missing = [c for c in columns if c not in frame.columns]
    if missing:
        raise ValueError(f"frame lacks columns {missing}; pass a go1study.runner Trajectory.frame")


def distance_travelled(x, y) -> float:
    """Net horizontal displacement (m) from the first to the last sample of CoM ``x, y``."""
    x, y = check_array("x", x, ndim=1), check_array("y", y, ndim=1)
    _same_length(x=x, y=y)
    return float(np.hypot(x[-1] - x[0], y[-1] - y[0]))


def mechanical_energy(torque, joint_vel, dt_s: float, *, positive_only: bool = True) -> float:
    """Actuator energy (J): sum over steps and joints of power × dt.

    Args:
        torque: (T, J) actuator torques (N·m).
        joint_vel: (T, J) joint velocities (rad/s).
        dt_s: sample period (s).
        positive_only: the paper's choice: negative (braking) power counts as 0.
            With False, |τ·q̇| is summed instead (the other convention in use).
    """
    tau = check_array("torque", torque, ndim=2)
    qd = check_array("joint_vel", joint_vel, ndim=2)
    if tau.shape != qd.shape:
        raise ValueError(f"torque and joint_vel must have the same shape, got {tau.shape} and {qd.shape}")
    dt_s = check_positive("dt_s", dt_s)
    positive_only = check_bool("positive_only", positive_only)
    power = tau * qd
    power = np.maximum(power, 0.0) if positive_only else np.abs(power)
    return float(power.sum() * dt_s)


def cost_of_transport(torque, joint_vel, dt_s: float, distance_m: float, *, mass_kg: float = PAPER_MASS_KG,
                      gravity: float = GRAVITY, positive_only: bool = True) -> float:
    """Cost of transport, the paper's formula: Σ_t Σ_j max(0, τ·q̇)·Δt / (m·g·d).

    Args:
        torque, joint_vel: (T, J) arrays (N·m, rad/s).
        dt_s: sample period (s).
        distance_m: distance travelled (m), > 0.
        mass_kg: robot mass (the paper uses 12.0 kg; the model's own is about 12.74 kg).
        gravity: gravitational acceleration (m/s²).
        positive_only: True for the paper's max(0, τ·q̇); False for the |τ·q̇| variant.
    """
    distance_m = check_positive("distance_m", distance_m)
    mass_kg = check_positive("mass_kg", mass_kg)
    gravity = check_positive("gravity", gravity)
    energy = mechanical_energy(torque, joint_vel, dt_s, positive_only=positive_only)
    return energy / (mass_kg * gravity * distance_m)


def _window(t, after_s, before_s=None):
    t = check_array("t", t, ndim=1)
    mask = t >= after_s
    if before_s is not None:
        mask &= t < before_s
    if not mask.any():
        raise ValueError(f"no samples with t >= {after_s} s (t spans {t.min():g}..{t.max():g} s)")
    return mask


def mean_forward_velocity(t, vx, *, after_s: float = 2.0) -> float:
    """Mean CoM forward velocity (m/s) over samples with ``t >= after_s`` (skips the start-up)."""
    vx = check_array("vx", vx, ndim=1)
    check_real("after_s", after_s, min_value=0.0)
    mask = _window(t, after_s)
    _same_length(t=mask, vx=vx)
    return float(vx[mask].mean())


def lateral_velocity_variance(t, vy, *, after_s: float = 2.0) -> float:
    """Variance (m²/s²) of the CoM lateral velocity over samples with ``t >= after_s``.

    The paper's standardized-task metric (RL 0.0012, MPC 0.056).
    """
    vy = check_array("vy", vy, ndim=1)
    check_real("after_s", after_s, min_value=0.0)
    mask = _window(t, after_s)
    _same_length(t=mask, vy=vy)
    return float(vy[mask].var())


def trailing_mean(t, v, window_s: float) -> np.ndarray:
    """Causal moving average of ``v`` over the last ``window_s`` seconds (0 returns ``v``)."""
    t, v = check_array("t", t, ndim=1), check_array("v", v, ndim=1)
    _same_length(t=t, v=v)
    check_real("window_s", window_s, min_value=0.0)
    if window_s == 0 or len(t) < 2:
        return v.copy()
    dt = float(np.median(np.diff(t)))
    n = max(1, int(round(window_s / dt)))
    c = np.cumsum(np.insert(v, 0, 0.0))
    out = np.empty_like(v)
    idx = np.arange(len(v))
    lo = np.maximum(0, idx - n + 1)
    out[:] = (c[idx + 1] - c[lo]) / (idx + 1 - lo)
    return out


def push_response(t, v, *, push_start_s: float, push_end_s: float, reference: float | None = None,
                  band: float = 0.1, window_s: float = 2.0, smooth_s: float = 0.2,
                  baseline_s: float = 1.0) -> dict[str, float]:
    """Overshoot and settling time of a velocity signal after a push.

    Definitions (used verbatim by the notebooks):

    * the signal is first smoothed by a trailing mean over ``smooth_s`` seconds
      (a trot makes the CoM velocity oscillate within each stride);
    * ``reference`` is the value the signal should return to; by default the
      mean of the raw signal over the ``baseline_s`` seconds before the push;
    * **overshoot** = peak |smoothed v − reference| from the push start to
      ``window_s`` after the push end (same units as ``v``);
    * **settling time** = time from the push end until the smoothed signal
      enters the band |v − reference| <= ``band`` and stays there until the end
      of the window; ``inf`` if it is outside the band at the window's end.

    Returns:
        ``{"reference", "overshoot", "settling_time_s", "settled"}``.
    """
    t, v = check_array("t", t, ndim=1), check_array("v", v, ndim=1)
    _same_length(t=t, v=v)
    push_start_s = check_real("push_start_s", push_start_s, min_value=0.0)
    push_end_s = check_real("push_end_s", push_end_s, min_value=push_start_s)
    band = check_positive("band", band)
    window_s = check_positive("window_s", window_s)
    check_real("smooth_s", smooth_s, min_value=0.0)
    check_positive("baseline_s", baseline_s)
    if reference is None:
        pre = (t >= push_start_s - baseline_s) & (t < push_start_s)
        if not pre.any():
            raise ValueError(f"no samples in the {baseline_s} s before push_start_s={push_start_s}; "
                             "pass reference= or start the push later")
        reference = float(v[pre].mean())
    else:
        reference = check_real("reference", reference)
    vs = trailing_mean(t, v, smooth_s)
    during = (t >= push_start_s) & (t <= push_end_s + window_s)
    if not during.any():
        raise ValueError(f"no samples between the push start {push_start_s} s and {push_end_s + window_s} s")
    dev = np.abs(vs - reference)
    overshoot = float(dev[during].max())
    after = (t >= push_end_s) & (t <= push_end_s + window_s)
    ta, da = t[after], dev[after]
    if len(ta) == 0 or da[-1] > band:
        settling = float("inf")
    else:
        outside = np.flatnonzero(da > band)
        settling = 0.0 if len(outside) == 0 else float(ta[min(outside[-1] + 1, len(ta) - 1)] - push_end_s)
    return {"reference": reference, "overshoot": overshoot, "settling_time_s": settling,
            "settled": bool(np.isfinite(settling))}


def position_deviation(t, x, *, push_start_s: float, window_s: float = 2.0, baseline_s: float = 1.0) -> float:
    """Peak deviation (m) of position ``x`` from its pre-push straight-line trend.

    The trend is a least-squares line through ``x`` over the ``baseline_s``
    seconds before the push, extrapolated to ``window_s`` past the push start.
    """
    t, x = check_array("t", t, ndim=1), check_array("x", x, ndim=1)
    _same_length(t=t, x=x)
    push_start_s = check_real("push_start_s", push_start_s, min_value=0.0)
    window_s = check_positive("window_s", window_s)
    baseline_s = check_positive("baseline_s", baseline_s)
    pre = (t >= push_start_s - baseline_s) & (t < push_start_s)
    if pre.sum() < 2:
        raise ValueError(f"need at least two samples in the {baseline_s} s before push_start_s={push_start_s}")
    slope, icpt = np.polyfit(t[pre], x[pre], 1)
    post = (t >= push_start_s) & (t <= push_start_s + window_s)
    if not post.any():
        raise ValueError(f"no samples between push_start_s={push_start_s} s and {push_start_s + window_s} s "
                         f"(t spans {t.min():g}..{t.max():g} s)")
    return float(np.max(np.abs(x[post] - (slope * t[post] + icpt))))


def failure_time(t, failed) -> float | None:
    """First time (s) at which ``failed`` is true, or None when it never is."""
    t = check_array("t", t, ndim=1)
    failed = check_array("failed", failed, ndim=1).astype(bool)
    _same_length(t=t, failed=failed)
    idx = np.flatnonzero(failed)
    return float(t[idx[0]]) if len(idx) else None


#: Each joint kind and the suffix of its columns in a runner frame (``tau_FL_calf`` is a knee).
_KIND_PART = {"abduction": "hip", "hip": "thigh", "knee": "calf"}


def rms_torque_by_joint_kind(frame: pd.DataFrame) -> dict[str, float]:
    """RMS actuator torque (N·m) over the trial for abduction, hip and knee joints (all legs pooled)."""
    _check_frame(frame, ["t"])
    out = {}
    for kind, part in _KIND_PART.items():
        cols = [c for c in frame.columns if c.startswith("tau_") and c.endswith(f"_{part}")]
        if not cols:
            raise ValueError(f"frame has no torque columns for {kind} (tau_*_{part})")
        out[kind] = float(np.sqrt(np.mean(frame[cols].to_numpy() ** 2)))
    return out


#: The trot's diagonal leg pairs.
DIAGONALS = (("FL", "RR"), ("FR", "RL"))


def gait_pattern(frame: pd.DataFrame, *, after_s: float = 2.0, cadence_hz: float | None = None) -> dict[str, float]:
    """How the feet meet the ground, from the runner's ``contact_<leg>`` columns (t >= ``after_s``).

    * ``stance_<leg>``: fraction of samples with that foot on the ground (a trot: about 0.5 each;
      a foot near 0 or 1 is a three-legged gait);
    * ``diagonal_<a>_<b>``: fraction of samples in which the two feet of a diagonal pair are
      both down or both up (a trot: near 1; a pace or a walk: lower);
    * with ``cadence_hz``: ``schedule_agreement``, the fraction of (sample, foot) pairs whose contact
      matches the trot schedule of :mod:`go1study.gait` (down in its stance half, up in its swing half).
    """
    cols = [f"contact_{leg}" for leg in LEGS]
    _check_frame(frame, ["t", *cols])
    check_real("after_s", after_s, min_value=0.0)
    f = frame[frame["t"] >= after_s]
    if f.empty:
        raise ValueError(f"no rows with t >= after_s={after_s} s")
    c = f[cols].to_numpy(dtype=bool)
    out = {f"stance_{leg}": float(c[:, i].mean()) for i, leg in enumerate(LEGS)}
    for a, b in DIAGONALS:
        out[f"diagonal_{a}_{b}"] = float((c[:, LEGS.index(a)] == c[:, LEGS.index(b)]).mean())
    if cadence_hz is not None:
        check_positive("cadence_hz", cadence_hz)
        stance = gait.in_stance(gait.phase_at(f["t"].to_numpy(), cadence_hz))
        out["schedule_agreement"] = float((c == stance).mean())
    return out


def trajectory_cost_of_transport(frame: pd.DataFrame, *, mass_kg: float = PAPER_MASS_KG,
                                 positive_only: bool = True, after_s: float = 0.0) -> float:
    """Cost of transport of a runner trajectory (see :func:`cost_of_transport`)."""
    _check_frame(frame, ["t", "x", "y"])
    check_real("after_s", after_s, min_value=0.0)
    f = frame[frame["t"] >= after_s]
    if len(f) < 2:
        raise ValueError(f"need at least two rows with t >= after_s={after_s} s, got {len(f)}")
    tau = f[[c for c in f.columns if c.startswith("tau_")]].to_numpy()
    qd = f[[c for c in f.columns if c.startswith("dq_")]].to_numpy()
    dt = float(np.median(np.diff(f["t"].to_numpy())))
    return cost_of_transport(tau, qd, dt, distance_travelled(f["x"], f["y"]), mass_kg=mass_kg,
                             positive_only=positive_only)


def cumulative_energy(frame: pd.DataFrame, *, positive_only: bool = True) -> pd.DataFrame:
    """Actuator energy done so far (J) at each row: ``t``, ``distance_m`` (from the first row) and ``energy_j``.

    Power is Σ_j max(0, τ_j·q̇_j) (or |τ_j·q̇_j|) at each logged sample, held for one log period,
    as in :func:`mechanical_energy`; its slope against distance is CoT × m g.
    """
    _check_frame(frame, ["t", "x", "y"])
    tau = frame[[c for c in frame.columns if c.startswith("tau_")]].to_numpy()
    qd = frame[[c for c in frame.columns if c.startswith("dq_")]].to_numpy()
    if tau.shape[1] == 0 or tau.shape != qd.shape:
        raise ValueError("frame needs matching tau_* and dq_* columns (a runner Trajectory.frame)")
    t = frame["t"].to_numpy()
    dt = float(np.median(np.diff(t))) if len(t) > 1 else 0.0
    power = tau * qd
    power = np.maximum(power, 0.0) if positive_only else np.abs(power)
    x, y = frame["x"].to_numpy(), frame["y"].to_numpy()
    # Energy up to and including each sample, as the metric sums it: sample k covers [t_k, t_k + dt).
    energy = np.cumsum(power.sum(axis=1)) * dt
    return pd.DataFrame({"t": t, "distance_m": np.hypot(x - x[0], y - y[0]), "energy_j": energy})



def joint_usage(frame: pd.DataFrame, *, after_s: float = 0.0) -> dict:
    """How much each joint kind works, all legs pooled, over ``t >= after_s``.

    ``rms_torque_<kind>_nm`` (RMS actuator torque), ``motion_std_<kind>_rad``
    (RMS over the legs of each joint angle's standard deviation: the amplitude
    of its motion, the paper's "amplitude of the control input"), and the knee's
    share of each, ``knee_torque_share`` and ``knee_motion_share`` (knee / sum of
    the three kinds; 1/3 is perfectly balanced).
    """
    _check_frame(frame, ["t"])
    f = frame[frame["t"] >= after_s]
    if len(f) < 2:
        raise ValueError(f"need at least two rows with t >= after_s={after_s} s, got {len(f)}")
    out = {f"rms_torque_{k}_nm": v for k, v in rms_torque_by_joint_kind(f).items()}
    for kind, part in _KIND_PART.items():
        cols = [c for c in f.columns if c.startswith("q_") and c.endswith(f"_{part}")]
        out[f"motion_std_{kind}_rad"] = float(np.sqrt(np.mean(f[cols].std(ddof=0).to_numpy() ** 2)))
    for what, prefix, unit in (("torque", "rms_torque", "nm"), ("motion", "motion_std", "rad")):
        total = sum(out[f"{prefix}_{k}_{unit}"] for k in _KIND_PART)
        out[f"knee_{what}_share"] = out[f"{prefix}_knee_{unit}"] / total if total > 0 else np.nan
    return out


def summarize(frame: pd.DataFrame, *, after_s: float = 2.0) -> dict[str, float]:
    """Headline numbers of a trial: velocity, lateral variance, distance, CoT, failure time."""
    _check_frame(frame, ["t", "x", "y", "vx", "vy", "yaw", "failed", "trunk_height"])
    check_real("after_s", after_s, min_value=0.0)
    t = frame["t"].to_numpy()
    out = {
        "mean_vx_mps": mean_forward_velocity(t, frame["vx"], after_s=after_s),
        "vy_variance": lateral_velocity_variance(t, frame["vy"], after_s=after_s),
        "distance_m": distance_travelled(frame["x"], frame["y"]),
        "failure_time_s": failure_time(t, frame["failed"]),
        "final_yaw_deg": float(np.degrees(frame["yaw"].iloc[-1])),
        "mean_trunk_height_m": float(frame.loc[frame["t"] >= after_s, "trunk_height"].mean()),
    }
    if out["distance_m"] > 0.05:
        out["cot_paper"] = trajectory_cost_of_transport(frame)
    return out
