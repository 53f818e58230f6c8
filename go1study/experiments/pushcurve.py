"""The largest push as a survival curve: every trial of a force grid over evaluation seeds, cached.

:func:`max_push_curve` runs a :func:`go1study.survival.curve_design` (one row per controller,
policy seed, direction, force and seed), classifies each trial as survived, fell or skidded
(:func:`go1study.survival.classify_trial`) and returns the ``max_push_curve`` table that
:func:`go1study.survival.survival_curves` fits.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
import pandas as pd

from go1study import survival
from go1study._validate import check_positive
from go1study.experiments import trials
from go1study.experiments.scenarios import push_scenario
from go1study.experiments.specs import ControllerSpec


def _spec_for(controllers: Mapping, controller: str, policy_seed) -> ControllerSpec:
    key = controller if policy_seed is None or (isinstance(policy_seed, float) and np.isnan(policy_seed)) \
        else (controller, int(policy_seed))
    if key not in controllers:
        raise ValueError(f"the design asks for {key!r} but controllers holds {list(controllers)}; give each "
                         "controller label, or (label, policy_seed) for trained policies, its ControllerSpec")
    return controllers[key]


def max_push_curve(controllers: Mapping, design: pd.DataFrame, *, duration_push_s: float = 0.2,
                   earliest_s: float = 4.0, spread_s: float = 2.0, after_push_s: float = 3.0,
                   rule: survival.SurvivalRule = survival.SurvivalRule(), progress: bool = True) -> pd.DataFrame:
    """Run every trial of ``design`` (cached) and classify it.

    Args:
        controllers: the spec of each design ``controller``; keyed by label, or by
            ``(label, policy_seed)`` for rows with a policy seed (each trained policy).
        design: :func:`go1study.survival.curve_design`.
        duration_push_s, earliest_s, spread_s: the push (as in :func:`push_scenario`).
        after_push_s: simulated time kept after the push; at least ``rule.within_s``.
        rule: when a trial counts as survived.
        progress: a tqdm bar over trials.

    Returns:
        The design's columns, then :func:`trials.trial_row`'s (``seed`` kept), ``push_start_s`` and
        :func:`go1study.survival.classify_push`'s outcome columns.
    """
    check_positive("after_push_s", after_push_s)
    if after_push_s < rule.within_s:
        raise ValueError(f"after_push_s={after_push_s} is shorter than rule.within_s={rule.within_s}: the trial "
                         "would end before a survival can be judged")
    missing = [c for c in survival.DESIGN_COLUMNS if c not in design.columns]
    if missing:
        raise ValueError(f"design lacks columns {missing}; build it with survival.curve_design(...)")
    rows = design.to_dict("records")
    it = trials.progress_bar(rows, desc="push-curve trials", unit="trial") if progress else rows
    out = []
    for r in it:
        spec = _spec_for(controllers, r["controller"], r["policy_seed"])
        sc = push_scenario(int(r["seed"]), r["direction"], force_n=float(r["force_n"]),
                           duration_push_s=duration_push_s, duration_s=0.0, earliest_s=earliest_s,
                           spread_s=spread_s, after_push_s=after_push_s)
        traj = trials.run_cached(spec, sc)
        outcome = survival.classify_trial(traj, rule)
        outcome.pop("force_n")
        base = trials.trial_row(spec, sc, traj)
        base.pop("controller")
        out.append({**r, **base, "push_start_s": sc.pushes[0].start_s, **outcome})
    return pd.DataFrame(out)
