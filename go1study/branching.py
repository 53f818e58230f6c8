"""Push trials that share their walk up to the push: the walk is simulated once, then branched.

Trials of one controller that differ only in their pushes, all of which start at the same moment
(a force grid on one seed, a bisection's probes, the directions of one seed), are the same
simulation up to that moment. :func:`run` keeps a copy of the closed loop at that moment (per
process, the last :data:`MEMO_SIZE`) and continues a fresh copy of it for every trial that shares
it, instead of walking there again. The trajectory is the one :func:`go1study.runner.run` gives,
bit for bit (``tests/test_branching.py``); the trial's wall time and real-time factor count the
shared walk as if it had run again, so they describe the controller, not the saving
(``benchmarks/bench_branching.py`` measures the saving).
"""

from __future__ import annotations

import copy
import time
from collections import OrderedDict

import mujoco

from go1study.io import config_hash
from go1study.runner import ClosedLoop, Scenario, Trajectory
from go1study.runner import run as run_alone

#: Closed loops kept per process, the most recently used.
MEMO_SIZE = 4

_MEMO: OrderedDict[str, tuple[ClosedLoop, list, float]] = OrderedDict()


def branch_point(scenario: Scenario) -> int | None:
    """The physics step at which the scenario's first push starts (None: no push, or one at the start)."""
    if not scenario.pushes:
        return None
    k = min(int(round(p.start_s / scenario.model.timestep_s)) for p in scenario.pushes)
    return k if k > 0 else None


def prefix_key(share: str, scenario: Scenario) -> str | None:
    """What trials must have in common to share their walk: the controller (``share``), the
    scenario but its pushes, and the step of the first push. None where nothing can be shared."""
    k = branch_point(scenario)
    if k is None:
        return None
    rest = {name: value for name, value in scenario.to_dict().items() if name != "pushes"}
    return config_hash({"controller": share, "scenario": rest, "branch_step": k})


def _parts(loop: ClosedLoop) -> list:
    """What a copy of ``loop`` shares with it instead of copying: the MuJoCo models (never changed
    during a trial), an MPC planner's rollout thread pool and a PPO controller's network."""
    parts = [loop.model]
    ctl = loop.controller
    planner = getattr(ctl, "planner", None)
    if planner is not None:
        parts += [planner.model, planner._pool]
    network = getattr(ctl, "model", None)
    if network is not None and not isinstance(network, mujoco.MjModel):
        parts.append(network)
    return parts


def _copy(loop: ClosedLoop, shared: list, replace: list) -> ClosedLoop:
    """A deep copy of ``loop`` in which each object of ``shared`` is the same-placed one of ``replace``."""
    return copy.deepcopy(loop, {id(old): new for old, new in zip(shared, replace)})


def _live_parts(kept: ClosedLoop, controller, scenario: Scenario) -> list:
    """The parts of :func:`_parts` that a copy of ``kept`` run by ``controller`` uses: its thread pool
    and network (an MPC controller that has not planned yet is reset first, to build its planner)."""
    if getattr(controller, "planner", False) is None:
        ClosedLoop(controller, scenario)
    probe = copy.copy(kept)
    probe.controller = controller
    return _parts(probe)


def _retarget(loop: ClosedLoop, scenario: Scenario) -> None:
    """Give a copied loop this trial's scenario and pushes (the same walk, other pushes to come)."""
    loop.scenario = scenario
    loop._windows, loop._boundaries = [], []
    for p in scenario.pushes:
        loop._add_window(p)


def run(controller, scenario: Scenario, *, share: str | None = None, progress: bool = False) -> Trajectory:
    """:func:`go1study.runner.run`, sharing the walk to the first push with earlier trials of the
    same ``share`` (a string naming the controller's configuration) in this process.

    Without ``share``, for a scenario without a push, or with ``progress`` (a bar over simulated
    time), it is :func:`go1study.runner.run`.
    ``controller`` must be the controller that ``share`` names: a copy continues from the shared
    walk, using its rollout threads and network.
    """
    key = None if share is None or progress else prefix_key(share, scenario)
    if key is None:
        return run_alone(controller, scenario, progress=progress)
    entry = _MEMO.get(key)
    if entry is None:
        loop = ClosedLoop(controller, scenario)
        k = branch_point(scenario)
        while not loop.done and loop.k < k:
            loop.step()
        walked = time.perf_counter() - loop._wall0
        parts = _parts(loop)
        _MEMO[key] = (_copy(loop, parts, parts), parts, walked)
        while len(_MEMO) > MEMO_SIZE:
            _MEMO.popitem(last=False)
    else:
        _MEMO.move_to_end(key)
        kept, parts, walked = entry
        loop = _copy(kept, parts, _live_parts(kept, controller, scenario))
        _retarget(loop, scenario)
        loop._wall0 = time.perf_counter() - walked
    while not loop.done:
        loop.step()
    return loop.trajectory()


def forget() -> None:
    """Drop every kept walk (they hold copies of controllers, and MPC thread pools by reference)."""
    _MEMO.clear()
