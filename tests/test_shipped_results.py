"""The shipped results tables (``data/results/``) against the bars of the study's statistics.

These read the committed tables, not a fresh run: they fail when a rerun ships tables with too
few trials, tuning seeds or a single trained policy.
"""

from __future__ import annotations

import pandas as pd
import pytest

from go1study import seeds
from go1study.experiments import claims as cl
from go1study.paths import RESULTS_DIR

#: Tables with one row per trial and a seed column, and whether their RL rows name a policy seed.
TRIAL_TABLES = {"standardized_task": True, "push_x": True, "push_y": True, "max_push_curve": True,
                "max_push": True, "max_push_probes": True, "cost_of_transport": True, "terrain": True,
                "failure_recovery": True, "joint_usage": True, "mpc_reliability": False, "rl_policies": True}


def _table(name: str) -> pd.DataFrame:
    path = RESULTS_DIR / f"{name}.csv"
    if not path.is_file():
        pytest.fail(f"{path} is missing: the full study (make study) writes it")
    return pd.read_csv(path)


@pytest.mark.parametrize("name", sorted(TRIAL_TABLES))
def test_shipped_tables_hold_evaluation_seeds_only(name):
    table = _table(name)
    seeds.check_evaluation_seeds(table, name=name)


@pytest.mark.parametrize("name", sorted(n for n, has_rl in TRIAL_TABLES.items() if has_rl))
def test_shipped_rl_rows_come_from_three_trained_policies(name):
    table = _table(name)
    rl = table[table["controller"] == "RL"] if "controller" in table.columns else table
    assert rl["policy_seed"].notna().all(), f"{name}: RL rows without a policy_seed"
    assert rl["policy_seed"].nunique() >= 3, f"{name}: policy seeds {sorted(rl['policy_seed'].unique())}"


#: Comparison tables whose last full run predates the study's recipe (rl.longfall()): notebooks 09
#: and 12 have not been rerun with its policies yet.
NOT_RERUN = {"max_push", "max_push_curve", "max_push_probes", "failure_recovery", "joint_usage"}


@pytest.mark.parametrize("name", [
    pytest.param(n, marks=pytest.mark.xfail(strict=True, reason="not rerun yet with rl.longfall()'s policies "
                                            "(notebook 09 or 12 in full mode)")) if n in NOT_RERUN else n
    for n in sorted(n for n, has_rl in TRIAL_TABLES.items() if has_rl and n != "rl_policies")])
def test_shipped_comparison_tables_ran_the_study_recipes_policies(name):
    from go1study.book import table_policies
    from go1study.experiments import roster

    ran = dict(table_policies(RESULTS_DIR))[name]
    study = sorted(roster.policy_folder(seed=s).name for s in roster.STUDY_POLICY_SEEDS)
    assert ran == study, f"{name} ran {ran}, not the study's recipe {study}: rerun its notebook in full mode"


def test_shipped_push_curve_has_five_forces_and_ten_seeds_per_side():
    curve = _table("max_push_curve")
    per = curve.groupby(["controller", "direction"]).agg(forces=("force_n", "nunique"), seeds=("seed", "nunique"))
    assert len(per) == 8, per  # two controllers × four directions
    assert (per["forces"] >= 5).all() and (per["seeds"] >= 10).all(), per


def test_shipped_claims_meet_the_bars():
    problems = cl.bar_problems(_table("claims"))
    assert problems.empty, "claims.csv falls short of the bars:\n" + problems.to_string(index=False)


def test_every_shipped_training_seed_of_the_study_recipe_meets_the_rl_bars():
    from go1study import rl as rllib
    from go1study.experiments import policies, roster

    table = _table("rl_policies")
    study = table[table["recipe"] == rllib.STUDY_RECIPE]
    assert sorted(study["policy_seed"].unique()) == sorted(roster.STUDY_POLICY_SEEDS)
    counts = study.groupby(["policy_seed", "condition"]).size()
    assert (counts.xs("flat_60s", level="condition") == 10).all(), counts
    assert study[study["condition"].str.startswith("push_")].groupby("policy_seed").size().eq(40).all(), counts
    bars = policies.bars(study)
    short = bars[~(bars["walk_bar"] & bars["push_bar"] & bars["heading_bar"])]
    assert short.empty, "the study's recipe misses the RL bars:\n" + short.to_string(index=False)
