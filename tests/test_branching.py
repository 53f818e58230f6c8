"""Branched push trials: the same trajectory as a trial run alone, bit for bit, and the shared walk
simulated once."""

from __future__ import annotations

import dataclasses

import pandas as pd
import pytest

from go1study import branching, planner, runner
from go1study import experiments as ex

#: The study's planner shrunk for a test: two rounds per replan, integral action, 4 candidates.
SMALL_STUDY = dataclasses.replace(planner.study(), n_samples=4, horizon_s=0.05, nthread=1)
SPECS = {"stand": ex.stand(), "ppo": ex.ppo(), "mpc": ex.mpc(SMALL_STUDY)}


def _push(direction: str, force_n: float, start_s: float = 0.3):
    return ex.push_scenario(0, direction, force_n=force_n, duration_s=0.0, earliest_s=start_s, spread_s=0.0,
                            after_push_s=0.2)


def _fresh(spec):
    """A controller built for this trial only (no state left from another trial)."""
    ex.specs._CONTROLLERS.clear()
    return ex.make_controller(spec)


@pytest.fixture(autouse=True)
def _clean():
    branching.forget()
    yield
    branching.forget()
    ex.specs._CONTROLLERS.clear()


def _same(a: runner.Trajectory, b: runner.Trajectory) -> None:
    pd.testing.assert_frame_equal(a.frame, b.frame, check_exact=True)
    assert (a.failed, a.failure_time_s, a.failure_reason) == (b.failed, b.failure_time_s, b.failure_reason)
    assert a.meta["scenario"] == b.meta["scenario"]


@pytest.mark.parametrize("kind", list(SPECS))
def test_branched_trials_equal_trials_run_alone(kind):
    spec = SPECS[kind]
    scenarios = [_push("+x", 150.0), _push("-y", 250.0), _push("+x", 60.0)]
    alone = [runner.run(_fresh(spec), sc) for sc in scenarios]
    ex.specs._CONTROLLERS.clear()
    controller = ex.make_controller(spec)
    branched = [branching.run(controller, sc, share=kind) for sc in scenarios]
    for a, b in zip(alone, branched):
        _same(a, b)
    # The pushes differ, so the branches do: the test compares trajectories that could differ.
    assert not alone[0].frame["vy"].equals(alone[1].frame["vy"])


def test_the_shared_walk_is_simulated_once(monkeypatch):
    steps = []
    real = runner.ClosedLoop.step

    def counted(self):
        steps.append(self.k)
        return real(self)

    monkeypatch.setattr(runner.ClosedLoop, "step", counted)
    controller = ex.make_controller(SPECS["stand"])
    branching.run(controller, _push("+x", 100.0), share="stand")
    first = len(steps)
    branching.run(controller, _push("-x", 100.0), share="stand")
    second = len(steps) - first
    assert min(steps[first:]) == round(0.3 / ex.push_scenario(0, "+x").model.timestep_s)
    assert second < first


def test_a_branch_continues_with_a_rebuilt_planner():
    """A worker frees an MPC planner's threads between trials; the next branch uses the new planner's pool."""
    spec = SPECS["mpc"]
    first, second = _push("+y", 150.0), _push("-x", 200.0)
    alone = runner.run(_fresh(spec), second)
    ex.specs._CONTROLLERS.clear()
    controller = ex.make_controller(spec)
    branching.run(controller, first, share="mpc")
    controller.close()  # as trials.release() does: the planner and its pool are gone
    _same(alone, branching.run(controller, second, share="mpc"))


def test_only_trials_of_one_controller_and_push_time_share_a_walk():
    a = _push("+x", 150.0)
    assert branching.prefix_key("c", a) == branching.prefix_key("c", _push("-y", 90.0))
    assert branching.prefix_key("c", a) != branching.prefix_key("other", a)
    assert branching.prefix_key("c", a) != branching.prefix_key("c", _push("+x", 150.0, start_s=0.32))
    assert branching.prefix_key("c", ex.walk_scenario(0, duration_s=0.2)) is None
    longer = dataclasses.replace(a, duration_s=a.duration_s + 0.1)
    assert branching.prefix_key("c", a) != branching.prefix_key("c", longer)


def test_cached_push_trials_share_walks_and_match_trials_run_alone(tmp_path, monkeypatch):
    monkeypatch.setenv("GO1STUDY_CACHE", str(tmp_path / "cache"))
    monkeypatch.delenv("GO1STUDY_FAST", raising=False)
    monkeypatch.chdir(tmp_path)
    spec = SPECS["mpc"]
    scenarios = [_push(d, 150.0) for d in ("+x", "-x", "+y", "-y")]
    batch = ex.run_many([(spec, sc) for sc in scenarios], executor="inline")
    for sc, traj in zip(scenarios, batch):
        _same(runner.run(_fresh(spec), sc), traj)


def test_push_trials_on_two_worker_processes_match_trials_run_alone(tmp_path, monkeypatch):
    monkeypatch.setenv("GO1STUDY_CACHE", str(tmp_path / "cache"))
    monkeypatch.delenv("GO1STUDY_FAST", raising=False)
    monkeypatch.chdir(tmp_path)
    spec = SPECS["mpc"]
    scenarios = [_push(d, f) for d in ("+x", "-y") for f in (80.0, 200.0)]
    batch = ex.run_many([(spec, sc) for sc in scenarios], executor="processes:2")
    for sc, traj in zip(scenarios, batch):
        _same(runner.run(_fresh(spec), sc), traj)


def test_trials_that_share_a_walk_are_queued_together():
    spec, other = SPECS["mpc"], SPECS["stand"]
    late = _push("+x", 100.0, start_s=0.4)
    jobs = [(spec, _push("+x", 100.0), "a"), (spec, late, "b"), (other, _push("+x", 100.0), "c"),
            (spec, _push("-y", 50.0), "d"), (spec, ex.walk_scenario(0, duration_s=0.2), "e"),
            (spec, _push("-x", 70.0, start_s=0.4), "f")]
    order = [key for _, _, key in ex.trials._by_shared_walk(jobs)]
    assert order == ["a", "d", "b", "f", "c", "e"]
