"""Metrics on synthetic signals whose answers are known by hand."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

from go1study import metrics, runner


# ---------------------------------------------------------------- cost of transport
def _power_signals(n: int = 10):
    # Joint 0 does +6 W, joint 1 does -4 W (braking), at every sample.
    torque = np.tile([2.0, -1.0], (n, 1))
    joint_vel = np.tile([3.0, 4.0], (n, 1))
    return torque, joint_vel


def test_mechanical_energy_positive_only_and_absolute():
    torque, joint_vel = _power_signals()
    # 10 samples of 0.1 s: 1 s in all.
    assert metrics.mechanical_energy(torque, joint_vel, 0.1) == pytest.approx(6.0)
    assert metrics.mechanical_energy(torque, joint_vel, 0.1, positive_only=False) == pytest.approx(10.0)


@pytest.mark.parametrize("positive_only, energy_j", [(True, 6.0), (False, 10.0)], ids=["paper", "abs"])
def test_cost_of_transport_both_variants(positive_only, energy_j):
    torque, joint_vel = _power_signals()
    cot = metrics.cost_of_transport(torque, joint_vel, 0.1, 2.0, mass_kg=12.0, gravity=9.81,
                                    positive_only=positive_only)
    assert cot == pytest.approx(energy_j / (12.0 * 9.81 * 2.0))


def test_cost_of_transport_scales_inversely_with_mass_and_distance():
    torque, joint_vel = _power_signals()
    base = metrics.cost_of_transport(torque, joint_vel, 0.1, 1.0)
    assert metrics.cost_of_transport(torque, joint_vel, 0.1, 2.0) == pytest.approx(base / 2)
    assert metrics.cost_of_transport(torque, joint_vel, 0.1, 1.0, mass_kg=24.0) == pytest.approx(base / 2)


def test_trajectory_cost_of_transport_uses_the_frame_columns():
    n = 11
    t = np.linspace(0.0, 1.0, n)  # dt = 0.1 s
    frame = pd.DataFrame({"t": t, "x": t * 2.0, "y": np.zeros(n)})  # 2 m travelled
    for j in range(12):
        frame[f"tau_{j}"] = 1.0
        frame[f"dq_{j}"] = 0.5 if j == 0 else -0.5  # only joint 0 does positive work: 0.5 W
    expected = 0.5 * 0.1 * n / (12.0 * 9.81 * 2.0)
    assert metrics.trajectory_cost_of_transport(frame) == pytest.approx(expected)
    assert metrics.trajectory_cost_of_transport(frame, positive_only=False) == pytest.approx(12 * expected)


# ---------------------------------------------------------------- velocities and distance
def test_mean_forward_velocity_skips_the_start():
    t = np.arange(0.0, 10.0, 0.01)
    vx = np.where(t < 2.0, 0.0, 0.5)
    assert metrics.mean_forward_velocity(t, vx, after_s=2.0) == pytest.approx(0.5)
    assert metrics.mean_forward_velocity(t, vx, after_s=0.0) == pytest.approx(0.4)


def test_lateral_velocity_variance_of_a_sine():
    t = np.arange(0.0, 10.0, 0.001)
    vy = 0.1 * np.sin(2 * np.pi * t)  # variance of A sin over whole periods: A^2 / 2
    assert metrics.lateral_velocity_variance(t, vy, after_s=2.0) == pytest.approx(0.005, rel=1e-3)
    assert metrics.lateral_velocity_variance(t, np.full_like(t, 0.3)) == pytest.approx(0.0, abs=1e-15)


def test_distance_travelled_is_net_horizontal_displacement():
    assert metrics.distance_travelled([0.0, 1.0, 3.0], [0.0, 5.0, 4.0]) == pytest.approx(5.0)
    assert metrics.distance_travelled([1.0], [1.0]) == 0.0


# ---------------------------------------------------------------- failures
def test_failure_time():
    t = [0.0, 0.1, 0.2, 0.3]
    assert metrics.failure_time(t, [False, False, True, True]) == pytest.approx(0.2)
    assert metrics.failure_time(t, [False] * 4) is None


# ---------------------------------------------------------------- smoothing and pushes
def test_trailing_mean_by_hand():
    t = np.arange(5.0)
    v = np.array([0.0, 1.0, 2.0, 3.0, 4.0])
    np.testing.assert_allclose(metrics.trailing_mean(t, v, 2.0), [0.0, 0.5, 1.5, 2.5, 3.5])
    np.testing.assert_allclose(metrics.trailing_mean(t, v, 0.0), v)
    np.testing.assert_allclose(metrics.trailing_mean(t, v, 3.0), [0.0, 0.5, 1.0, 2.0, 3.0])  # causal


def _decaying_push_signal(amplitude: float = 1.0, tau_s: float = 0.5, ref: float = 0.5, dt: float = 0.001):
    """v = ref until the push ends at 1.2 s, then ref + A exp(-(t - 1.2) / tau)."""
    t = np.arange(0.0, 5.0, dt)
    v = np.full_like(t, ref)
    after = t >= 1.2
    v[after] += amplitude * np.exp(-(t[after] - 1.2) / tau_s)
    return t, v


def test_push_response_overshoot_and_settling_by_hand():
    t, v = _decaying_push_signal()
    r = metrics.push_response(t, v, push_start_s=1.0, push_end_s=1.2, band=0.1, window_s=3.0, smooth_s=0.0)
    assert r["reference"] == pytest.approx(0.5)  # mean over the second before the push
    assert r["overshoot"] == pytest.approx(1.0)  # the peak, right at the push end
    # Enters the band when exp(-s / 0.5) = 0.1: s = 0.5 ln 10 = 1.151 s.
    assert r["settling_time_s"] == pytest.approx(0.5 * math.log(10.0), abs=0.002)
    assert r["settled"] is True


def test_push_response_smoothing_lowers_the_peak():
    t, v = _decaying_push_signal()
    raw = metrics.push_response(t, v, push_start_s=1.0, push_end_s=1.2, smooth_s=0.0)
    smooth = metrics.push_response(t, v, push_start_s=1.0, push_end_s=1.2, smooth_s=0.2)
    assert smooth["overshoot"] < raw["overshoot"]
    assert smooth["settling_time_s"] > raw["settling_time_s"]  # a trailing mean lags


def test_push_response_never_settles():
    t, v = _decaying_push_signal(tau_s=100.0)
    r = metrics.push_response(t, v, push_start_s=1.0, push_end_s=1.2, band=0.1, window_s=2.0, smooth_s=0.0)
    assert r["settling_time_s"] == math.inf and r["settled"] is False


def test_push_response_with_a_given_reference():
    t, v = _decaying_push_signal(ref=0.5)
    r = metrics.push_response(t, v, push_start_s=1.0, push_end_s=1.2, reference=0.0, smooth_s=0.0, band=0.1)
    assert r["reference"] == 0.0
    assert r["overshoot"] == pytest.approx(1.5)
    assert r["settling_time_s"] == math.inf  # it settles at 0.5, outside the band around 0


def test_push_response_already_settled():
    t = np.arange(0.0, 5.0, 0.01)
    r = metrics.push_response(t, np.full_like(t, 0.5), push_start_s=1.0, push_end_s=1.2, smooth_s=0.0)
    assert r["overshoot"] == pytest.approx(0.0) and r["settling_time_s"] == 0.0


def test_position_deviation_from_the_pre_push_trend():
    t = np.arange(0.0, 4.0, 0.01)
    x = 0.5 * t + np.where(t >= 1.5, 0.2, 0.0)  # a 0.2 m step off the 0.5 m/s line
    assert metrics.position_deviation(t, x, push_start_s=1.0) == pytest.approx(0.2, abs=1e-9)


# ---------------------------------------------------------------- frame-level summaries
def _synthetic_frame(n: int = 401, dt: float = 0.01) -> pd.DataFrame:
    t = np.arange(n) * dt
    frame = pd.DataFrame(0.0, index=range(n), columns=runner.COLUMNS)
    frame["t"] = t
    frame["x"] = 0.5 * t
    frame["vx"] = 0.5
    frame["vy"] = 0.0
    frame["trunk_height"] = 0.27
    for col in [c for c in frame.columns if c.startswith("tau_") and c.endswith("_calf")]:
        frame[col] = 2.0  # knees
    for col in [c for c in frame.columns if c.startswith("tau_") and c.endswith("_thigh")]:
        frame[col] = np.where(np.arange(n) % 2, 1.0, -1.0)  # hips: RMS 1
    frame["failed"] = t >= 3.0
    return frame


def test_rms_torque_by_joint_kind():
    out = metrics.rms_torque_by_joint_kind(_synthetic_frame())
    assert out == pytest.approx({"abduction": 0.0, "hip": 1.0, "knee": 2.0})


def test_summarize():
    frame = _synthetic_frame()
    s = metrics.summarize(frame, after_s=2.0)
    assert s["mean_vx_mps"] == pytest.approx(0.5)
    assert s["vy_variance"] == pytest.approx(0.0)
    assert s["distance_m"] == pytest.approx(2.0)
    assert s["failure_time_s"] == pytest.approx(3.0)
    assert s["mean_trunk_height_m"] == pytest.approx(0.27)
    assert "cot_paper" in s and s["cot_paper"] >= 0.0


def _contact_frame(swing: np.ndarray, t: np.ndarray) -> pd.DataFrame:
    return pd.DataFrame({"t": t, **{f"contact_{leg}": ~swing[:, i] for i, leg in enumerate(metrics.LEGS)}})


def test_gait_pattern_of_the_schedule_itself_and_of_a_three_legged_walk():
    from go1study import gait

    t = np.round(np.arange(0.0, 4.0, 0.01), 2) + 0.001  # off the phase boundaries
    swing = gait.trot_reference_heights(gait.phase_at(t, 2.0), 1.0) > 0
    trot = metrics.gait_pattern(_contact_frame(swing, t), after_s=0.0, cadence_hz=2.0)
    for leg in metrics.LEGS:
        assert trot[f"stance_{leg}"] == pytest.approx(0.5, abs=0.02)
    assert trot["diagonal_FL_RR"] == 1.0 and trot["diagonal_FR_RL"] == 1.0
    assert trot["schedule_agreement"] == 1.0
    # Half a cycle late: the same trot, against the schedule everywhere.
    late = gait.trot_reference_heights(gait.phase_at(t + 0.25, 2.0), 1.0) > 0
    assert metrics.gait_pattern(_contact_frame(late, t), after_s=0.0, cadence_hz=2.0)["schedule_agreement"] == 0.0
    # The rear-left foot never lifts.
    three = swing.copy()
    three[:, metrics.LEGS.index("RL")] = False
    out = metrics.gait_pattern(_contact_frame(three, t), after_s=0.0)
    assert out["stance_RL"] == 1.0 and out["diagonal_FR_RL"] == pytest.approx(0.5, abs=0.02)
    assert "schedule_agreement" not in out


def test_gait_pattern_needs_contact_columns():
    with pytest.raises(ValueError, match="contact_FL"):
        metrics.gait_pattern(pd.DataFrame({"t": [0.0, 1.0]}), after_s=0.0)
