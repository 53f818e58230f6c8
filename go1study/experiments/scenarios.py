"""The study's scenarios: the standardized walk and the paper's push trial, and a trial's push."""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence

import numpy as np

from go1study import model as go1
from go1study._validate import check_choice, check_int, check_positive, check_real
from go1study.experiments.configs import PushTrialConfig, WalkStudyConfig
from go1study.runner import PUSH_DIRECTIONS, Push, Scenario, Trajectory, push_along

#: The defaults of the functions below: one source, the configs' own defaults.
_PUSH, _WALK = PushTrialConfig(), WalkStudyConfig()

def push_time(seed: int, *, earliest_s: float = _PUSH.earliest_s, spread_s: float = _PUSH.spread_s) -> float:
    """The seed-dependent push start (s): random, but the same for every controller given the seed.

    Uniform in ``[earliest_s, earliest_s + spread_s]``, rounded to 0.01 s (the physics step).
    """
    check_int("seed", seed, min_value=0)
    check_real("earliest_s", earliest_s, min_value=0.0)
    check_real("spread_s", spread_s, min_value=0.0)
    rng = np.random.default_rng(10_000 + seed)
    # Rounded to the 0.01 s physics step so that push windows line up with steps.
    return float(np.round(earliest_s + spread_s * rng.random(), 2))


#: The study logs every physics step (s). With the runner's default 0.02 s, every log row of the PPO
#: policy falls on a control instant (its targets change every 0.02 s), where the torque has just
#: jumped toward the new target: power and torque statistics sampled there alone are far from their
#: averages over the hold (the positive power of a walk came out about 5x too small).
STUDY_LOG_DT_S = 0.01


def walk_scenario(seed: int, *, duration_s: float = _WALK.duration_s, scene: go1.SceneConfig | str = "flat",
                  command_vx_mps: float = _WALK.command_vx_mps, pushes=(), log_dt_s: float = STUDY_LOG_DT_S) -> Scenario:
    """The standardized task: walk along +x at ``command_vx_mps`` for ``duration_s`` seconds.

    Logged every ``log_dt_s`` (default :data:`STUDY_LOG_DT_S`, every physics step).
    """
    return Scenario(scene=scene if isinstance(scene, go1.SceneConfig) else go1.scene(scene), duration_s=duration_s,
                    command_vx_mps=command_vx_mps, seed=seed, pushes=tuple(pushes), log_dt_s=log_dt_s)


def push_scenario(seed: int, direction: str, *, force_n: float = _PUSH.force_n,
                  duration_push_s: float = _PUSH.duration_push_s, duration_s: float = 10.0,
                  earliest_s: float = _PUSH.earliest_s, spread_s: float = _PUSH.spread_s,
                  after_push_s: float = _PUSH.after_push_s, scene: go1.SceneConfig | str = "flat",
                  log_dt_s: float = STUDY_LOG_DT_S) -> Scenario:
    """The paper's push trial: walk, then one push along ``direction`` at the seed's push time.

    Args:
        seed: the trial's seed; it also picks the push time (:func:`push_time`).
        direction: ``+x``, ``-x``, ``+y`` or ``-y`` (world frame).
        force_n: push magnitude (N); the paper's recovery tests use 150 N.
        duration_push_s: how long the push lasts (s); the paper uses 0.2 s.
        duration_s: the shortest trial length (s); the trial is lengthened to watch
            ``after_push_s`` seconds after the push ends.
        earliest_s, spread_s: the push starts uniformly in ``[earliest_s, earliest_s + spread_s]``.
        after_push_s: simulated time kept after the push ends (s).
        scene: the ground.
        log_dt_s: logging period (s), default :data:`STUDY_LOG_DT_S`.
    """
    check_choice("direction", direction, PUSH_DIRECTIONS)
    check_positive("after_push_s", after_push_s)
    start = push_time(seed, earliest_s=earliest_s, spread_s=spread_s)
    push = push_along(direction, force_n=force_n, start_s=start, duration_s=duration_push_s)
    # -0.0 + 0.0 is 0.0: a zero push is then the same trial (one cache entry) whatever its direction.
    push = dataclasses.replace(push, force_n=tuple(f + 0.0 for f in push.force_n))
    length = max(duration_s, round(start + duration_push_s + after_push_s, 6))
    return walk_scenario(seed, duration_s=length, scene=scene, pushes=(push,), log_dt_s=log_dt_s)


def trial_push(traj: Trajectory) -> Push:
    """The (first) push of a trial, rebuilt from its metadata."""
    pushes = traj.meta["scenario"]["pushes"]
    if not pushes:
        raise ValueError("the trial has no push; build it with experiments.push_scenario(...)")
    p = pushes[0]
    return Push(force_n=tuple(p["force_n"]), start_s=p["start_s"], duration_s=p["duration_s"])


def push_direction(force_n: Sequence[float]) -> str:
    """``+x``, ``-x``, ``+y`` or ``-y``: the direction of the largest horizontal force component."""
    fx, fy = float(force_n[0]), float(force_n[1])
    if fx == 0 and fy == 0:
        return "none"
    if abs(fx) >= abs(fy):
        return "+x" if fx > 0 else "-x"
    return "+y" if fy > 0 else "-y"


