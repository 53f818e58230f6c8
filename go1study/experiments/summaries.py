"""Per-trial summaries: one dict of numbers per trajectory (walk, push, cost of transport, recovery)."""

from __future__ import annotations

import re

import numpy as np

from go1study import metrics
from go1study._validate import check_positive, check_real
from go1study.experiments.configs import PUSH_RESPONSE
from go1study.experiments.scenarios import push_direction, trial_push
from go1study.runner import Trajectory

def walk_summary(traj: Trajectory, *, after_s: float = 2.0) -> dict:
    """Standardized-task numbers of a trial, over ``t >= after_s`` (the start-up is skipped).

    ``mean_vx_mps``, ``vy_variance`` (m²/s², the paper's metric), ``distance_m``,
    ``failure_time_s``, ``final_yaw_deg``, ``yaw_drift_deg`` (final minus
    initial heading, unwrapped), ``final_y_m`` (lateral drift), ``mean_trunk_height_m``,
    ``cot_paper`` (:func:`go1study.metrics.trajectory_cost_of_transport`) and
    ``rms_torque_<kind>_nm``. Empty when the trial is not longer than ``after_s``.
    """
    check_real("after_s", after_s, min_value=0.0)
    f = traj.frame
    if f["t"].iloc[-1] <= after_s:
        return {}
    out = metrics.summarize(f, after_s=after_s)
    yaw = np.unwrap(f["yaw"].to_numpy())
    out["yaw_drift_deg"] = float(np.degrees(yaw[-1] - yaw[0]))
    out["final_y_m"] = float(f["y"].iloc[-1] - f["y"].iloc[0])
    out.update({f"rms_torque_{k}_nm": v for k, v in metrics.rms_torque_by_joint_kind(f).items()})
    return out




def _doc_section(func, heading: str) -> str:
    """The bullet list under ``heading:`` in ``func``'s docstring, up to the next section."""
    import textwrap

    doc = func.__doc__ or ""
    m = re.search(rf"{heading}[^\n]*\n(.*?)(?:\n\s*(?:Returns|Args):|\Z)", doc, flags=re.S)
    if not m:
        raise RuntimeError(f"{func.__qualname__}'s docstring lost its '{heading}' section")
    return textwrap.dedent(m.group(1)).strip()


def push_definitions() -> str:
    """The overshoot and settling-time definitions, verbatim from ``metrics.push_response``'s docstring."""
    return _doc_section(metrics.push_response, "Definitions")


def recovery_definitions() -> str:
    """The fall and recovery definitions, verbatim from :func:`recovery_summary`'s docstring."""
    return _doc_section(recovery_summary, "Definitions")


#: Settling bands (m/s) whose settling times every push summary also records, for the sensitivity of verdicts.
SETTLING_BANDS_MPS = (0.05, 0.1, 0.2)


def settling_band_column(column: str, band_mps: float) -> str:
    """The name of settling-time ``column`` measured with band ``band_mps``: ``settling_time_s_band_0.05``."""
    return f"{column}_band_{check_positive('band_mps', band_mps):g}"


def push_summary(traj: Trajectory, *, band_mps: float | None = None, window_s: float | None = None,
                 smooth_s: float | None = None, baseline_s: float | None = None) -> dict:
    """Push-response numbers of a trial with one push (definitions: :func:`push_definitions`).

    The reference of every velocity is its own mean over the ``baseline_s``
    before the push (not the command: a controller that walks a little slower
    than commanded is not "unsettled"). The window is cut to the data left
    after the push. Defaults come from :data:`PUSH_RESPONSE`.

    Returns:
        ``direction``, ``push_axis``, ``push_start_s``, ``force_n``;
        along the push axis: ``velocity_overshoot_mps``, ``settling_time_s``
        (``inf``: not settled in the window), ``position_deviation_m`` (peak
        deviation of the CoM position from its pre-push straight-line trend);
        forward: ``vx_overshoot_mps``, ``vx_settling_time_s``; ``vx_back_to_command_s``
        (settling time of vx into the band around the *command*, not the pre-push mean);
        ``settling_window_s`` (the window, cut to the data left: a settling time at or past it
        never settled); for each band b of :data:`SETTLING_BANDS_MPS`, ``settling_time_s_band_<b>``
        and ``vx_settling_time_s_band_<b>``;
        ``failed_after_push`` (the paper's failure at or after the push start), ``recovered``
        (settled along the push axis and did not fail) and ``meets_push_bar`` (no failure
        in the trial, and vx back within the band of the command within the window: the
        study's push bar for a controller).
    """
    cfg = dict(PUSH_RESPONSE)
    for k, v in {"band": band_mps, "window_s": window_s, "smooth_s": smooth_s, "baseline_s": baseline_s}.items():
        if v is not None:
            cfg[k] = v
    f = traj.frame
    push = trial_push(traj)
    t = f["t"].to_numpy()
    left = float(t[-1]) - push.end_s
    if left <= 0:
        raise ValueError(f"the trial ends at {t[-1]:g} s, before the push ends at {push.end_s:g} s")
    window = min(cfg["window_s"], left)
    direction = push_direction(push.force_n)
    axis = direction[1]
    kw = dict(push_start_s=push.start_s, push_end_s=push.end_s, band=cfg["band"], window_s=window,
              smooth_s=cfg["smooth_s"], baseline_s=cfg["baseline_s"])
    along = metrics.push_response(t, f[f"v{axis}"], **kw)
    fwd = along if axis == "x" else metrics.push_response(t, f["vx"], **kw)
    failed_after = bool(traj.failed and traj.failure_time_s is not None and traj.failure_time_s >= push.start_s)
    # The study's push bar: forward velocity back within the band of the *command* inside the window.
    command = float(traj.meta["scenario"]["command_vx_mps"])
    to_command = metrics.push_response(t, f["vx"], reference=command, **kw)
    bands = {}
    for b in SETTLING_BANDS_MPS:
        kb = {**kw, "band": b}
        bands[settling_band_column("settling_time_s", b)] = metrics.push_response(
            t, f[f"v{axis}"], **kb)["settling_time_s"]
        bands[settling_band_column("vx_settling_time_s", b)] = metrics.push_response(
            t, f["vx"], **kb)["settling_time_s"]
    return {"direction": direction, "push_axis": axis, "push_start_s": push.start_s, "force_n": push.magnitude_n,
            "velocity_reference_mps": along["reference"],
            "velocity_overshoot_mps": along["overshoot"], "settling_time_s": along["settling_time_s"],
            "position_deviation_m": metrics.position_deviation(t, f[axis], push_start_s=push.start_s,
                                                               window_s=window + push.duration_s,
                                                               baseline_s=cfg["baseline_s"]),
            "vx_overshoot_mps": fwd["overshoot"], "vx_settling_time_s": fwd["settling_time_s"],
            "vx_back_to_command_s": to_command["settling_time_s"],
            "settling_window_s": window, **bands,
            "failed_after_push": failed_after, "recovered": bool(along["settled"] and not failed_after),
            "meets_push_bar": bool(to_command["settled"] and not traj.failed)}


def cot_summary(traj: Trajectory, *, after_s: float = 0.0) -> dict:
    """Cost of transport of a trial in three labelled variants (NaN when it hardly moved).

    * ``cot_paper``: the paper's Σ max(0, τ·q̇)·Δt / (m g d) with m = 12.0 kg;
    * ``cot_model_mass``: the same with the model's own mass (``model_mass_kg``);
    * ``cot_abs``: |τ·q̇| instead of max(0, τ·q̇), m = 12.0 kg.

    Power is summed over the logged samples (every ``log_dt_s``: log every physics step, as
    :func:`walk_scenario` does by default, or the sum sees only some phases of the control
    period), d is the net horizontal CoM displacement over ``t >= after_s``.
    """
    f = traj.frame
    mass = float(traj.meta["model_mass_kg"])
    g = f[f["t"] >= after_s]
    distance = metrics.distance_travelled(g["x"], g["y"]) if len(g) >= 2 else 0.0
    energy = metrics.cumulative_energy(g)["energy_j"].iloc[-1] if len(g) >= 2 else 0.0
    span = float(g["t"].iloc[-1] - g["t"].iloc[0]) if len(g) >= 2 else 0.0
    out = {"distance_m": distance, "model_mass_kg": mass, "paper_mass_kg": metrics.PAPER_MASS_KG,
           "positive_energy_j": float(energy), "mean_positive_power_w": float(energy / span) if span > 0 else np.nan,
           "mean_vx_mps": float(g["vx"].mean()) if len(g) else np.nan}
    if distance <= 0.05:
        return out | {"cot_paper": np.nan, "cot_model_mass": np.nan, "cot_abs": np.nan}
    out["cot_paper"] = metrics.trajectory_cost_of_transport(f, after_s=after_s)
    out["cot_model_mass"] = metrics.trajectory_cost_of_transport(f, mass_kg=mass, after_s=after_s)
    out["cot_abs"] = metrics.trajectory_cost_of_transport(f, positive_only=False, after_s=after_s)
    return out


def joint_usage_summary(traj: Trajectory, *, after_s: float = 2.0) -> dict:
    """:func:`go1study.metrics.joint_usage` of a trial: from the push start when it has a push, else from ``after_s``."""
    pushes = traj.meta["scenario"]["pushes"]
    start = trial_push(traj).start_s if pushes else after_s
    return {"window_start_s": start, **metrics.joint_usage(traj.frame, after_s=start)}


def recovery_summary(traj: Trajectory, *, stable_s: float = 0.5, height_fraction: float = 0.7,
                     resume_window_s: float = 2.0, resume_vx_fraction: float = 0.5) -> dict:
    """Did the robot fall after the push, get back on its feet, and resume walking?

    Definitions:

    * **fell**: the paper's failure (a non-foot geom touches the ground) at or after the push start;
    * **back on its feet** at the first time after a fall from which, for ``stable_s``
      seconds, no non-foot geom touches the ground and the trunk is at least
      ``height_fraction`` of its mean height in the second before the push;
    * **resumed walking**: back on its feet after its last non-foot contact, with no
      contact from then to the end of the trial, and a mean forward velocity of at
      least ``resume_vx_fraction`` × the command over the last ``resume_window_s`` of
      the trial, or over the time since it stood up when that is shorter (at least
      ``stable_s``): a brief fall late in the trial does not hide a robot that stood
      up and walked on.
    """
    check_positive("stable_s", stable_s)
    check_real("height_fraction", height_fraction, min_value=0.0, max_value=1.0)
    check_positive("resume_window_s", resume_window_s)
    f = traj.frame
    t = f["t"].to_numpy()
    push = trial_push(traj)
    command = float(traj.meta["scenario"]["command_vx_mps"])
    pre = (t >= push.start_s - 1.0) & (t < push.start_s)
    ref_height = float(f.loc[pre, "trunk_height"].mean()) if pre.any() else float(f["trunk_height"].iloc[0])
    fell = bool(traj.failed and traj.failure_time_s is not None and traj.failure_time_s >= push.start_s)
    contact = f["nonfoot_contact"].to_numpy(bool)
    ok = (~contact) & (f["trunk_height"].to_numpy() >= height_fraction * ref_height)
    need = max(1, int(round(stable_s / float(np.median(np.diff(t))))))

    def stands_from(start_s: float) -> float:
        run_len = 0
        for i in np.flatnonzero(t >= start_s):
            run_len = run_len + 1 if ok[i] else 0
            if run_len >= need:
                return float(t[i - need + 1])
        return np.nan

    back_at = stands_from(traj.failure_time_s) if fell else np.nan
    last_contact = float(t[np.flatnonzero(contact)[-1]]) if fell and contact.any() else np.nan
    stood_at = stands_from(last_contact) if fell and np.isfinite(last_contact) else back_at
    window_start = t[-1] - resume_window_s
    if fell:
        window_start = max(window_start, stood_at) if np.isfinite(stood_at) else np.inf
    last = t >= window_start
    long_enough = last.any() and (t[-1] - window_start >= stable_s - 1e-9)
    final_vx = float(f.loc[last, "vx"].mean()) if last.any() else np.nan
    upright = not bool(contact[last].any()) if last.any() else False
    resumed = bool(long_enough and upright and final_vx >= resume_vx_fraction * command)
    return {"direction": push_direction(push.force_n), "force_n": push.magnitude_n, "push_start_s": push.start_s,
            "fell": fell, "fall_time_s": traj.failure_time_s if fell else np.nan,
            "back_on_feet_s": back_at, "time_to_stand_s": back_at - traj.failure_time_s if fell else np.nan,
            "last_contact_s": last_contact, "resume_window_start_s": float(window_start) if last.any() else np.nan,
            "final_vx_mps": final_vx, "final_trunk_height_m": float(f.loc[last, "trunk_height"].mean())
            if last.any() else np.nan, "resumed_walking": resumed, "recovered_from_fall": bool(fell and resumed)}
