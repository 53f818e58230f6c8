"""The randomized recipe against the study's controllers on new ground: the trials, and each
comparison put to its test (checked against scipy and by hand)."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from scipy import stats as st

from go1study import reliability
from go1study.experiments import grounds, stand


def _table():
    rows = []
    for ctl, falls, dist in (("RL", 4, 7.0), ("RL (randomized)", 1, 9.0), ("MPC", 0, 9.5)):
        for i in range(10):
            fell = i < falls
            rows.append({"controller": ctl, "condition": "uneven_20s", "seed": 100 + i, "failed": fell,
                         "distance_m": np.nan if fell else dist + 0.1 * i, "mean_vx_mps": 0.4 + 0.01 * i,
                         "vy_variance": 0.01 * (1 + i % 3)})
    return pd.DataFrame(rows)


def test_evaluate_runs_every_controller_on_every_ground_and_seed():
    table = grounds.evaluate([stand("stand")], seeds=(100, 101), cfg=reliability.ReliabilityConfig.fast(),
                             progress=False)
    assert len(table) == 4 and set(table["condition"]) == set(grounds.GROUND_CONDITIONS)
    assert table["seed"].tolist() == [100, 101, 100, 101]
    assert {"distance_m", "mean_vx_mps", "vy_variance", "failed", "trial_key"} <= set(table.columns)
    assert table["trial_key"].nunique() == 4  # each seed its own heightfield and trial


def test_summary_gives_falls_as_k_of_n_and_metrics_over_the_walks_that_stayed_up():
    s = grounds.summary(_table()).set_index("controller")
    assert s.loc["RL", "falls"] == "4 of 10" and s.loc["MPC", "falls"] == "0 of 10"
    up = 7.0 + 0.1 * np.arange(4, 10)  # the six walks of RL that stayed up
    assert s.loc["RL", "distance_m"].startswith(f"{up.mean():.3g}")


def test_comparison_is_fisher_on_falls_and_welch_on_the_walks_that_stayed_up():
    t = _table()
    comp = grounds.comparison(t, [("RL (randomized)", "RL")])
    falls = comp[comp["metric"] == "fall rate"].iloc[0]
    assert falls["test_name"] == "Fisher exact" and falls["diff"] == pytest.approx(0.1 - 0.4)
    assert falls["p_value"] == pytest.approx(st.fisher_exact([[1, 9], [4, 6]]).pvalue)
    dist = comp[comp["metric"] == "distance_m"].iloc[0]
    a = t[(t["controller"] == "RL (randomized)") & ~t["failed"]]["distance_m"]
    b = t[(t["controller"] == "RL") & ~t["failed"]]["distance_m"]
    assert (dist["n_a"], dist["n_b"]) == (9, 6)
    assert dist["p_value"] == pytest.approx(st.ttest_ind(a, b, equal_var=False).pvalue)
    assert dist["diff"] == pytest.approx(a.mean() - b.mean())
    assert grounds.comparison(t, [("RL", "nobody")]).empty


def test_gap_closed_says_better_worse_or_no_difference_shown():
    comp = grounds.comparison(_table(), [("RL (randomized)", "RL"), ("RL (randomized)", "MPC")])
    words = grounds.gap_closed(comp, randomized="RL (randomized)", baseline="RL", mpc="MPC").iloc[0]
    assert words["randomized vs baseline, distance"].startswith("better")  # 9.x m against 7.x m
    assert words["randomized vs MPC, distance"].startswith("worse")  # 9.x m against 9.5+ m
    assert words["randomized vs baseline, falls"].startswith("no difference shown")  # 1 of 10 vs 4 of 10
