"""The fall analysis: plan logs against hand-made records, the gait window, and the cause rules."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from go1study import costs, falls, planner, runner
from go1study import model as go1
from tests.conftest import compiled


def _records(R=40, H=5, drift=0.0):
    """Records of a robot standing at home: every state the same; the plan predicts the truth
    plus ``drift`` metres along x at the horizon's end."""
    model = compiled("flat")
    import mujoco

    data = mujoco.MjData(model)
    go1.reset_to_home(model, data)
    mujoco.mj_forward(model, data)
    pred = np.tile(data.qpos[:7], (R, H, 1))
    pred[:, -1, 0] += drift
    return {"time": np.arange(R) * 0.01, "best_cost": np.full(R, 2.0), "predicted": pred,
            "ctrl": np.tile(go1.HOME_JOINTS, (R, 1)), "qpos": np.tile(data.qpos, (R, 1)),
            "qvel": np.tile(data.qvel, (R, 1)), "sensordata": np.tile(data.sensordata, (R, 1))}, model


def test_incurred_cost_sums_the_true_states_over_the_horizon():
    rec, model = _records()
    cost = costs.walking()
    lay = go1.Layout(model)
    steps = falls.per_step_costs(rec, cost, go1.ModelConfig(), lay)
    assert set(t.residual for t in cost.terms) <= set(steps.columns)
    np.testing.assert_allclose(steps[[t.residual for t in cost.terms]].sum(axis=1), steps["total"])
    log = falls.plan_log(rec, cost, horizon_steps=5, model_cfg=go1.ModelConfig(), layout=lay)
    # Each full window sums the next 5 steps' costs; the last 4 replans have no full window.
    window = steps["total"].rolling(5).sum().shift(-4)
    np.testing.assert_allclose(log["incurred_cost"].iloc[:36], window.iloc[:36], rtol=1e-9)
    assert log["incurred_cost"].iloc[36:].isna().all()
    assert (log["predicted_cost"] == 2.0).all()


@pytest.mark.parametrize("drift", [0.0, 0.07])
def test_prediction_error_is_the_distance_to_the_truth_at_the_horizons_end(drift):
    rec, model = _records(drift=drift)
    log = falls.plan_log(rec, costs.walking(), horizon_steps=5, model_cfg=go1.ModelConfig(), layout=go1.Layout(model))
    np.testing.assert_allclose(log["position_error_m"].dropna(), drift, atol=1e-12)
    np.testing.assert_allclose(log["tilt_error_rad"].dropna(), 0.0, atol=1e-6)


def test_gait_window_scores_a_perfect_trot_as_full_agreement():
    from go1study import gait

    t = np.arange(0, 2, 0.01)
    stance = gait.in_stance(gait.phase_at(t, 2.0))
    frame = pd.DataFrame({"t": t, **{f"contact_{leg}": stance[:, i] for i, leg in enumerate(go1.LEGS)}})
    out = falls.gait_window(frame, 0.0, 2.0)
    for leg in go1.LEGS:
        assert out[f"agreement_{leg}"] == 1.0
        assert out[f"stance_{leg}"] == pytest.approx(0.5, abs=0.02)
    frame["contact_RL"] = False
    assert falls.gait_window(frame, 0.0, 2.0)["stance_RL"] == 0.0


BASE = {"failure_reason": "non-foot ground contact: FL_calf geom 19", "hind_stance": 0.4, "warning_lead_s": 0.0,
        "peak_replay_tilt_rad": 0.01, "leg_contact_before_fall": False}


@pytest.mark.parametrize("change, cause", [
    ({}, "unforeseen"),
    ({"failure_reason": "diverged: bad qacc"}, "diverged"),
    ({"leg_contact_before_fall": True, "peak_replay_tilt_rad": 0.5}, "leg_collision"),
    ({"peak_replay_tilt_rad": 0.3, "hind_stance": 0.1}, "model_mismatch"),
    ({"hind_stance": 0.1}, "gait_collapse"),
    ({"warning_lead_s": 0.5}, "foreseen"),
])
def test_each_rule_picks_its_cause(change, cause):
    assert falls.classify({**BASE, **change}) == cause


def test_a_trial_that_did_not_fall_has_no_features():
    assert falls.fall_features(pd.DataFrame({"t": [0.0]}), {"failed": False, "failure_time_s": None}, None) is None


def test_a_real_fall_is_analysed_end_to_end():
    # A tiny planner under a 600 N sideways shove falls within a second.
    cfg = planner.PlannerConfig(n_samples=4, horizon_s=0.05, nthread=1)
    ctl = planner.MPCController(cfg, record=True)
    shove = runner.push_along("+y", force_n=600.0, start_s=0.3, duration_s=0.2)
    traj = runner.run(ctl, runner.Scenario(duration_s=2.0, seed=0, log_dt_s=0.01, pushes=(shove,),
                                           stop_on_failure=True))
    assert traj.failed, "the test needs a fall"
    log = falls.plan_log(ctl.recorder.arrays(), cfg.cost, horizon_steps=cfg.horizon_steps,
                         model_cfg=ctl.planner.model_cfg, layout=ctl.planner.layout)
    feats = falls.fall_features(traj.frame, traj.meta, log)
    assert feats["failure_time_s"] == traj.failure_time_s
    assert feats["geom_body"] in traj.failure_reason
    assert falls.classify(feats) in {"gait_collapse", "model_mismatch", "unforeseen", "foreseen", "leg_collision"}
    ctl.close()


def test_replaying_the_applied_actions_on_the_simulation_model_reproduces_the_truth():
    # The recorder keeps every state and applied action, so the simulation model itself replays
    # them exactly: whatever error the planning model shows is the model's, not the bookkeeping's.
    cfg = planner.PlannerConfig(n_samples=4, horizon_s=0.1, nthread=1, planning_cone="pyramidal")
    ctl = planner.MPCController(cfg, record=True)
    sc = runner.Scenario(duration_s=0.6, seed=2, log_dt_s=0.01)
    runner.run(ctl, sc)
    rec = ctl.recorder.arrays()
    exact = falls.replay_error(rec, compiled("flat"), horizon_steps=cfg.horizon_steps, every=5)
    assert len(exact) >= 8
    # Up to the solver's warm start, which the recorded state leaves out (about 1e-8 m).
    np.testing.assert_allclose(exact["replay_position_error_m"], 0.0, atol=1e-6)
    planning = falls.replay_error(rec, ctl.planner.model, horizon_steps=cfg.horizon_steps, every=5)
    assert planning["replay_position_error_m"].max() > 1e-6  # the pyramidal cone differs somewhere
    ctl.close()


def test_leg_contacts_see_one_leg_against_another():
    import mujoco

    model = compiled("flat")
    data = mujoco.MjData(model)
    go1.reset_to_home(model, data)
    home = data.qpos.copy()
    crossed = home.copy()
    # Swing the left hind leg's abduction far inward, into the right hind leg.
    lay = go1.Layout(model)
    crossed[lay.joint_qpos[go1.JOINT_NAMES.index("RL_hip_joint")]] = -0.8
    crossed[lay.joint_qpos[go1.JOINT_NAMES.index("RR_hip_joint")]] = 0.8
    rec = {"time": np.array([0.0, 0.01]), "qpos": np.stack([home, crossed])}
    np.testing.assert_array_equal(falls.leg_contacts(rec, model), [False, True])


def test_calf_log_reads_a_sunken_foot_and_a_low_calf_from_the_recorded_states():
    import mujoco

    model = compiled("flat")
    data = mujoco.MjData(model)
    go1.reset_to_home(model, data)
    lay = go1.Layout(model)
    records = {k: [] for k in ("time", "qpos", "qvel", "ctrl", "sensordata")}
    home_z = float(data.qpos[2])
    for k, drop in enumerate((0.0, 0.03)):  # standing, then the whole robot 3 cm lower: feet in the floor
        data.qpos[2] = home_z - drop
        mujoco.mj_forward(model, data)
        for key, value in (("time", 0.01 * k), ("qpos", data.qpos), ("qvel", data.qvel), ("ctrl", data.ctrl),
                           ("sensordata", data.sensordata)):
            records[key].append(np.array(value, copy=True))
    records = {k: np.array(v) for k, v in records.items()}
    log = falls.calf_log(records, go1.ModelConfig(), lay)
    assert list(log.columns) == ["t", "leg", "calf_bottom_m", "foot_sink_m", "shin_above_lowest_foot_m",
                                 "calf_tilt_deg"]
    assert len(log) == 8 and list(log["leg"][:4]) == list(go1.LEGS)
    first, second = log[log["t"] == 0.0].reset_index(), log[log["t"] == 0.01].reset_index()
    # Lowering by 3 cm sinks every foot and every calf bottom by 3 cm...
    np.testing.assert_allclose(second["foot_sink_m"] - first["foot_sink_m"], 0.03, atol=1e-9)
    np.testing.assert_allclose(first["calf_bottom_m"] - second["calf_bottom_m"], 0.03, atol=1e-9)
    # ...while the shin measured from the lowest foot does not move: that estimate sinks with the feet.
    np.testing.assert_allclose(second["shin_above_lowest_foot_m"], first["shin_above_lowest_foot_m"], atol=1e-9)
    # The calf bottom is the capsule's lowest point above the floor, from MuJoCo's own geometry.
    for i, leg in enumerate(go1.LEGS):
        calf = model.body(f"{leg}_calf").id
        caps = np.flatnonzero((model.geom_bodyid == calf) & (model.geom_type == mujoco.mjtGeom.mjGEOM_CAPSULE))
        ends = [data.geom_xpos[g] + s * model.geom_size[g][1] * data.geom_xmat[g].reshape(3, 3)[:, 2]
                for g in caps for s in (1, -1)]
        tip = max(ends, key=lambda e: np.linalg.norm(e - data.xpos[calf]))
        assert second["calf_bottom_m"][i] == pytest.approx(tip[2] - 0.01, abs=1e-9)
        line = data.xpos[calf] - data.xpos[model.body(f"{leg}_foot").id]
        assert second["calf_tilt_deg"][i] == pytest.approx(np.degrees(np.arccos(line[2] / np.linalg.norm(line))))
