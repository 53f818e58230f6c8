"""Planning costs: residual shapes and values by hand, norms by hand, Cost evaluation and editing, bad input."""

from __future__ import annotations

import dataclasses

import mujoco
import numpy as np
import pandas as pd
import pytest

from go1study import costs
from go1study import model as go1
from go1study import planner as plannerlib

N, H = 2, 3
#: Residual dimension of each term (what RESIDUALS' descriptions promise).
DIMS = {"upright": 3, "height": 1, "gait": 4, "balance": 2, "contact_schedule": 4, "effort": 12, "posture": 12,
        "velocity": 2, "velocity_paper": 2, "heading": 2, "lateral": 1, "knee_clearance": 4, "shin_clearance": 4,
        "control": 12, "foot_placement": 8, "yaw_rate": 1, "stance_width": 2, "calf_clearance": 4}


@pytest.fixture(scope="module")
def layout():
    return go1.Layout(go1.make_model("flat"))


def make_batch(layout, **sensors) -> costs.RolloutBatch:
    """A synthetic batch of N candidates × H steps: a level trunk standing still at home, then ``sensors``.

    Keyword arguments set a sensor's value (broadcast over candidates and steps).
    """
    m = layout.model
    qpos = np.zeros((N, H, m.nq))
    qpos[..., 2] = 0.3
    qpos[..., 3] = 1.0
    qpos[..., 7:19] = go1.HOME_JOINTS
    sd = np.zeros((N, H, m.nsensordata))
    defaults = {"trunk_zaxis": (0, 0, 1), "trunk_xaxis": (1, 0, 0), "com_pos": (0, 0, 0.3),
                **{f"foot_pos_{leg}": (0, 0, 0.05) for leg in go1.LEGS},
                **{f"knee_pos_{leg}": (0, 0, 0.2) for leg in go1.LEGS}}
    for name, value in {**defaults, **sensors}.items():
        sd[..., layout.sensor(name)] = value
    mc = go1.ModelConfig()
    return costs.RolloutBatch(time=np.zeros((N, H)), qpos=qpos, qvel=np.zeros((N, H, m.nv)),
                              ctrl=np.broadcast_to(go1.HOME_JOINTS, (N, H, 12)).copy(), sensordata=sd, layout=layout,
                              params=costs.CostParams(), kp=mc.kp, kv=mc.kv, torque_limits=mc.torque_limits())


def residual(name, batch):
    return costs.RESIDUALS[name][0](batch)


def test_every_residual_is_documented_with_its_dimension():
    assert set(costs.RESIDUALS) == set(DIMS)
    for name, (_, doc) in costs.RESIDUALS.items():
        assert f"({DIMS[name]}" in doc, (name, doc)


@pytest.fixture(scope="module")
def real_batch():
    """A batch from a real planner rollout (tiny: 3 candidates × 4 steps)."""
    cfg = plannerlib.PlannerConfig(n_samples=3, horizon_s=0.04, nthread=1)
    ps = plannerlib.PredictiveSampler(cfg, go1.scene("flat"), seed=0)
    m = go1.make_model("flat")
    data = mujoco.MjData(m)
    go1.reset_to_home(m, data)
    ps.plan(data)
    s, nq = ps.state_out, ps.model.nq
    batch = costs.RolloutBatch(time=s[..., 0], qpos=s[..., 1:1 + nq], qvel=s[..., 1 + nq:], ctrl=ps.ctrl,
                               sensordata=ps.sens_out, layout=ps.layout, params=costs.CostParams(),
                               kp=ps.model_cfg.kp, kv=ps.model_cfg.kv, torque_limits=ps.model_cfg.torque_limits())
    ps.close()
    return batch


@pytest.mark.parametrize("name", sorted(DIMS))
def test_residual_shape_on_a_real_rollout(name, real_batch):
    r = residual(name, real_batch)
    assert r.shape == (3, 4, DIMS[name])
    assert np.isfinite(r).all()


@pytest.mark.parametrize("name", sorted(DIMS))
def test_residual_shape_on_a_synthetic_batch(name, layout):
    assert residual(name, make_batch(layout)).shape == (N, H, DIMS[name])


def test_standing_level_at_home_costs_nothing_where_it_should(layout):
    b = make_batch(layout)
    for name in ("upright", "height", "posture", "heading", "lateral", "knee_clearance", "control", "effort"):
        np.testing.assert_allclose(residual(name, b), 0.0, atol=1e-12, err_msg=name)


def test_residual_values_by_hand(layout):
    b = make_batch(layout, trunk_zaxis=(0.6, 0.0, 0.8), trunk_xaxis=(0.8, 0.6, 0.0), com_vel=(0.7, 0.2, 0.0),
                   com_pos=(0.0, 0.1, 0.3), trunk_vel_local=(0.4, 0.0, 0.0),
                   **{f"foot_vel_{leg}": (0.3, 0.0, 0.0) for leg in go1.LEGS})
    np.testing.assert_allclose(residual("upright", b)[0, 0], [0.6, 0.0, -0.2])
    np.testing.assert_allclose(residual("heading", b)[0, 0], [-0.2, 0.6])
    np.testing.assert_allclose(residual("velocity", b)[0, 0], [0.2, 0.2])  # goal 0.5
    np.testing.assert_allclose(residual("velocity_paper", b)[0, 0], [-0.1, -0.2])
    np.testing.assert_allclose(residual("lateral", b)[0, 0], [0.1])
    # Height: trunk 0.3 m, feet at 0.05 m, target 0.25 m above the feet.
    np.testing.assert_allclose(residual("height", b), 0.0, atol=1e-12)
    # Gait at t = 0: phase 0, every reference is 0, so the residual is the foot clearance.
    np.testing.assert_allclose(residual("gait", b)[0, 0], 0.05 - go1.FOOT_RADIUS_M)
    # Capture point: com xy + v xy · sqrt(h / g), h = CoM height above the mean foot height.
    expected = np.array([0.0, 0.1]) + np.array([0.7, 0.2]) * np.sqrt(0.25 / costs.GRAVITY)
    np.testing.assert_allclose(residual("balance", b)[0, 0], expected)


def _feet_at(layout, shift_xy=(0.0, 0.0), leg_shift=None, **sensors):
    """A batch whose feet stand at their home offsets (trunk at the origin, heading +x), plus shifts."""
    off = layout.hip_offsets_xy
    feet = {}
    for i, leg in enumerate(go1.LEGS):
        xy = off[i] + np.asarray(shift_xy) + (np.asarray(leg_shift[1]) if leg_shift and leg_shift[0] == leg else 0.0)
        feet[f"foot_pos_{leg}"] = (xy[0], xy[1], 0.05)
    return make_batch(layout, **feet, **sensors)


def test_foot_placement_by_hand(layout):
    b = _feet_at(layout, leg_shift=("RL", (0.10, -0.02)))
    r = residual("foot_placement", b)[0, 0]  # x of FL, FR, RL, RR, then y
    # Free within 6 cm: RL's 10 cm forward costs 4 cm, its 2 cm sideways nothing.
    np.testing.assert_allclose(r, [0, 0, 0.04, 0, 0, 0, 0, 0], atol=1e-9)
    b = dataclasses.replace(b, params=costs.CostParams(foot_placement_tol_m=0.0))
    np.testing.assert_allclose(residual("foot_placement", b)[0, 0], [0, 0, 0.10, 0, 0, 0, -0.02, 0], atol=1e-9)


def test_foot_placement_raibert_shift_by_hand(layout):
    # Moving at (0.7, -0.5) m/s against a goal of (0.5, 0): the home offsets move by 0.17 s times
    # the error, (0.034, -0.085) m, capped at 0.06 m; feet left at home cost that shift.
    params = costs.CostParams(foot_placement_tol_m=0.0, foot_placement_gain_s=0.17, foot_placement_max_shift_m=0.06)
    b = dataclasses.replace(_feet_at(layout, com_vel=(0.7, -0.5, 0.0)), params=params)
    np.testing.assert_allclose(residual("foot_placement", b)[0, 0], [-0.034] * 4 + [0.06] * 4, atol=1e-9)
    # Feet stepped to the shifted home cost nothing; the shift turns with the heading.
    b = dataclasses.replace(_feet_at(layout, shift_xy=(0.034, -0.06), com_vel=(0.7, -0.5, 0.0)), params=params)
    np.testing.assert_allclose(residual("foot_placement", b), 0.0, atol=1e-9)
    # Gain 0 (the default) is the plain residual whatever the velocity.
    b0 = _feet_at(layout, leg_shift=("FR", (0.09, 0.0)), com_vel=(2.0, 1.0, 0.0))
    np.testing.assert_allclose(residual("foot_placement", b0)[0, 0], [0, 0.03, 0, 0, 0, 0, 0, 0], atol=1e-9)


@pytest.mark.parametrize("field, value", [("foot_placement_gain_s", -0.1), ("foot_placement_max_shift_m", 0.0),
                                          ("foot_placement_tol_m", -0.01)])
def test_bad_foot_placement_params_name_the_field(field, value):
    with pytest.raises(ValueError, match=f"CostParams.{field}"):
        costs.CostParams(**{field: value})


def test_effort_and_control_by_hand(layout):
    b = make_batch(layout)
    b.ctrl[...] = go1.HOME_JOINTS + 0.1
    b.qvel[..., 6:18] = 2.0
    tau = 50.0 * 0.1 - 1.0 * 2.0  # kp (target − q) − kv q̇
    np.testing.assert_allclose(residual("effort", b)[0, 0], tau / go1.ModelConfig().torque_limits())
    np.testing.assert_allclose(residual("control", b), 0.1)
    b.ctrl[...] = go1.HOME_JOINTS + 10.0  # far beyond the limit: clipped to ±1
    np.testing.assert_allclose(residual("effort", b), 1.0)


def test_knee_clearance_grows_as_a_knee_drops(layout):
    b = make_batch(layout, knee_pos_FL=(0, 0, 0.05), knee_pos_FR=(0, 0, 0.2))
    ground = 0.05 - go1.FOOT_RADIUS_M
    r = residual("knee_clearance", b)[0, 0]
    np.testing.assert_allclose(r, [0.08 - (0.05 - ground), 0.0, 0.0, 0.0])


def test_calf_tip_weights_give_the_lower_calf_capsule_end_in_any_pose():
    m = go1.make_model("flat")
    d = mujoco.MjData(m)
    go1.reset_to_home(m, d)
    d.qpos[7:19] += np.random.default_rng(0).uniform(-0.6, 0.6, 12)
    mujoco.mj_forward(m, d)
    lay = go1.Layout(m)
    a, c = lay.calf_tip_weights
    for leg in go1.LEGS:
        calf = m.body(f"{leg}_calf").id
        ends = []
        for g in np.flatnonzero((m.geom_bodyid == calf) & (m.geom_type == mujoco.mjtGeom.mjGEOM_CAPSULE)):
            axis = d.geom_xmat[g].reshape(3, 3)[:, 2]
            ends += [d.geom_xpos[g] + s * m.geom_size[g][1] * axis for s in (1, -1)]
        tip = max(ends, key=lambda e: np.linalg.norm(e - d.xpos[calf]))
        k, sh, f = (d.sensordata[lay.sensor(f"{name}_{leg}")] for name in ("knee_pos", "shin_pos", "foot_pos"))
        np.testing.assert_allclose(k + a * (sh - k) + c * (f - k), tip, atol=1e-9)
    assert lay.calf_radius_m == pytest.approx(0.01)


def _calf_batch(layout, tip_z: float, *, sunk_foot_z: float = 0.05):
    # Knee, shin and foot on one vertical line: the tip is then at knee + (a + c)·(foot − knee)
    # only if the shin is on that line too; put it there and solve for the foot.
    a, c = layout.calf_tip_weights
    knee_z = 0.2
    foot_z = knee_z + (tip_z - knee_z) / (a * 0.15 / 0.213 + c)
    shin_z = knee_z + 0.15 / 0.213 * (foot_z - knee_z)
    return make_batch(layout, knee_pos_FL=(0, 0, knee_z), shin_pos_FL=(0, 0, shin_z), foot_pos_FL=(0, 0, foot_z),
                      **{f"knee_pos_{leg}": (0, 0, 0.5) for leg in go1.LEGS[1:]},
                      **{f"shin_pos_{leg}": (0, 0, 0.5) for leg in go1.LEGS[1:]},
                      foot_pos_FR=(0, 0, sunk_foot_z), foot_pos_RL=(0, 0, 0.5), foot_pos_RR=(0, 0, 0.5))


def test_calf_clearance_measures_from_the_terrain_not_the_lowest_foot(layout):
    clear = costs.CostParams().calf_clearance_m
    r = residual("calf_clearance", _calf_batch(layout, tip_z=0.015))[0, 0]
    np.testing.assert_allclose(r, [clear - (0.015 - layout.calf_radius_m), 0.0, 0.0, 0.0], atol=1e-12)
    # Another foot sunk 3 cm into the floor does not move the ground the calf is measured from.
    r_sunk = residual("calf_clearance", _calf_batch(layout, tip_z=0.015, sunk_foot_z=-0.03))[0, 0]
    np.testing.assert_allclose(r_sunk, r, atol=1e-12)
    assert residual("calf_clearance", _calf_batch(layout, tip_z=0.05))[0, 0, 0] == 0.0


def test_calf_clearance_subtracts_the_heightfield_under_the_tip():
    model = go1.make_model(go1.scene("uneven", terrain_seed=3))
    lay = go1.Layout(model)
    x, y = 4.0, 0.5
    ground = go1.terrain_height(model, x, y)
    assert ground > 0.005
    b = _calf_batch(lay, tip_z=0.02)
    for name in ("knee_pos_FL", "shin_pos_FL", "foot_pos_FL"):
        b.sensordata[..., lay.sensor(name)][..., :2] = (x, y)
    b = dataclasses.replace(b)
    clear = costs.CostParams().calf_clearance_m
    np.testing.assert_allclose(residual("calf_clearance", b)[0, 0, 0],
                               max(clear - (0.02 - lay.calf_radius_m - ground), 0.0), atol=1e-12)


def test_stance_width_costs_feet_closer_than_the_width_across_the_heading(layout):
    feet = {"FL": (0.2, 0.06, 0.05), "FR": (0.2, -0.06, 0.05), "RL": (-0.2, 0.13, 0.05), "RR": (-0.2, -0.13, 0.05)}
    b = make_batch(layout, **{f"foot_pos_{leg}": p for leg, p in feet.items()})
    np.testing.assert_allclose(residual("stance_width", b)[0, 0], [0.18 - 0.12, 0.0])
    # The same feet seen by a trunk turned 90° to the left: what was lateral is now along the heading.
    b = make_batch(layout, trunk_xaxis=(0.0, 1.0, 0.0), **{f"foot_pos_{leg}": p for leg, p in feet.items()})
    np.testing.assert_allclose(residual("stance_width", b)[0, 0], [0.18, 0.18])
    # Crossed feet (left of the right) cost more than their width.
    crossed = {**feet, "FL": (0.2, -0.1, 0.05)}
    b = make_batch(layout, **{f"foot_pos_{leg}": p for leg, p in crossed.items()})
    np.testing.assert_allclose(residual("stance_width", b)[0, 0], [0.18 + 0.04, 0.0])
    with pytest.raises(ValueError, match="stance_width_m"):
        costs.CostParams(stance_width_m=-0.1)


def test_contact_schedule_scores_each_foot_load_against_the_trot(layout):
    # At t = 0.125 s (phase 0.25 at 2 Hz) FL and RR are in swing, FR and RL in stance.
    loads = {"FL": 0.0, "FR": 20.0, "RL": 100.0, "RR": 60.0}
    b = make_batch(layout, **{f"foot_force_{leg}": f for leg, f in loads.items()})
    b.time[...] = 0.125
    np.testing.assert_allclose(residual("contact_schedule", b)[0, 0], [0.0, 0.5 - 1.0, 1.0 - 1.0, 1.0])
    b = dataclasses.replace(b, time=np.full_like(b.time, 0.375))  # phase 0.75: the pairs swap
    np.testing.assert_allclose(residual("contact_schedule", b)[0, 0], [-1.0, 0.5, 1.0, 1.0 - 1.0])


def test_a_duty_factor_above_a_half_stands_all_four_feet_between_the_swings(layout):
    from go1study import gait

    phase = np.linspace(0.0, 1.0, 401, endpoint=False)
    np.testing.assert_array_equal(gait.trot_reference_heights(phase, 0.03, 0.5), gait.trot_reference_heights(phase, 0.03))
    stance = gait.in_stance(phase, 0.6)
    # Each foot stands 60 % of the cycle; all four stand 2 × 10 % of it, never fewer than two.
    np.testing.assert_allclose(stance.mean(axis=0), 0.6, atol=0.01)
    assert stance.sum(axis=1).min() == 2 and np.mean(stance.sum(axis=1) == 4) == pytest.approx(0.2, abs=0.01)
    # FL swings from phase 0 to 0.4, its arc peaking at the schedule's height midway.
    h = gait.trot_reference_heights(np.array([0.2, 0.45]), 0.03, 0.6)
    np.testing.assert_allclose(h[:, 0], [0.03, 0.0], atol=1e-12)
    # The cost's gait and contact_schedule terms follow the same schedule: at phase 0.45 (t = 0.225 s)
    # FL has landed, so a foot still up costs in gait, and a loaded one is what contact_schedule wants.
    b = make_batch(layout, foot_force_FL=100.0, foot_force_FR=100.0, foot_force_RL=100.0, foot_force_RR=100.0)
    b = dataclasses.replace(b, time=np.full_like(b.time, 0.225), params=costs.CostParams(duty_factor=0.6))
    np.testing.assert_allclose(residual("contact_schedule", b)[0, 0], [0.0, 0.0, 0.0, 0.0])
    b = dataclasses.replace(b, params=costs.CostParams())
    np.testing.assert_allclose(residual("contact_schedule", b)[0, 0], [1.0, 0.0, 0.0, 1.0])
    with pytest.raises(ValueError, match=r"CostParams.duty_factor must be <= 0.9, got 0.95"):
        costs.CostParams(duty_factor=0.95)


def test_height_uses_the_target(layout):
    b = make_batch(layout)
    b.params = costs.CostParams(height_m=0.2)
    np.testing.assert_allclose(residual("height", b), 0.05)


# --------------------------------------------------------------------------------------
# Norms
# --------------------------------------------------------------------------------------
R = np.array([[3.0, 4.0], [0.0, 0.0], [-1.0, 0.0]])


def test_quadratic_norm_by_hand():
    np.testing.assert_allclose(costs.apply_norm(R, "quadratic", 0.1), [12.5, 0.0, 0.5])


def test_smooth_abs_norm_by_hand():
    p = 0.5
    expected = [np.sqrt(9 + p * p) - p + np.sqrt(16 + p * p) - p, 0.0, np.sqrt(1 + p * p) - p]
    np.testing.assert_allclose(costs.apply_norm(R, "smooth_abs", p), expected)


def test_l2_norm_by_hand():
    p = 0.5
    np.testing.assert_allclose(costs.apply_norm(R, "l2", p), [np.sqrt(25 + p * p) - p, 0.0, np.sqrt(1 + p * p) - p])


def test_smooth_abs_is_quadratic_near_zero_and_linear_far_away():
    r = np.array([[1e-3], [100.0]])
    out = costs.apply_norm(r, "smooth_abs", 0.1)
    assert out[0] == pytest.approx(1e-6 / (2 * 0.1), rel=1e-3)
    assert out[1] == pytest.approx(100.0 - 0.1, rel=1e-4)


def test_unknown_norm_is_rejected():
    with pytest.raises(ValueError, match="norm"):
        costs.apply_norm(R, "huber", 0.1)


# --------------------------------------------------------------------------------------
# Cost
# --------------------------------------------------------------------------------------
def test_evaluate_is_the_weighted_sum_over_terms_and_steps(layout):
    b = make_batch(layout, trunk_zaxis=(0.6, 0.0, 0.8), com_vel=(0.7, 0.2, 0.0))
    cost = costs.Cost(terms=(costs.CostTerm("upright", 2.0), costs.CostTerm("velocity", 3.0, "l2", 0.1)))
    per_step = 2.0 * 0.5 * (0.36 + 0.04) + 3.0 * (np.sqrt(0.08 + 0.01) - 0.1)
    np.testing.assert_allclose(cost.evaluate(b), H * per_step)
    assert cost.evaluate(b).shape == (N,)
    # The breakdown adds up to the total.
    bd = cost.breakdown(b)
    assert set(bd.columns) == {"candidate", "term", "cost"}
    np.testing.assert_allclose(bd.groupby("candidate")["cost"].sum().to_numpy(), cost.evaluate(b))


def test_with_weight_changes_one_term_or_adds_a_quadratic_one(layout):
    cost = costs.walking()
    heavier = cost.with_weight("gait", 1.0)
    assert dict((t.residual, t.weight) for t in heavier.terms)["gait"] == 1.0
    assert cost.terms == costs.walking().terms  # frozen: the original is unchanged
    added = cost.with_weight("lateral", 5.0)
    assert added.terms[-1] == costs.CostTerm("lateral", 5.0, "quadratic")
    b = make_batch(layout, com_pos=(0.0, 0.2, 0.3))
    np.testing.assert_allclose(added.evaluate(b) - cost.evaluate(b), H * 5.0 * 0.5 * 0.04)
    off = cost.with_weight("velocity", 0.0)
    assert np.all(off.evaluate(b) <= cost.evaluate(b))


def test_with_params_sets_targets():
    cost = costs.walking().with_params(goal_vx_mps=0.8)
    assert cost.params.goal_vx_mps == 0.8 and cost.params.height_m == costs.CostParams().height_m


@pytest.mark.parametrize("preset", sorted(costs.COSTS))
def test_preset_tables(preset):
    cost = costs.COSTS[preset]()
    table = cost.table()
    assert isinstance(table, pd.DataFrame)
    assert list(table.columns) == ["term", "weight", "norm", "norm_param", "residual"]
    assert list(table["term"]) == [t.residual for t in cost.terms]
    assert cost.name == preset


def test_paper_task_is_the_authors_cost():
    weights = {t.residual: (t.weight, t.norm) for t in costs.paper_task().terms}
    assert weights == {"upright": (3.0, "quadratic"), "velocity_paper": (1.0, "smooth_abs"),
                       "heading": (1.0, "quadratic"), "control": (0.2, "quadratic")}


def test_walking_cost_has_the_mjpc_quadruped_terms():
    names = {t.residual for t in costs.walking().terms}
    assert {"upright", "height", "gait", "balance", "effort", "posture", "velocity", "heading"} <= names


BAD_TERMS = {
    "unknown residual": (dict(residual="speed", weight=1.0), ValueError, "CostTerm.residual"),
    "negative weight": (dict(residual="upright", weight=-1.0), ValueError, "CostTerm.weight"),
    "weight not a number": (dict(residual="upright", weight="1"), TypeError, "CostTerm.weight"),
    "nan weight": (dict(residual="upright", weight=float("nan")), ValueError, "CostTerm.weight"),
    "unknown norm": (dict(residual="upright", weight=1.0, norm="huber"), ValueError, "CostTerm.norm"),
    "zero norm param": (dict(residual="upright", weight=1.0, norm="l2", norm_param=0.0), ValueError,
                        "CostTerm.norm_param"),
}


@pytest.mark.parametrize("kwargs, error, name", BAD_TERMS.values(), ids=BAD_TERMS.keys())
def test_bad_cost_term_names_the_field(kwargs, error, name):
    with pytest.raises(error, match=name.replace(".", r"\.")):
        costs.CostTerm(**kwargs)


def test_bad_costs_are_rejected():
    with pytest.raises(TypeError, match="Cost.terms"):
        costs.Cost(terms=())
    with pytest.raises(TypeError, match="Cost.terms"):
        costs.Cost(terms=("upright",))
    with pytest.raises(ValueError, match="twice"):
        costs.Cost(terms=(costs.CostTerm("upright", 1.0), costs.CostTerm("upright", 2.0)))
    with pytest.raises(ValueError, match="residual"):
        costs.walking().with_weight("speed", 1.0)
    with pytest.raises(dataclasses.FrozenInstanceError):
        costs.walking().name = "x"


def test_legs_gathers_the_four_legs_in_order_as_the_sensors_say(layout):
    b = make_batch(layout, foot_pos_FL=(1, 2, 3), foot_pos_FR=(4, 5, 6), foot_pos_RL=(7, 8, 9),
                   foot_pos_RR=(10, 11, 12), knee_pos_RR=(0, 0, 0.7))
    feet = b.legs("foot_pos")
    assert feet.shape == (N, H, 4, 3)
    np.testing.assert_array_equal(feet[0, 0], [[1, 2, 3], [4, 5, 6], [7, 8, 9], [10, 11, 12]])
    np.testing.assert_array_equal(b.feet_pos(), feet)
    assert b.legs("knee_pos")[1, 2, 3, 2] == 0.7
    assert b.legs("foot_force").shape == (N, H, 4, 1)


def test_legs_stacks_sensors_that_are_not_adjacent(layout):
    # A layout whose leg sensors are out of order must be gathered leg by leg, not reshaped.
    class Shuffled:
        model = layout.model

        def sensor(self, name):
            order = {"FL": "RR", "FR": "RL", "RL": "FR", "RR": "FL"}
            prefix, leg = name.rsplit("_", 1)
            return layout.sensor(f"{prefix}_{order[leg]}") if leg in order else layout.sensor(name)

    b = make_batch(layout, foot_pos_FL=(1, 0, 0), foot_pos_RR=(4, 0, 0))
    b = dataclasses.replace(b, layout=Shuffled())
    np.testing.assert_array_equal(b.legs("foot_pos")[0, 0, :, 0], [4, 0, 0, 1])


@pytest.mark.parametrize("norm", costs.NORMS)
def test_summed_norm_is_the_per_step_norm_summed_over_steps(norm):
    r = np.random.default_rng(0).normal(size=(5, 7, 3))[:, :, ::-1]  # a strided view, as residuals are
    np.testing.assert_allclose(costs.summed_norm(r, norm, 0.2), costs.apply_norm(r, norm, 0.2).sum(axis=1),
                               rtol=1e-12)


def test_batch_helpers_match_plain_numpy(layout):
    b = make_batch(layout, foot_pos_FL=(0.1, 0.2, 0.05), foot_pos_FR=(0.3, -0.2, 0.02),
                   foot_pos_RL=(-0.2, 0.1, 0.07), foot_pos_RR=(-0.1, -0.3, 0.04))
    feet = b.feet_pos()
    np.testing.assert_allclose(b.feet_mean(), feet.mean(axis=-2))
    np.testing.assert_allclose(b.ground_z(), feet[..., 2].min(axis=-1, keepdims=True) - go1.FOOT_RADIUS_M)
    # One clock for every candidate: the phase is computed once per step and broadcast.
    t = np.broadcast_to(np.linspace(0.0, 0.2, H), (N, H)).copy()
    b = dataclasses.replace(b, time=t)
    assert b.phase().shape == (1, H)
    t[1] += 0.1
    b = dataclasses.replace(b, time=t)
    np.testing.assert_allclose(b.phase(), np.mod(t * b.params.cadence_hz, 1.0))
