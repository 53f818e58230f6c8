"""runner.ClosedLoop: the stepping object behind runner.run and the live viewer."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from go1study import runner
from go1study.controllers import StandController


def _scenario(**kw):
    kw.setdefault("pushes", (runner.Push(force_n=(120.0, 60.0, 0.0), start_s=0.3, duration_s=0.2),))
    return runner.Scenario(scene=kw.pop("scene", "uneven"), duration_s=kw.pop("duration_s", 0.8), **kw)


def _step_to_end(loop: runner.ClosedLoop) -> list[float]:
    advanced = []
    while not loop.done:
        advanced.append(loop.step())
    return advanced


@pytest.mark.parametrize("scene_name", ["flat", "uneven"])
def test_stepping_by_hand_gives_exactly_what_run_gives(scene_name):
    scenario = _scenario(scene=scene_name)
    loop = runner.ClosedLoop(StandController(), scenario)
    advanced = _step_to_end(loop)
    by_hand = loop.trajectory()
    ran = runner.run(StandController(), scenario)
    pd.testing.assert_frame_equal(by_hand.frame, ran.frame, check_exact=True)
    for key in ("failed", "failure_time_s", "failure_reason", "sim_time_s", "scenario"):
        assert by_hand.meta[key] == ran.meta[key], key
    assert "added_pushes" not in ran.meta
    # Each step advances to the next event: never past a log tick, and the total is the trial.
    assert max(advanced) <= scenario.log_dt_s + 1e-12
    assert sum(advanced) == pytest.approx(scenario.duration_s)
    assert loop.step() == 0.0 and loop.done


def test_a_push_added_during_the_trial_acts_as_the_scenarios_push():
    push = runner.Push(force_n=(0.0, 150.0, 0.0), start_s=0.3, duration_s=0.2)
    planned = runner.run(StandController(), _scenario(scene="flat", pushes=(push,)))
    loop = runner.ClosedLoop(StandController(), _scenario(scene="flat", pushes=()))
    while loop.time_s < push.start_s - 1e-9:
        loop.step()
        assert not loop.push_force_n.any()
    loop.add_push(push)
    seen = []
    while not loop.done:
        loop.step()
        seen.append(loop.push_force_n[1])
    by_hand = loop.trajectory()
    pd.testing.assert_frame_equal(by_hand.frame, planned.frame, check_exact=True)
    assert by_hand.meta["added_pushes"] == [{"force_n": (0.0, 150.0, 0.0), "start_s": 0.3, "duration_s": 0.2}]
    assert 150.0 in seen and seen[-1] == 0.0
    assert by_hand.frame["push_fy"].max() == 150.0


def test_add_push_rejects_the_past_the_end_and_off_grid():
    loop = runner.ClosedLoop(StandController(), _scenario(scene="flat", pushes=()))
    for _ in range(20):
        loop.step()
    now = loop.time_s
    assert now > 0.1
    with pytest.raises(ValueError, match="in the past"):
        loop.add_push(runner.Push(force_n=(10.0, 0.0, 0.0), start_s=now - 0.1))
    with pytest.raises(ValueError, match="after the trial"):
        loop.add_push(runner.Push(force_n=(10.0, 0.0, 0.0), start_s=0.7, duration_s=0.2))
    with pytest.raises(ValueError, match="multiple of the physics step"):
        loop.add_push(runner.Push(force_n=(10.0, 0.0, 0.0), start_s=round(now, 6) + 0.003))
    with pytest.raises(TypeError, match="Push"):
        loop.add_push((10.0, 0.0, 0.0))
    assert loop.added_pushes == []


def test_closed_loop_checks_its_arguments():
    with pytest.raises(TypeError, match="scenario"):
        runner.ClosedLoop(StandController(), "flat")
    with pytest.raises(TypeError, match="controller"):
        runner.ClosedLoop(object(), runner.Scenario(duration_s=0.1))
    with pytest.raises(ValueError, match="control_dt_s"):
        runner.ClosedLoop(StandController(control_dt_s=0.015), runner.Scenario(duration_s=0.1))


def test_push_force_sums_overlapping_pushes():
    pushes = (runner.Push(force_n=(10.0, 0.0, 0.0), start_s=0.1, duration_s=0.2),
              runner.Push(force_n=(0.0, 5.0, 0.0), start_s=0.2, duration_s=0.2))
    loop = runner.ClosedLoop(StandController(), runner.Scenario(duration_s=0.5, pushes=pushes))
    dt = loop.dt
    np.testing.assert_array_equal(loop.push_force(int(round(0.05 / dt))), [0.0, 0.0, 0.0])
    np.testing.assert_array_equal(loop.push_force(int(round(0.25 / dt))), [10.0, 5.0, 0.0])
    np.testing.assert_array_equal(loop.push_force(int(round(0.35 / dt))), [0.0, 5.0, 0.0])
