"""The study's two disjoint sets of seeds: tuning seeds and evaluation seeds.

Seeds 0–99 are for tuning: choosing a PPO checkpoint, sweeping the planner,
trying a reward. Seeds 100 and up are for evaluation: every results table that
the study compares with the paper is measured on them, so that no reported
number comes from a seed that also chose the controller. A trial's seed draws
its push time and the controllers' noise (see ``experiments.push_time``).

The seed of a PPO *training* run (a table's ``policy_seed`` column) is another
axis: it names which trained policy ran, not the trial, and is not checked here.
"""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np
import pandas as pd

from go1study import fastmode
from go1study._validate import check_int

#: The first evaluation seed; every seed below it is a tuning seed.
FIRST_EVALUATION_SEED = 100
#: Seeds 0–99: tuning and checkpoint choice only.
TUNING_SEEDS = range(0, FIRST_EVALUATION_SEED)
#: The study's evaluation seeds in full mode (at least 10 per controller and condition).
N_EVALUATION_SEEDS = 10
#: Evaluation seeds of the 150 N push study, per controller and direction. Its response metrics
#: come only from the pushes a controller survived; at 10 seeds the MPC fell to 5 of the 10 +y
#: pushes, so the study walks 30 to leave at least 10 responses per side.
N_PUSH_SEEDS = 30
#: How many evaluation seeds fast mode uses (the same seeds, fewer of them).
N_EVALUATION_SEEDS_FAST = 2


def evaluation_seeds(n: int | None = None) -> tuple[int, ...]:
    """The first ``n`` evaluation seeds: ``100, 101, ...``.

    Args:
        n: how many; default :data:`N_EVALUATION_SEEDS` in full mode and
            :data:`N_EVALUATION_SEEDS_FAST` in fast mode.
    """
    n = fastmode.pick(N_EVALUATION_SEEDS, N_EVALUATION_SEEDS_FAST) if n is None else n
    check_int("n", n, min_value=1)
    return tuple(range(FIRST_EVALUATION_SEED, FIRST_EVALUATION_SEED + n))


def tuning_seeds(n: int) -> tuple[int, ...]:
    """The first ``n`` tuning seeds: ``0, 1, ...`` (at most 100)."""
    check_int("n", n, min_value=1, max_value=len(TUNING_SEEDS))
    return tuple(TUNING_SEEDS[:n])


def is_evaluation_seed(seed) -> bool:
    """Whether ``seed`` is an evaluation seed (an integer >= :data:`FIRST_EVALUATION_SEED`)."""
    try:
        value = float(seed)
    except (TypeError, ValueError):
        return False
    return bool(np.isfinite(value) and value == int(value) and value >= FIRST_EVALUATION_SEED)


def check_evaluation_seeds(table: pd.DataFrame | Iterable, *, name: str = "results table",
                           column: str = "seed"):
    """Raise ``ValueError`` unless every seed of ``table`` is an evaluation seed.

    Args:
        table: a results table (its ``column`` is checked) or an iterable of seeds.
        name: how the error names the table.
        column: the seed column of a table.

    Returns:
        ``table``, unchanged, so that the check can wrap a write.
    """
    if isinstance(table, pd.DataFrame):
        if column not in table.columns:
            raise ValueError(f"{name} has no {column!r} column to check against the evaluation seeds; "
                             f"columns: {list(table.columns)}")
        seeds = table[column].tolist()
    else:
        seeds = list(table)
    bad = sorted({s for s in seeds if not is_evaluation_seed(s)}, key=str)
    if bad:
        shown = ", ".join(str(s) for s in bad[:10]) + (", ..." if len(bad) > 10 else "")
        raise ValueError(f"{name}: {column} holds {len(bad)} non-evaluation seed(s) ({shown}); results "
                         f"tables use evaluation seeds >= {FIRST_EVALUATION_SEED} only "
                         f"(seeds.evaluation_seeds()); seeds 0-{FIRST_EVALUATION_SEED - 1} are for tuning")
    return table
