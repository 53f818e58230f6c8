"""The trials of the survival curves: force grids and the design table, and whether a table covers them."""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
import pandas as pd

from go1study import seeds
from go1study._validate import check_int, check_positive, check_real
from go1study.survival.outcomes import valid_trials

#: The columns of a ``max_push_curve`` table that identify a trial.
DESIGN_COLUMNS = ("controller", "policy_seed", "direction", "force_n", "seed")
#: The fewest distinct forces per controller and direction.
MIN_FORCES = 5


def force_grid(lo_n: float, hi_n: float, n: int = 7, *, step_n: float = 10.0) -> tuple[float, ...]:
    """``n`` evenly spaced forces from ``lo_n`` to ``hi_n`` (N), rounded to ``step_n``; at least :data:`MIN_FORCES`."""
    lo_n = check_real("lo_n", lo_n, min_value=0.0)
    hi_n = check_real("hi_n", hi_n, min_value=lo_n, strict_min=True)
    check_int("n", n, min_value=MIN_FORCES)
    step_n = check_positive("step_n", step_n)
    forces = tuple(dict.fromkeys(float(step_n * round(f / step_n)) for f in np.linspace(lo_n, hi_n, n)))
    if len(forces) < MIN_FORCES:
        raise ValueError(f"the grid {lo_n:g}-{hi_n:g} N rounded to {step_n:g} N has only {len(forces)} distinct "
                         f"forces; need {MIN_FORCES}: widen it or use a smaller step_n")
    return forces


def grid_around(estimate_n: float, n: int = 7, *, low: float = 0.5, high: float = 1.6,
                step_n: float = 10.0) -> tuple[float, ...]:
    """A :func:`force_grid` from ``low`` to ``high`` times a prior estimate of the largest push (N)."""
    check_positive("estimate_n", estimate_n)
    check_real("low", low, min_value=0.0)
    check_real("high", high, min_value=low, strict_min=True)
    return force_grid(low * estimate_n, high * estimate_n, n, step_n=step_n)


def curve_design(grids: Mapping[tuple[str, str], Sequence[float]], seeds_: Sequence[int],
                 policy_seeds: Mapping[str, Sequence[int]] | None = None) -> pd.DataFrame:
    """Every trial of the curves: one row per controller, policy seed, direction, force and seed.

    Args:
        grids: ``(controller, direction) -> forces (N)``, each with at least :data:`MIN_FORCES`
            distinct forces.
        seeds_: evaluation seeds (checked with :func:`go1study.seeds.check_evaluation_seeds`).
        policy_seeds: ``controller -> training seeds`` of the controllers that have several
            trained policies (the RL); the others get ``policy_seed`` NaN.

    Returns:
        Columns :data:`DESIGN_COLUMNS`, sorted.
    """
    seeds.check_evaluation_seeds(list(seeds_), name="curve_design seeds_")
    if not seeds_:
        raise ValueError("seeds_ must hold at least one evaluation seed")
    policy_seeds = dict(policy_seeds or {})
    rows = []
    for (ctrl, direction), forces in grids.items():
        distinct = sorted({float(check_real(f"grids[{ctrl!r}, {direction!r}][]", f, min_value=0.0)) for f in forces})
        if len(distinct) < MIN_FORCES:
            raise ValueError(f"grids[{ctrl!r}, {direction!r}] has {len(distinct)} distinct forces {distinct}; "
                             f"a curve needs at least {MIN_FORCES}")
        for ps in policy_seeds.get(ctrl, [np.nan]):
            rows += [{"controller": ctrl, "policy_seed": ps, "direction": direction, "force_n": f, "seed": int(s)}
                     for f in distinct for s in seeds_]
    return pd.DataFrame(rows, columns=list(DESIGN_COLUMNS))


def coverage(trials: pd.DataFrame, *, min_forces: int = MIN_FORCES, min_seeds: int = 10) -> pd.DataFrame:
    """Per controller and direction: distinct forces, seeds, policy seeds and trials, and whether
    the curve has at least ``min_forces`` forces and ``min_seeds`` seeds (``ok``)."""
    check_int("min_forces", min_forces, min_value=2)
    check_int("min_seeds", min_seeds, min_value=1)
    g = valid_trials(trials).groupby(["controller", "direction"], sort=False)
    out = pd.DataFrame({"n_forces": g["force_n"].nunique(), "n_seeds": g["seed"].nunique(),
                        "n_policy_seeds": g["policy_seed"].nunique() if "policy_seed" in trials else 0,
                        "n_trials": g.size()}).reset_index()
    out["ok"] = (out["n_forces"] >= min_forces) & (out["n_seeds"] >= min_seeds)
    return out
