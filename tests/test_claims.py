"""The claims table from small synthetic results tables: tests, Holm, verdicts, wording and sensitivity."""

from __future__ import annotations

import math
import re

import matplotlib
import numpy as np
import pandas as pd
import pytest

from go1study import stats, survival
from go1study.experiments import claims as cl
from go1study.experiments import summaries

matplotlib.use("Agg")

SEEDS = list(range(100, 110))
POLICIES = (0, 1, 2)


def _rows(controller, values: dict, *, rng, n=10, **const):
    """``n`` trials per policy (three for RL, one for MPC); each column drawn as ``(mean, sd)`` or fixed."""
    out = []
    for ps in (POLICIES if controller == "RL" else (np.nan,)):
        for seed in SEEDS[:n]:
            row = {"controller": controller, "policy_seed": ps, "seed": seed, "failed": False, **const}
            for col, v in values.items():
                row[col] = rng.normal(*v) if isinstance(v, tuple) else v
            out.append(row)
    return out


def _push(rng, direction, rl, mpc):
    rows = _rows("RL", rl, rng=rng, direction=direction, failed_after_push=False)
    rows += _rows("MPC", mpc, rng=rng, direction=direction, failed_after_push=False)
    return rows


def _tables(rng=None) -> dict:
    rng = rng or np.random.default_rng(0)
    walk = pd.DataFrame(_rows("RL", {"vy_variance": (2e-4, 2e-5)}, rng=rng, scene="flat")
                        + _rows("MPC", {"vy_variance": (1.3e-2, 2e-3)}, rng=rng, scene="flat"))
    settle = lambda m: (m, 0.05)  # noqa: E731
    px = (_push(rng, "+x", {"position_deviation_m": (0.35, 0.03), "settling_time_s": settle(0.6)},
                {"position_deviation_m": (0.50, 0.05), "settling_time_s": settle(0.9)})
          + _push(rng, "-x", {"position_deviation_m": (0.30, 0.05), "settling_time_s": settle(0.7)},
                  {"position_deviation_m": (0.30, 0.05), "settling_time_s": settle(0.7)}))
    push_x = pd.DataFrame(px)
    # One MPC trial fell after the +x push: a huge deviation that must not enter the response means.
    fell = (push_x["controller"] == "MPC") & (push_x["direction"] == "+x") & (push_x["seed"] == 100)
    push_x.loc[fell, ["failed", "failed_after_push", "position_deviation_m", "settling_time_s"]] = \
        [True, True, 5.0, math.inf]
    py = (_push(rng, "-y", {"velocity_overshoot_mps": (0.30, 0.02), "settling_time_s": settle(0.5)},
                {"velocity_overshoot_mps": (0.20, 0.02), "settling_time_s": settle(0.8)})
          + _push(rng, "+y", {"velocity_overshoot_mps": (0.30, 0.02), "settling_time_s": settle(0.5)},
                  {"velocity_overshoot_mps": (0.20, 0.02), "settling_time_s": settle(0.8)}))
    push_y = pd.DataFrame(py)
    for t in (push_x, push_y):
        t["settling_window_s"] = 2.0
        for b in summaries.SETTLING_BANDS_MPS:
            t[summaries.settling_band_column("settling_time_s", b)] = t["settling_time_s"]
    # With the narrowest band no RL trial settles along -y: that verdict must change.
    tight = summaries.settling_band_column("settling_time_s", 0.05)
    push_y.loc[(push_y["controller"] == "RL") & (push_y["direction"] == "-y"), tight] = math.inf
    cot = pd.DataFrame(_rows("RL", {"cot_paper": (3.5, 0.2)}, rng=rng) + _rows("MPC", {"cot_paper": (2.0, 0.2)},
                                                                             rng=rng))
    usage = pd.DataFrame(
        _rows("RL", {"motion_std_abduction_rad": (0.04, 0.005), "motion_std_hip_rad": (0.157, 0.005),
                     "motion_std_knee_rad": (0.130, 0.005), "knee_motion_share": (0.40, 0.01),
                     "knee_torque_share": (0.41, 0.01), "rms_torque_abduction_nm": (6.2, 0.1),
                     "rms_torque_hip_nm": (4.9, 0.1), "rms_torque_knee_nm": (7.6, 0.1)}, rng=rng, condition="walk")
        + _rows("MPC", {"motion_std_abduction_rad": (0.06, 0.005), "motion_std_hip_rad": (0.12, 0.005),
                        "motion_std_knee_rad": (0.11, 0.005), "knee_motion_share": (0.38, 0.01),
                        "knee_torque_share": (0.36, 0.01), "rms_torque_abduction_nm": (6.0, 0.1),
                        "rms_torque_hip_nm": (5.5, 0.1), "rms_torque_knee_nm": (6.5, 0.1)}, rng=rng,
                condition="walk"))
    curve = []
    for ctrl, f50 in (("RL", 380.0), ("MPC", 220.0)):
        for ps in (POLICIES if ctrl == "RL" else (np.nan,)):
            for seed in SEEDS:
                for f in survival.force_grid(100, 500, 9):
                    ok = rng.random() < 1 / (1 + math.exp((f - f50) / 25))
                    curve.append({"controller": ctrl, "policy_seed": ps, "direction": "+x", "force_n": f,
                                  "seed": seed, "survived": ok, "fell": not ok, "skidded": False})
    return {"standardized_task": walk, "push_x": push_x, "push_y": push_y, "cost_of_transport": cot,
            "joint_usage": usage, "max_push_curve": pd.DataFrame(curve)}


@pytest.fixture(scope="module")
def table():
    return cl.claims_table(_tables(), curve_resamples=199).set_index("claim")


def test_columns_verdict_words_and_holm(table):
    assert list(table.reset_index().columns) == list(cl.COLUMNS)
    assert list(table.index) == [c.id for c in cl.CLAIMS]
    assert set(table["verdict"]) <= set(cl.VERDICTS)
    p = table[np.isfinite(table["p_value"].astype(float)) & (table["expected"] != "none")]
    assert (p["p_holm"] >= p["p_value"] - 1e-15).all() and len(p) >= 10
    assert np.allclose(p["p_holm"], stats.holm(p["p_value"].astype(float)))
    falls = table[table["expected"] == "none"]
    assert falls["p_value"].notna().all() and falls["p_holm"].isna().all()  # counts: outside Holm's family


def test_a_clear_difference_in_the_papers_direction_agrees(table):
    row = table.loc["1"]
    assert row["verdict"] == "agrees" and row["test_name"] == "Mann-Whitney U"
    assert row["n_rl"] == 30 and row["n_mpc"] == 10 and row["diff_ci_high"] < 0
    assert "policy 0:" in row["rl_by_policy"] and "policy 2:" in row["rl_by_policy"]
    assert " [" in row["ours_rl"] and "±" not in row["ours_rl"]


def test_a_clear_difference_against_the_paper_disagrees(table):
    row = table.loc["6"]  # RL's cost of transport is the larger here; the paper says the smaller
    assert row["verdict"] == "disagrees" and row["diff"] > 0 and row["diff_ci_low"] > 0
    assert "opposite of the paper" in row["why"] and "outside the interval" in row["why"]
    assert "50 Hz" in row["differs_from_paper"] and "12.74" in row["differs_from_paper"]


def test_no_difference_is_inconclusive(table):
    row = table.loc["3a"]  # equal deviations along -x
    assert row["verdict"] == "inconclusive" and row["p_holm"] > 0.05 and "not shown either way" in row["why"]


def test_falls_are_counts_and_leave_the_response_means(table):
    assert table.loc["2c", "ours_mpc"] == "1 of 10 fell" and table.loc["2c", "ours_rl"] == "0 of 30 fell"
    assert table.loc["2c", "verdict"] == "disagrees" and table.loc["2c", "test_name"] == "Fisher exact"
    assert table.loc["3c", "verdict"] == "agrees"
    assert table.loc["2a", "n_mpc"] == 9  # the fallen trial is not among the deviations
    assert float(table.loc["2a", "ours_mpc"].split()[0]) < 1.0


def test_settling_times_are_censored_and_tested_by_log_rank(table):
    row = table.loc["2b"]
    assert row["test_name"] == "log-rank" and row["verdict"] == "agrees"
    assert "Kaplan-Meier" in row["notes"]


def test_both_readings_of_the_y_wording(table):
    # MPC's vy deviation is smaller: the 'smaller deviation' reading agrees, the 'larger overshoot' one disagrees.
    assert table.loc["4b-i", "verdict"] == "agrees" and table.loc["4b-ii", "verdict"] == "disagrees"
    assert "smaller deviation" in table.loc["4b-i", "paper_says"]
    assert "larger overshoot" in table.loc["4b-ii", "paper_says"]
    assert table.loc["4e-i", "diff"] == pytest.approx(table.loc["4e-ii", "diff"])


def test_joint_motion_claim_says_what_the_data_says(table):
    row = table.loc["10b"]  # RL's hip flexion moves more than its knee
    assert row["verdict"] == "disagrees" and row["test_name"] == "paired t" and pd.isna(row["n_mpc"])
    assert re.search(r"RL's joints by motion: hip flexion 0\.15\d* > knee 0\.1[23]\d* > abduction", row["why"])
    assert row["compared"] == "RL: knee − hip flexion"
    assert table.loc["10a", "verdict"] == "agrees" and "knee" in table.loc["10a", "notes"]


def test_survival_curve_claims(table):
    row = table.loc["5a"]
    assert row["verdict"] == "agrees" and row["test_name"].startswith("cluster bootstrap")
    assert row["n_rl"] == 30 and row["n_mpc"] == 10 and 100 < row["diff"] < 220
    assert row["ours_rl"].endswith(" N") and "paper's procedure" in row["notes"]
    assert row["diff_ci_low"] < row["diff"] < row["diff_ci_high"]


def test_missing_tables_are_inconclusive_and_say_which_notebook(table):
    for claim in ("7a", "9"):
        row = table.loc[claim]
        assert row["verdict"] == "inconclusive" and "makes it" in row["why"] and pd.isna(row["p_value"])


def test_settling_sensitivity_shows_the_verdict_that_changes():
    sens = cl.settling_sensitivity(_tables(), curve_resamples=99).set_index("claim")
    assert set(sens.index) == {c.id for c in cl.CLAIMS if c.band_dependent}
    assert sens.loc["4a", "verdict@0.1"] == "agrees" and sens.loc["4a", "verdict@0.05"] != "agrees"
    assert sens.loc["4a", "changes"] and not sens.loc["2b", "changes"]


def test_claims_reject_bad_definitions():
    with pytest.raises(ValueError, match="Claim.test"):
        cl.Claim("x", "e", "m", "t", "c", test="ttest")
    with pytest.raises(ValueError, match="expected='none'"):
        cl.Claim("x", "e", "m", "t", "c", expected="none")
    with pytest.raises(ValueError, match="minus="):
        cl.Claim("x", "e", "m", "t", "c", test="paired")
    with pytest.raises(ValueError, match="differs"):
        cl.Claim("x", "e", "m", "t", "c", differs=("colour",))


def test_every_paper_claim_has_a_row_and_a_test():
    ids = {c.id for c in cl.CLAIMS}
    assert all(c.table in cl.RESULT_TABLES for c in cl.CLAIMS)
    assert {"1", "2a", "2b", "3a", "3b", "4a", "5a", "5d", "6", "7a", "7b", "8a", "8b", "9", "10a", "10b"} <= ids
    mp = cl.PAPER["max_push_n"]
    for c in cl.CLAIMS:
        assert c.paper_says or c.expected == "none", c.id
        if c.id.startswith("5"):
            d = dict(c.where)["direction"]
            assert c.expected == (">" if mp["RL"][d] > mp["MPC"][d] else "<")


def test_forest_plot_draws_every_claim_with_a_difference(table):
    fig = cl.forest_plot(table.reset_index())
    ax = fig.axes[0]
    shown = [t.get_text().split(":")[0] for t in ax.get_yticklabels()]
    assert "6" in shown and "2c" in shown and "7a" not in shown
    assert "%" in ax.get_xlabel() and ax.get_title()
    matplotlib.pyplot.close(fig)


def test_single_controller_claims_and_recovery_counts():
    rng = np.random.default_rng(5)
    terrain = pd.DataFrame(
        _rows("RL", {"distance_m": (9.9, 0.1), "mean_vx_mps": (0.5, 0.01), "vy_variance": (2e-4, 2e-5)}, rng=rng,
              scene="flat")
        + _rows("RL", {"distance_m": (6.0, 0.5), "mean_vx_mps": (0.3, 0.03), "vy_variance": (1e-3, 2e-4)}, rng=rng,
                scene="slippery")
        + _rows("RL", {"distance_m": (6.1, 0.5), "mean_vx_mps": (0.31, 0.03), "vy_variance": (3e-3, 5e-4)},
                rng=rng, scene="uneven"))
    recovery = pd.DataFrame(_rows("RL", {"resumed_walking": False}, rng=rng, n=4, fell=True)
                            + _rows("MPC", {"resumed_walking": True}, rng=rng, fell=True))
    recovery.loc[recovery.index[-2:], "resumed_walking"] = False  # MPC: 8 of 10 walk again
    table = cl.claims_table({"terrain": terrain, "failure_recovery": recovery}).set_index("claim")
    row = table.loc["7a"]
    assert row["verdict"] == "agrees" and row["compared"] == "RL slippery − RL flat"
    assert row["n_rl"] == 60 and pd.isna(row["n_mpc"]) and row["ours_mpc"] == "not tested by the paper"
    assert row["ours_rl"].startswith("RL slippery: ") and "; RL flat: " in row["ours_rl"]
    assert table.loc["7b", "test_name"] == "one-sample t" and table.loc["7b", "verdict"] == "agrees"
    assert table.loc["8a", "verdict"] == "inconclusive"  # uneven about as far as slippery
    assert table.loc["8b", "test_name"] == "Mann-Whitney U" and table.loc["8b", "verdict"] == "agrees"
    nine = table.loc["9"]
    assert nine["ours_rl"] == "0 of 12 walked again" and nine["ours_mpc"] == "8 of 10 walked again"
    assert nine["verdict"] == "agrees" and nine["diff"] == pytest.approx(-0.8)
    assert table.loc["1", "verdict"] == "inconclusive"  # no standardized_task table


def test_bar_problems_name_each_shortfall(table):
    problems = cl.bar_problems(table.reset_index())
    short = dict(zip(problems["claim"], problems["problem"]))
    assert "1" not in short and "3a" not in short and "10b" not in short  # enough trials, a p-value
    assert short["2a"] == "n_mpc = 9 < 10"  # the MPC trial that fell leaves 9 responses
    assert {"7a", "9"} <= set(short)  # tables not made: no trials
    assert "3a" in set(cl.bar_problems(table.reset_index().assign(n_rl=9))["claim"])
    assert list(cl.bar_problems(pd.DataFrame({"claim": ["1"]}))["problem"])[0].startswith("missing column")
