"""The largest push as a survival curve: every trial of a force grid over evaluation seeds, cached.

:func:`max_push_curve` runs a :func:`go1study.survival.curve_design` (one row per controller,
policy seed, direction, force and seed), classifies each trial as survived, fell or skidded
(:func:`go1study.survival.classify_trial`) and returns the ``max_push_curve`` table that
:func:`go1study.survival.survival_curves` fits.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from go1study import executor as executorlib
from go1study import seeds as seedlib
from go1study import survival
from go1study._validate import check_int, check_positive, check_real
from go1study.experiments import trials
from go1study.experiments.claims import PAPER
from go1study.experiments.configs import PushTrialConfig, _check_directions, _Presets
from go1study.experiments.scenarios import push_scenario
from go1study.experiments.specs import ControllerSpec
from go1study.runner import PUSH_DIRECTIONS

_PAPER_MAX = tuple((c, d, f) for c, by_dir in PAPER["max_push_n"].items() for d, f in by_dir.items())


@dataclass(frozen=True)
class PushCurveConfig(_Presets):
    """The survival curves of the largest push: a force grid per controller and direction, over seeds."""

    seeds: tuple[int, ...] = seedlib.evaluation_seeds(seedlib.N_EVALUATION_SEEDS)
    """Evaluation seeds; each gives a push time, the same for every force and controller."""
    directions: tuple[str, ...] = tuple(PUSH_DIRECTIONS)
    """Push directions (world frame)."""
    prior_n: tuple[tuple[str, str, float], ...] = _PAPER_MAX
    """``(controller, direction, force N)``: where each grid is centred (default: the paper's limits)."""
    n_forces: int = 7
    """Forces per grid (at least 5)."""
    low: float = 0.3
    """The grid's smallest force, as a fraction of the prior."""
    high: float = 2.0
    """The grid's largest force, as a multiple of the prior."""
    step_n: float = 10.0
    """Forces are rounded to this (N)."""
    push: PushTrialConfig = field(default_factory=PushTrialConfig)
    """Push timing (its ``force_n`` is what the grid varies)."""
    rule: survival.SurvivalRule = field(default_factory=survival.SurvivalRule)
    """When a trial counts as survived (vx back within 0.2 m/s of the command within 2.5 s)."""

    _FAST = {"seeds": seedlib.evaluation_seeds(1), "directions": ("+x", "-y"), "n_forces": survival.MIN_FORCES,
             "push": PushTrialConfig.fast(), "rule": survival.SurvivalRule(within_s=0.6)}

    def __post_init__(self):
        seedlib.check_evaluation_seeds(self.seeds, name="PushCurveConfig.seeds")
        object.__setattr__(self, "seeds", tuple(int(s) for s in self.seeds))
        object.__setattr__(self, "directions", _check_directions("PushCurveConfig.directions", self.directions))
        check_int("PushCurveConfig.n_forces", self.n_forces, min_value=survival.MIN_FORCES)
        check_real("PushCurveConfig.low", self.low, min_value=0.0)
        check_real("PushCurveConfig.high", self.high, min_value=self.low, strict_min=True)
        check_positive("PushCurveConfig.step_n", self.step_n)
        if self.push.after_push_s < self.rule.within_s:
            raise ValueError(f"PushCurveConfig.push.after_push_s={self.push.after_push_s} is shorter than "
                             f"rule.within_s={self.rule.within_s}: a survival could not be judged")

    def grids(self, controllers) -> dict[tuple[str, str], tuple[float, ...]]:
        """``(controller, direction) -> forces`` for the given controller labels."""
        prior = {(c, d): f for c, d, f in self.prior_n}
        missing = [(c, d) for c in controllers for d in self.directions if (c, d) not in prior]
        if missing:
            raise ValueError(f"PushCurveConfig.prior_n has no force for {missing}")
        return {(c, d): survival.grid_around(prior[c, d], self.n_forces, low=self.low, high=self.high,
                                             step_n=self.step_n) for c in controllers for d in self.directions}

    def design(self, controllers, policy_seeds: Mapping[str, tuple[int, ...]] | None = None) -> pd.DataFrame:
        """:func:`go1study.survival.curve_design` of these grids over these seeds."""
        return survival.curve_design(self.grids(controllers), self.seeds, policy_seeds)


def _spec_for(controllers: Mapping, controller: str, policy_seed) -> ControllerSpec:
    key = controller if policy_seed is None or (isinstance(policy_seed, float) and np.isnan(policy_seed)) \
        else (controller, int(policy_seed))
    if key not in controllers:
        raise ValueError(f"the design asks for {key!r} but controllers holds {list(controllers)}; give each "
                         "controller label, or (label, policy_seed) for trained policies, its ControllerSpec")
    return controllers[key]


def max_push_curve(controllers: Mapping, config: PushCurveConfig | None = None, *,
                   design: pd.DataFrame | None = None, progress: bool = True,
                   executor: str | executorlib.ExecutorConfig | None = None) -> pd.DataFrame:
    """Run every trial of the design (cached) and classify it: the ``max_push_curve`` table.

    Args:
        controllers: the spec of each design ``controller``; keyed by label, or by
            ``(label, policy_seed)`` for each trained policy of a controller that has several.
        config: the grids, seeds, push and survival rule (default :meth:`PushCurveConfig.study`).
        design: the trials (default ``config.design(...)`` for the controllers' labels and policy seeds).
        progress: a tqdm bar over trials.
        executor: where the trials run (see :mod:`go1study.executor`).

    Returns:
        The design's columns, then :func:`trials.trial_row`'s, ``push_start_s`` and
        :func:`go1study.survival.classify_push`'s outcome columns, one row per trial.
    """
    config = PushCurveConfig.study() if config is None else config
    if design is None:
        labels = list(dict.fromkeys(k[0] if isinstance(k, tuple) else k for k in controllers))
        policy = {}
        for k in controllers:
            if isinstance(k, tuple):
                policy.setdefault(k[0], []).append(k[1])
        design = config.design(labels, policy)
    missing = [c for c in survival.DESIGN_COLUMNS if c not in design.columns]
    if missing:
        raise ValueError(f"design lacks columns {missing}; build it with survival.curve_design(...)")
    rows = design.to_dict("records")
    p = config.push
    pairs = [(_spec_for(controllers, r["controller"], r["policy_seed"]),
              push_scenario(int(r["seed"]), r["direction"], force_n=float(r["force_n"]),
                            duration_push_s=p.duration_push_s, duration_s=0.0, earliest_s=p.earliest_s,
                            spread_s=p.spread_s, after_push_s=p.after_push_s)) for r in rows]
    trajectories = trials.run_many(pairs, executor=executor, progress=progress, desc="push-curve trials")
    out = []
    for r, (spec, sc), traj in zip(rows, pairs, trajectories):
        outcome = survival.classify_trial(traj, config.rule)
        outcome.pop("force_n")
        base = trials.trial_row(spec, sc, traj)
        base.pop("controller")
        out.append({**r, **base, "push_start_s": sc.pushes[0].start_s, **outcome})
    return pd.DataFrame(out)
