"""The closed-loop runner: pushes, failure detection, divergence handling and the trajectory record."""

from __future__ import annotations

import mujoco
import numpy as np
import pandas as pd
import pytest

import go1study
from go1study import model as go1
from go1study import runner
from go1study.controllers import Controller, StandController

GRAVITY = 9.81


class FoldController(StandController):
    """Folds the legs under the trunk (thighs up, knees fully bent): the trunk drops onto the ground."""

    name = "fold"

    def act(self, *, model, data):
        return np.tile([0.0, 1.4, -2.7], 4)


class NaNController(StandController):
    """Returns NaN targets after ``after_s`` seconds."""

    name = "nan"

    def __init__(self, after_s: float = 0.2):
        super().__init__()
        self.after_s = after_s

    def act(self, *, model, data):
        return np.full(12, np.nan) if data.time >= self.after_s else super().act(model=model, data=data)


class CorruptingController(StandController):
    """Writes NaN into the joint velocities: the simulation diverges as a bad model would."""

    name = "corrupt"

    def act(self, *, model, data):
        if data.time >= 0.2:
            data.qvel[6:] = np.nan
        return super().act(model=model, data=data)


def _impulse_response(scene_name: str, direction: tuple[float, float, float], force_n: float = 1000.0,
                      duration_s: float = 0.02, start_s: float = 1.0):
    push = runner.Push(force_n=tuple(force_n * np.asarray(direction)), start_s=start_s, duration_s=duration_s)
    # Log at the physics step so that rows fall exactly at the push's start and end.
    scenario = runner.Scenario(scene=scene_name, duration_s=start_s + 0.1, pushes=(push,), log_dt_s=0.01)
    traj = runner.run(StandController(), scenario)
    f = traj.frame
    before = f.loc[np.isclose(f["t"], start_s)].iloc[0]
    after = f.loc[np.isclose(f["t"], start_s + duration_s)].iloc[0]
    dv = after[["vx", "vy", "vz"]].to_numpy(float) - before[["vx", "vy", "vz"]].to_numpy(float)
    expected = np.asarray(direction[:2]) * force_n * duration_s / traj.meta["model_mass_kg"]
    return traj, scenario, dv, expected


@pytest.mark.parametrize("direction", [(1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (-1.0, 0.0, 0.0)], ids=["+x", "+y", "-x"])
@pytest.mark.parametrize("scene_name", ["flat", "slippery"])
def test_push_changes_com_velocity_by_impulse_over_mass(scene_name, direction):
    # 1000 N for 0.02 s on the standing robot: J/m = 20 N·s / 12.74 kg = 1.57 m/s.
    traj, scenario, dv, expected = _impulse_response(scene_name, direction)
    # Tolerance: the only other horizontal force on the robot is ground friction, at most
    # mu * N per contact (MuJoCo's pyramidal cone). Over the push its impulse is at most
    # mu * m * g * dt (0.12 m/s of velocity on flat ground, 0.04 on slippery) if the normal
    # load stays at m*g; the push also shifts the load, so we use the measured normal
    # impulse instead: integral(N) dt = m * (dvz + g * dt), exact from vertical momentum.
    # A 5 % margin covers the contact softness and round-off.
    mu = scenario.scene.foot_friction
    dt = 0.02
    friction_bound = mu * (dv[2] + GRAVITY * dt)
    assert 0.0 < friction_bound < 2.0 * mu * GRAVITY * dt  # same size as the naive bound
    assert np.linalg.norm(dv[:2] - expected) <= 1.05 * friction_bound + 1e-3
    # And the change points along the push.
    assert np.dot(dv[:2], expected) / np.linalg.norm(expected) > 0.9 * np.linalg.norm(expected)


def test_push_on_uneven_moves_the_robot_along_the_push():
    # The heightfield's prism edges give some foot contacts normals up to ~30 degrees off
    # vertical even on the level spawn patch, so the flat-ground friction bound is not exact
    # here; check the direction and size to within 15 %.
    _, _, dv, expected = _impulse_response("uneven", (1.0, 0.0, 0.0))
    assert np.linalg.norm(dv[:2] - expected) < 0.15 * np.linalg.norm(expected)


def test_push_is_logged_only_while_applied():
    push = runner.Push(force_n=(0.0, 50.0, 0.0), start_s=0.4, duration_s=0.2)
    traj = runner.run(StandController(), runner.Scenario(duration_s=1.0, pushes=(push,)))
    f = traj.frame
    on = (f["t"] >= 0.4 - 1e-9) & (f["t"] < 0.6 - 1e-9)
    assert (f.loc[on, "push_fy"] == 50.0).all()
    assert (f.loc[~on, ["push_fx", "push_fy", "push_fz"]] == 0.0).all().all()
    assert not traj.failed


def test_standing_robot_does_not_fail_on_any_scene(scene_name):
    traj = runner.run(StandController(), runner.Scenario(scene=scene_name, duration_s=2.0))
    assert not traj.failed, traj.failure_reason
    assert traj.failure_time_s is None and traj.failure_reason is None
    f = traj.frame
    assert f[[f"contact_{leg}" for leg in go1.LEGS]].iloc[-1].all()
    assert f["trunk_height"].iloc[-1] > 0.2
    assert np.isfinite(f.select_dtypes("number").to_numpy()).all()


def test_trunk_on_ground_is_a_failure():
    traj = runner.run(FoldController(), runner.Scenario(duration_s=1.5))
    assert traj.failed
    assert traj.failure_reason.startswith("non-foot ground contact")
    f = traj.frame
    assert f["failed"].iloc[-1] and not f["failed"].iloc[0]
    first = f.loc[f["failed"], "t"].iloc[0]
    assert first == pytest.approx(traj.failure_time_s, abs=0.02 + 1e-9)
    assert f["nonfoot_contact"].any()
    assert f["trunk_height"].iloc[-1] < 0.15  # the trunk really is down
    # Without stop_on_failure the trial runs to the end.
    assert f["t"].iloc[-1] == pytest.approx(1.5)


def test_huge_push_knocks_it_over_and_stop_on_failure_ends_the_trial():
    push = runner.Push(force_n=(0.0, 3000.0, 0.0), start_s=0.5, duration_s=0.05)
    full = runner.run(StandController(), runner.Scenario(duration_s=3.0, pushes=(push,)))
    stopped = runner.run(StandController(), runner.Scenario(duration_s=3.0, pushes=(push,), stop_on_failure=True))
    assert full.failed and stopped.failed
    assert full.failure_time_s == pytest.approx(stopped.failure_time_s)
    assert full.frame["t"].iloc[-1] == pytest.approx(3.0)
    assert stopped.frame["t"].iloc[-1] == pytest.approx(stopped.failure_time_s)
    assert stopped.frame["failed"].iloc[-1]
    assert stopped.meta["sim_time_s"] < full.meta["sim_time_s"]


def test_nan_action_ends_the_trial_as_failed_without_raising():
    traj = runner.run(NaNController(after_s=0.2), runner.Scenario(duration_s=1.0))
    assert traj.failed
    assert "invalid action" in traj.failure_reason and "non-finite" in traj.failure_reason
    assert traj.failure_time_s == pytest.approx(0.2)
    assert len(traj.frame) > 0


@pytest.mark.parametrize("bad", [None, "stand", np.zeros(11), np.zeros((12, 2))], ids=["None", "str", "short", "2d"])
def test_malformed_action_is_reported(bad):
    class Bad(StandController):
        def act(self, *, model, data):
            return bad

    traj = runner.run(Bad(), runner.Scenario(duration_s=0.5))
    assert traj.failed and "invalid action" in traj.failure_reason


def test_nan_state_is_reported_as_diverged(in_tmp_dir):
    traj = runner.run(CorruptingController(), runner.Scenario(duration_s=1.0))
    assert traj.failed
    assert traj.failure_reason.startswith("diverged")
    assert traj.failure_time_s == pytest.approx(0.2, abs=0.03)


def test_diverging_scenario_is_reported_not_raised(in_tmp_dir):
    # 10^9 N on a 12.7 kg robot: accelerations beyond MuJoCo's bound, so MuJoCo warns and resets.
    push = runner.Push(force_n=(0.0, 0.0, 1e9), start_s=0.1, duration_s=0.1)
    traj = runner.run(StandController(), runner.Scenario(duration_s=0.5, pushes=(push,)))
    assert traj.failed and traj.failure_reason.startswith("diverged")
    assert 0.1 <= traj.failure_time_s <= 0.2 + 1e-9


def test_metadata_and_columns():
    scenario = runner.Scenario(scene="slippery", duration_s=0.5, seed=3)
    traj = runner.run(StandController(), scenario)
    meta = traj.meta
    for key in ["scenario", "controller", "seed", "package_version", "git_commit", "mujoco_version",
                "model_mass_kg", "sim_time_s", "wall_time_s", "realtime_factor", "failed",
                "failure_time_s", "failure_reason"]:
        assert key in meta, key
    assert meta["seed"] == 3 and meta["package_version"] == go1study.__version__
    assert meta["mujoco_version"] == mujoco.__version__
    assert meta["scenario"]["scene"]["name"] == "slippery"
    assert meta["controller"]["controller"] == "stand"
    assert isinstance(meta["git_commit"], str) and meta["git_commit"]
    assert meta["model_mass_kg"] == pytest.approx(12.74, abs=0.01)
    f = traj.frame
    assert isinstance(f, pd.DataFrame) and list(f.columns) == runner.COLUMNS
    for prefix in ("q_", "dq_", "tau_"):
        assert len([c for c in f.columns if c.startswith(prefix)]) == 12
    assert len([c for c in f.columns if c.startswith("contact_")]) == 4
    # One row per log period, from 0 to the end.
    np.testing.assert_allclose(np.diff(f["t"]), scenario.log_dt_s, atol=1e-9)
    assert f["t"].iloc[0] == 0.0 and f["t"].iloc[-1] == pytest.approx(0.5)
    assert f["failed"].dtype == bool


def test_torques_respect_the_limits():
    push = runner.Push(force_n=(200.0, 0.0, 0.0), start_s=0.2, duration_s=0.2)
    traj = runner.run(StandController(), runner.Scenario(duration_s=1.0, pushes=(push,)))
    tau = traj.frame[[c for c in traj.frame.columns if c.startswith("tau_")]].to_numpy()
    assert (np.abs(tau) <= go1.ModelConfig().torque_limits() + 1e-9).all()
    assert np.abs(tau).max() > 1.0  # the servos do work against gravity


def test_runner_is_deterministic():
    push = runner.Push(force_n=(100.0, 50.0, 0.0), start_s=0.3, duration_s=0.2)
    scenario = runner.Scenario(scene="uneven", duration_s=0.8, pushes=(push,))
    a = runner.run(StandController(), scenario).frame
    b = runner.run(StandController(), scenario).frame
    pd.testing.assert_frame_equal(a, b)


def test_logged_state_is_the_present_not_one_substep_old():
    # Replaying the logged qpos must give the logged CoM: the log is consistent within a row.
    traj = runner.run(StandController(), runner.Scenario(duration_s=0.3, pushes=(
        runner.Push(force_n=(300.0, 0.0, 0.0), start_s=0.1, duration_s=0.1),)))
    model = go1.make_model("flat")
    data = mujoco.MjData(model)
    lay = go1.Layout(model)
    for _, row in traj.frame.iloc[::5].iterrows():
        data.qpos[:] = row[[f"qpos_{i}" for i in range(19)]].to_numpy(float)
        mujoco.mj_forward(model, data)
        np.testing.assert_allclose(data.sensordata[lay.sensor("com_pos")], row[["x", "y", "z"]].to_numpy(float),
                                   atol=1e-9)


def test_stand_controller_follows_the_protocol():
    assert isinstance(StandController(), Controller)
    np.testing.assert_array_equal(StandController().act(model=None, data=None), go1.HOME_JOINTS)


def test_push_along_directions():
    p = runner.push_along("-y", force_n=80.0, start_s=1.0)
    assert p.force_n == (-0.0, -80.0, -0.0) or np.allclose(p.force_n, (0.0, -80.0, 0.0))
    assert p.magnitude_n == pytest.approx(80.0) and p.end_s == pytest.approx(1.2)
