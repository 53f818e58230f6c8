"""Why an MPC trial fell: what the second before each fall shows.

For a trial run with ``MPCController(record=True)`` the planner's records
(:class:`go1study.planner.PlanRecorder`) and the runner's trajectory give, over
the window before the fall:

* foot contacts against the trot schedule (stance fraction and agreement per leg);
* the winning plan's predicted cost against the cost the simulation then incurred
  over the same horizon (the same :class:`~go1study.costs.Cost`, evaluated on the
  true states the planner replanned from);
* the trunk pose the plan predicted at the end of its horizon against where the
  trunk really was (where the planning model and the simulation disagree);
* which geom touched the ground, and the heading, roll and pitch.

:func:`classify` turns these into one cause per fall with fixed, stated
thresholds (:data:`RULES`), so falls can be counted by cause.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pandas as pd

from go1study import costs as costlib
from go1study import gait
from go1study import model as go1
from go1study import terrain

#: Thresholds of :func:`classify` (see its docstring).
RULES = {
    "window_s": 1.0,
    "warning_ratio": 3.0,
    "warning_lead_s": 0.15,
    "leg_contact_window_s": 0.5,
    "mismatch_tilt_rad": 0.15,
    "hind_stance_min": 0.25,
}


def _true_batch(records: dict[str, np.ndarray], params: costlib.CostParams, model_cfg: go1.ModelConfig,
                layout: go1.Layout) -> costlib.RolloutBatch:
    """The recorded true states as a one-candidate batch, for the planning cost's residuals."""
    return costlib.RolloutBatch(
        time=records["time"][None], qpos=records["qpos"][None], qvel=records["qvel"][None],
        ctrl=records["ctrl"][None], sensordata=records["sensordata"][None], layout=layout, params=params,
        kp=model_cfg.kp, kv=model_cfg.kv, torque_limits=model_cfg.torque_limits())


def per_step_costs(records: dict[str, np.ndarray], cost: costlib.Cost, model_cfg: go1.ModelConfig,
                   layout: go1.Layout) -> pd.DataFrame:
    """The planning cost of each recorded true state, per term: one row per replan.

    The states are the ones the planner replanned from, so with the replan period equal
    to the planning step they are the true trajectory at the planning step.
    """
    batch = _true_batch(records, cost.params, model_cfg, layout)
    out = {"t": records["time"]}
    total = np.zeros(len(records["time"]))
    for term in cost.terms:
        r = costlib.RESIDUALS[term.residual][0](batch)
        c = term.weight * costlib.apply_norm(r, term.norm, term.norm_param)[0]
        out[term.residual] = c
        total += c
    out["total"] = total
    return pd.DataFrame(out)


def calf_log(records: dict[str, np.ndarray], model_cfg: go1.ModelConfig, layout: go1.Layout) -> pd.DataFrame:
    """One row per replan and leg: how close the lower calf came to the ground, and what hid it.

    Columns: ``t``, ``leg``; ``calf_bottom_m`` (the lower calf capsule's bottom above the terrain
    under it: a calf on the ground is the paper's failure); ``foot_sink_m`` (how far the foot
    sphere's bottom is below the terrain under it); ``shin_above_lowest_foot_m`` (what
    ``shin_clearance`` measures: a point higher up the shank above the lowest foot's bottom, which
    sinks with a sunken foot); ``calf_tilt_deg`` (the knee-to-foot line from vertical).
    """
    b = _true_batch(records, costlib.CostParams(), model_cfg, layout)
    knees, feet = b.legs("knee_pos")[0], b.feet_pos()[0]
    ground = terrain.ground_heights(layout.model, feet[..., 0], feet[..., 1])
    axis = knees - feet
    tilt = np.degrees(np.arccos(np.clip(axis[..., 2] / np.linalg.norm(axis, axis=-1), -1.0, 1.0)))
    columns = {"calf_bottom_m": costlib.calf_bottom_heights(b)[0],
               "foot_sink_m": ground - (feet[..., 2] - go1.FOOT_RADIUS_M),
               "shin_above_lowest_foot_m": (b.legs("shin_pos")[..., 2] - b.ground_z())[0],
               "calf_tilt_deg": tilt}
    t = records["time"]
    return pd.DataFrame({"t": np.repeat(t, 4), "leg": np.tile(go1.LEGS, len(t)),
                         **{k: v.reshape(-1) for k, v in columns.items()}})


def plan_log(records: dict[str, np.ndarray], cost: costlib.Cost, *, horizon_steps: int,
             model_cfg: go1.ModelConfig, layout: go1.Layout, step_ratio: float = 1.0) -> pd.DataFrame:
    """One row per replan: predicted against incurred cost, and predicted against real trunk pose.

    Columns: ``t``; ``predicted_cost`` (the winner's total over its horizon); ``incurred_cost``
    (the same cost summed over the true states of the next ``horizon_steps`` replans, times
    ``step_ratio`` = replan period / planning step; NaN near the end); ``position_error_m``
    and ``height_error_m`` (the trunk at the end of the predicted horizon against the true
    trunk then); ``tilt_error_rad`` (the angle between predicted and true trunk z-axes).

    Args:
        records: :meth:`go1study.planner.PlanRecorder.arrays`.
        cost: the planner's cost.
        horizon_steps: planning steps per rollout.
        model_cfg, layout: the planning model's settings and layout (for sensors and torques).
        step_ratio: replans per planning step are assumed 1; other ratios scale the sum.
    """
    steps = per_step_costs(records, cost, model_cfg, layout)["total"].to_numpy()
    R, H = len(steps), horizon_steps
    csum = np.concatenate([[0.0], np.cumsum(steps)])
    incurred = np.full(R, np.nan)
    ok = np.arange(R) + H <= R
    idx = np.flatnonzero(ok)
    incurred[idx] = (csum[idx + H] - csum[idx]) * step_ratio
    pred_end = records["predicted"][:, -1, :]  # (R, 7) trunk pose predicted at the horizon's end
    pos_err = np.full(R, np.nan)
    z_err = np.full(R, np.nan)
    tilt_err = np.full(R, np.nan)
    j = idx + H
    j = j[j < R]
    i = j - H
    true = records["qpos"][j, :7]
    pos_err[i] = np.linalg.norm(pred_end[i, :3] - true[:, :3], axis=1)
    z_err[i] = pred_end[i, 2] - true[:, 2]
    cos_tilt = np.sum(_zaxis(pred_end[i, 3:7]) * _zaxis(true[:, 3:7]), axis=1)
    tilt_err[i] = np.arccos(np.clip(cos_tilt, -1.0, 1.0))
    return pd.DataFrame({"t": records["time"], "predicted_cost": records["best_cost"], "incurred_cost": incurred,
                         "position_error_m": pos_err, "height_error_m": z_err, "tilt_error_rad": tilt_err})


def replay_error(records: dict[str, np.ndarray], model, *, horizon_steps: int, every: int = 10) -> pd.DataFrame:
    """Where the planning model and the simulation disagree: from every ``every``-th recorded
    state, the actions that were really applied over the next ``horizon_steps`` replans are rolled
    out on the planning ``model`` and its trunk compared with the true trunk then.

    Unlike the winning plan's prediction, which later replans overrule, this isolates the model:
    same start, same actions. Assumes one replan per planning step (the study's setting).
    Columns: ``t``, ``replay_position_error_m``, ``replay_height_error_m``, ``replay_tilt_error_rad``.
    """
    import mujoco
    from mujoco import rollout as mj_rollout

    R, H = len(records["time"]), horizon_steps
    starts = np.arange(0, R - H, every)
    if len(starts) == 0:
        return pd.DataFrame(columns=["t", "replay_position_error_m", "replay_height_error_m", "replay_tilt_error_rad"])
    nq, nv = model.nq, model.nv
    nstate = mujoco.mj_stateSize(model, mujoco.mjtState.mjSTATE_FULLPHYSICS)
    init = np.zeros((len(starts), nstate))
    init[:, 0] = records["time"][starts]
    init[:, 1:1 + nq] = records["qpos"][starts]
    init[:, 1 + nq:1 + nq + nv] = records["qvel"][starts]
    ctrl = np.stack([records["ctrl"][i:i + H] for i in starts])
    state, _ = mj_rollout.rollout(model, mujoco.MjData(model), init, ctrl, nstep=H)
    end = state[:, -1, 1:1 + 7]
    true = records["qpos"][starts + H, :7]
    cos_tilt = np.sum(_zaxis(end[:, 3:7]) * _zaxis(true[:, 3:7]), axis=1)
    return pd.DataFrame({"t": records["time"][starts],
                         "replay_position_error_m": np.linalg.norm(end[:, :3] - true[:, :3], axis=1),
                         "replay_height_error_m": end[:, 2] - true[:, 2],
                         "replay_tilt_error_rad": np.arccos(np.clip(cos_tilt, -1.0, 1.0))})


def leg_contacts(records: dict[str, np.ndarray], model) -> np.ndarray:
    """Whether the robot touched itself (one leg against another, or a leg against the trunk) in
    the simulation ``model`` at each recorded state: contacts a feet-only planning model lacks."""
    import mujoco

    layout = go1.Layout(model)
    robot = np.zeros(model.ngeom, bool)
    robot[layout.robot_geoms] = True
    data = mujoco.MjData(model)
    out = np.zeros(len(records["time"]), bool)
    for i in range(len(out)):
        data.qpos[:] = records["qpos"][i]
        mujoco.mj_kinematics(model, data)
        mujoco.mj_collision(model, data)
        n = data.ncon
        if n:
            g = data.contact.geom[:n]
            out[i] = bool((robot[g[:, 0]] & robot[g[:, 1]] & (data.contact.dist[:n] <= 0)).any())
    return out


def _zaxis(quat: np.ndarray) -> np.ndarray:
    """Body z-axis in the world of unit quaternions (w, x, y, z), shape (..., 3)."""
    w, x, y, z = np.moveaxis(quat, -1, 0)
    return np.stack([2 * (x * z + w * y), 2 * (y * z - w * x), 1 - 2 * (x * x + y * y)], axis=-1)


def gait_window(frame: pd.DataFrame, start_s: float, end_s: float, *, cadence_hz: float = 2.0) -> dict:
    """Per-leg stance fraction and agreement with the trot schedule over ``[start_s, end_s)``."""
    w = frame[(frame["t"] >= start_s) & (frame["t"] < end_s)]
    out = {}
    if w.empty:
        return out
    stance = gait.in_stance(gait.phase_at(w["t"].to_numpy(), cadence_hz))
    for i, leg in enumerate(go1.LEGS):
        contact = w[f"contact_{leg}"].to_numpy(bool)
        out[f"stance_{leg}"] = float(contact.mean())
        out[f"agreement_{leg}"] = float((contact == stance[:, i]).mean())
    return out


def fall_features(frame: pd.DataFrame, meta: dict, log: pd.DataFrame | None, *,
                  replay: pd.DataFrame | None = None, leg_contact: pd.DataFrame | None = None,
                  window_s: float = RULES["window_s"]) -> dict | None:
    """What the window before a trial's first fall shows, or None if it did not fall.

    Args:
        frame, meta: the trial's :class:`~go1study.runner.Trajectory` frame and meta.
        log: :func:`plan_log` of the trial (None for a controller without records).
        replay: :func:`replay_error` of the trial.
        leg_contact: a frame with ``t`` and ``leg_contact`` (:func:`leg_contacts`) per replan.
        window_s: how far before the fall to look (s).
    """
    tf = meta.get("failure_time_s")
    if not meta.get("failed") or tf is None:
        return None
    reason = meta.get("failure_reason") or ""
    out = {"failure_time_s": float(tf), "failure_reason": reason,
           "geom_body": reason.split(": ", 1)[1].split(" geom")[0] if "non-foot" in reason else None}
    w = frame[(frame["t"] >= tf - window_s) & (frame["t"] <= tf)]
    if len(w):
        yaw = np.unwrap(w["yaw"].to_numpy())
        out.update(heading_change_deg=float(np.degrees(yaw[-1] - yaw[0])), roll_rad=float(w["roll"].iloc[-1]),
                   pitch_rad=float(w["pitch"].iloc[-1]), vx_mps=float(w["vx"].mean()))
    out.update(gait_window(frame, tf - window_s, tf))
    out["hind_stance"] = float(np.mean([out.get("stance_RL", np.nan), out.get("stance_RR", np.nan)]))
    out["front_stance"] = float(np.mean([out.get("stance_FL", np.nan), out.get("stance_FR", np.nan)]))
    if log is not None and len(log):
        before = log[log["t"] < tf - window_s]
        base_cost = float(np.nanmedian(before["predicted_cost"])) if len(before) > 10 else float(
            np.nanmedian(log["predicted_cost"]))
        base_err = float(np.nanmedian(before["position_error_m"])) if len(before) > 10 else float(
            np.nanmedian(log["position_error_m"]))
        lw = log[(log["t"] >= tf - window_s) & (log["t"] <= tf)]
        high = lw[lw["predicted_cost"] > RULES["warning_ratio"] * base_cost]
        out.update(
            baseline_cost=base_cost,
            peak_predicted_cost_ratio=float(lw["predicted_cost"].max() / base_cost),
            warning_lead_s=float(tf - high["t"].iloc[0]) if len(high) else 0.0,
            incurred_over_predicted=float(np.nanmedian(lw["incurred_cost"] / lw["predicted_cost"])),
            baseline_position_error_m=base_err,
            peak_position_error_ratio=float(np.nanmax(lw["position_error_m"]) / base_err)
            if lw["position_error_m"].notna().any() else np.nan,
        )
    if replay is not None and len(replay):
        rw = replay[(replay["t"] >= tf - window_s - 0.3) & (replay["t"] <= tf)]
        out["peak_replay_tilt_rad"] = float(rw["replay_tilt_error_rad"].max()) if len(rw) else np.nan
    if leg_contact is not None and len(leg_contact):
        recent = leg_contact[(leg_contact["t"] >= tf - RULES["leg_contact_window_s"]) & (leg_contact["t"] <= tf)]
        out["leg_contact_before_fall"] = bool(recent["leg_contact"].any())
    return out


def classify(features: dict) -> str:
    """One cause for a fall, from :func:`fall_features` and the thresholds :data:`RULES`, the
    first rule that holds:

    * ``diverged``: the simulation or the action blew up (not a contact).
    * ``leg_collision``: the legs touched each other (or the trunk) in the simulation within
      ``leg_contact_window_s`` before the fall: a contact the feet-only planning model lacks.
    * ``model_mismatch``: replayed on the planning model, the actions really applied tilt the
      trunk ``mismatch_tilt_rad`` or more away from the simulation's after one horizon.
    * ``gait_collapse``: the hind feet carried the robot less than ``hind_stance_min`` of the
      window (the trot had broken down before the fall).
    * ``foreseen``: the winning plan's cost rose above ``warning_ratio`` × its usual level at least
      ``warning_lead_s`` ahead: the planner saw the fall coming and found no way out.
    * ``unforeseen``: none of these: the fall began beyond what the horizon sees.
    """
    reason = features.get("failure_reason") or ""
    if "non-foot" not in reason:
        return "diverged"
    if features.get("leg_contact_before_fall") is True:
        return "leg_collision"
    tilt = features.get("peak_replay_tilt_rad")
    if tilt is not None and np.isfinite(tilt) and tilt >= RULES["mismatch_tilt_rad"]:
        return "model_mismatch"
    if features.get("hind_stance", 1.0) < RULES["hind_stance_min"]:
        return "gait_collapse"
    if features.get("warning_lead_s", 0.0) >= RULES["warning_lead_s"]:
        return "foreseen"
    return "unforeseen"


def plot_fall(frame: pd.DataFrame, log: pd.DataFrame | None, features: dict, *, window_s: float = 2.0,
              cadence_hz: float = 2.0):
    """Three panels over the seconds before a fall: foot contacts against the trot schedule,
    predicted against incurred cost, and the trunk's predicted-pose error. Returns the figure."""
    import matplotlib.pyplot as plt

    tf = features["failure_time_s"]
    w = frame[(frame["t"] >= tf - window_s) & (frame["t"] <= tf + 0.05)]
    fig, axes = plt.subplots(3, 1, figsize=(9, 7), sharex=True)
    stance = gait.in_stance(gait.phase_at(w["t"].to_numpy(), cadence_hz))
    for i, leg in enumerate(go1.LEGS):
        axes[0].fill_between(w["t"], i + 0.1, i + 0.9, where=stance[:, i], color="0.85", step="post",
                             label="schedule: stance" if i == 0 else None)
        axes[0].fill_between(w["t"], i + 0.3, i + 0.7, where=w[f"contact_{leg}"].to_numpy(bool), color="tab:blue",
                             step="post", label="foot on the ground" if i == 0 else None)
    axes[0].set_yticks(np.arange(4) + 0.5, go1.LEGS)
    axes[0].set_title(f"Before the fall at {tf:.2f} s ({features.get('geom_body') or features['failure_reason']})")
    axes[0].legend(loc="upper left", fontsize=8)
    if log is not None:
        lw = log[(log["t"] >= tf - window_s) & (log["t"] <= tf)]
        axes[1].plot(lw["t"], lw["predicted_cost"], label="predicted by the winning plan")
        axes[1].plot(lw["t"], lw["incurred_cost"], label="incurred over the same horizon")
        axes[1].set_yscale("log")
        axes[1].set_ylabel("cost over the horizon")
        axes[1].legend(fontsize=8)
        axes[2].plot(lw["t"], lw["position_error_m"], label="trunk position error (m)")
        axes[2].plot(lw["t"], lw["tilt_error_rad"], label="trunk tilt error (rad)")
        axes[2].set_ylabel("plan end vs truth")
        axes[2].legend(fontsize=8)
    for ax in axes:
        ax.axvline(tf, color="tab:red", lw=1)
    axes[2].set_xlabel("time (s)")
    fig.tight_layout()
    return fig
