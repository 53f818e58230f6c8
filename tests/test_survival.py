"""The largest push as a survival curve: design, trial outcomes, the logistic fit and its intervals."""

from __future__ import annotations

import math

import matplotlib
import numpy as np
import pandas as pd
import pytest
from scipy.optimize import minimize
from scipy.special import log_expit, logit

from go1study import survival as sv

matplotlib.use("Agg")

SEEDS = tuple(range(100, 110))


def test_force_grid_rounds_and_needs_five_forces():
    assert sv.force_grid(100, 400, 7) == (100.0, 150.0, 200.0, 250.0, 300.0, 350.0, 400.0)
    assert sv.grid_around(200, 5, low=0.5, high=1.5) == (100.0, 150.0, 200.0, 250.0, 300.0)
    with pytest.raises(ValueError, match="n must be >= 5"):
        sv.force_grid(100, 400, 4)
    with pytest.raises(ValueError, match="only 3 distinct"):
        sv.force_grid(100, 120, 5)


def test_curve_design_covers_every_policy_force_and_seed():
    grids = {("RL", "+x"): sv.force_grid(100, 500, 5), ("MPC", "+x"): sv.force_grid(100, 300, 5)}
    design = sv.curve_design(grids, SEEDS, policy_seeds={"RL": [0, 1, 2]})
    assert list(design.columns) == list(sv.DESIGN_COLUMNS)
    assert len(design) == 3 * 5 * 10 + 5 * 10
    rl = design[design["controller"] == "RL"]
    assert set(rl["policy_seed"]) == {0, 1, 2} and design.loc[design["controller"] == "MPC", "policy_seed"].isna().all()
    assert design.groupby(["controller", "direction"])["force_n"].nunique().min() == 5
    with pytest.raises(ValueError, match="non-evaluation seed"):
        sv.curve_design(grids, [3, 100])
    with pytest.raises(ValueError, match="at least 5"):
        sv.curve_design({("RL", "+x"): [100, 200, 300]}, SEEDS)


def _trial(vx_after, *, contact_at=None, t_end=8.0, dt=0.01):
    """A walk at 0.5 m/s pushed from 4.0 to 4.2 s; vx is ``vx_after(t)`` after the push."""
    t = np.round(np.arange(0.0, t_end + dt / 2, dt), 6)
    vx = np.where(t < 4.0, 0.5, [vx_after(x) for x in t])
    contact = np.zeros_like(t, dtype=bool)
    if contact_at is not None:
        contact[t >= contact_at] = True
    return dict(t=t, vx=vx, nonfoot_contact=contact)


def _classify(trial, **kw):
    return sv.classify_push(**trial, push_start_s=4.0, push_end_s=4.2, command_vx_mps=0.5, **kw)


def test_classify_push_outcomes():
    recovers = _trial(lambda t: 0.5 + 1.5 * math.exp(-(t - 4.0) / 0.3))
    out = _classify(recovers)
    assert (out["survived"], out["fell"], out["skidded"]) == (True, False, False)
    assert 0.0 < out["back_to_command_s"] < 2.5
    skids = _trial(lambda t: 2.0)  # on its feet, carried away at 2 m/s
    out = _classify(skids)
    assert (out["survived"], out["fell"], out["skidded"]) == (False, False, True)
    assert out["back_to_command_s"] == math.inf
    falls = _trial(lambda t: 0.5, contact_at=5.0)
    out = _classify(falls)
    assert (out["survived"], out["fell"], out["skidded"]) == (False, True, False) and out["fall_time_s"] == 5.0
    slow = _trial(lambda t: 0.5 + 1.5 * math.exp(-(t - 4.0) / 1.4))  # back about 2.7 s after the push end
    assert _classify(slow)["skidded"] and _classify(slow, rule=sv.SurvivalRule(within_s=3.5))["survived"]


def test_classify_push_edge_cases():
    before = _classify(_trial(lambda t: 0.5, contact_at=2.0))
    assert before["failed_before_push"] and not any(before[k] for k in sv.OUTCOME_COLUMNS)
    with pytest.raises(ValueError, match="run it longer"):
        _classify(_trial(lambda t: 0.5, t_end=6.0))
    with pytest.raises(ValueError, match="SurvivalRule.band_mps"):
        sv.SurvivalRule(band_mps=0.0)


def test_classify_trial_reads_the_push_from_the_metadata():
    class Traj:
        frame = pd.DataFrame(_trial(lambda t: 0.5))
        meta = {"scenario": {"command_vx_mps": 0.5,
                             "pushes": [{"force_n": [0.0, -300.0, 0.0], "start_s": 4.0, "duration_s": 0.2}]}}

    out = sv.classify_trial(Traj())
    assert out["force_n"] == 300.0 and out["survived"]


def test_a_trial_whose_simulation_diverged_fell_where_the_runner_stopped_it():
    meta = {"scenario": {"command_vx_mps": 0.5,
                         "pushes": [{"force_n": [-1900.0, 0.0, 0.0], "start_s": 4.0, "duration_s": 0.2}]},
            "failure_reason": "diverged: bad qacc", "failure_time_s": 4.6}

    class Cut:  # ended 1 s after the push, well before push end + within_s: classify_push would refuse it
        frame = pd.DataFrame(_trial(lambda t: 0.5, t_end=5.2))

    Cut.meta = meta
    out = sv.classify_trial(Cut())
    assert out["fell"] and not out["survived"] and not out["skidded"] and out["fall_time_s"] == 4.6
    Cut.meta = {**meta, "failure_time_s": 3.0}  # diverged before the push: no outcome
    early = sv.classify_trial(Cut())
    assert early["failed_before_push"] and not any(early[k] for k in sv.OUTCOME_COLUMNS)
    Cut.meta = {**meta, "failure_reason": "non-foot ground contact: trunk"}  # not diverged: still refused
    with pytest.raises(ValueError, match="run it longer"):
        sv.classify_trial(Cut())


def test_firth_fit_of_two_forces_is_the_half_count_correction():
    # Two forces make the model saturated, where Firth's fit adds 1/2 to every cell: 3 of 4 -> 3.5/5, 1 of 4 -> 1.5/5.
    force = [100.0] * 4 + [200.0] * 4
    fit = sv.fit_logistic(force, [1, 1, 1, 0, 1, 0, 0, 0])
    assert fit.probability([100.0, 200.0]) == pytest.approx([0.7, 0.3], abs=1e-6)
    assert fit.force_at(0.5) == pytest.approx(150.0) and not fit.separated
    # Completely separated (4 of 4 against 0 of 4): finite, 4.5/5 and 0.5/5.
    sep = sv.fit_logistic(force, [1] * 4 + [0] * 4)
    assert sep.separated and sep.probability([100.0, 200.0]) == pytest.approx([0.9, 0.1], abs=1e-6)
    assert sep.slope == pytest.approx((logit(0.1) - logit(0.9)) / 100, rel=1e-5)


def test_fit_approaches_plain_maximum_likelihood_with_many_trials():
    rng = np.random.default_rng(1)
    force = np.repeat(np.linspace(100, 400, 7), 200)
    survived = rng.random(len(force)) < 1 / (1 + np.exp((force - 250) / 30))
    fit = sv.fit_logistic(force, survived)
    z = (force - 250) / 100

    def nll(b):
        eta = b[0] + b[1] * z
        return -np.sum(survived * log_expit(eta) + (~survived) * log_expit(-eta))

    b = minimize(nll, [0.0, 0.0]).x
    assert fit.force_at(0.5) == pytest.approx(250 - 100 * b[0] / b[1], abs=1.0)
    assert fit.force_at(0.5) == pytest.approx(250, abs=8) and fit.force_at(0.9) < fit.force_at(0.5)


def test_fit_without_falls_or_survivals_and_bad_input():
    fit = sv.fit_logistic([100, 200, 300], [1, 1, 1])
    assert fit.separated and fit.force_at(0.5) == math.inf
    none = sv.fit_logistic([100, 200, 300, 400], [0, 0, 0, 0])  # even the smallest push is not survived
    assert none.force_at(0.5) == 0.0 and none.probability([0.0])[0] < 0.5
    assert sv.fmt_force(0.0, 0.0, 0.0, tried=(100, 400)) == "below the forces tried (< 100 N)"
    assert sv.fmt_force(math.inf, 1.0, math.inf, tried=(100, 400)) == "above the forces tried (> 400 N)"
    assert sv.fmt_force(250.0, 230.0, 270.0, tried=(100, 400)) == "250 [230, 270] N"
    with pytest.raises(ValueError, match="two forces"):
        sv.fit_logistic([100, 100], [1, 0])
    with pytest.raises(ValueError, match="probability must be < 1"):
        fit.force_at(1.0)


def _curve_trials(controller, f50, *, scale=25.0, seed=0, policy_seeds=(np.nan,)):
    rng = np.random.default_rng(seed)
    rows = []
    for ps in policy_seeds:
        for s in SEEDS:
            for f in sv.force_grid(100, 500, 9):
                ok = rng.random() < 1 / (1 + math.exp((f - f50) / scale))
                rows.append({"controller": controller, "policy_seed": ps, "direction": "+x", "force_n": f,
                             "seed": s, "survived": ok, "fell": not ok, "skidded": False})
    return pd.DataFrame(rows)


def test_survival_curves_give_forces_with_intervals():
    trials = pd.concat([_curve_trials("RL", 380, policy_seeds=(0, 1, 2)), _curve_trials("MPC", 220, seed=1)])
    curves = sv.survival_curves(trials, n_resamples=199).set_index("controller")
    assert curves.loc["RL", "n_seeds"] == 30 and curves.loc["MPC", "n_seeds"] == 10
    assert curves.loc["MPC", "n_forces"] == 9 and curves.loc["MPC", "n_trials"] == 90
    for c, true in (("RL", 380), ("MPC", 220)):
        r = curves.loc[c]
        assert r["f50_low"] < r["f50_n"] < r["f50_high"] and r["f50_low"] < true + 30 and r["f50_high"] > true - 30
        assert r["f90_n"] < r["f50_n"] and r["f50_in_grid"]
    again = sv.survival_curves(trials, n_resamples=199).set_index("controller")
    assert again.loc["RL", "f50_low"] == curves.loc["RL", "f50_low"]  # seeded


def test_force_difference_finds_a_real_gap_and_not_a_false_one():
    rl, mpc = _curve_trials("RL", 380), _curve_trials("MPC", 220, seed=1)
    out = sv.force_difference(rl, mpc, n_resamples=199)
    assert out.diff == pytest.approx(160, abs=40) and 0 < out.ci_low < out.diff < out.ci_high
    assert out.p_value < 0.05 and (out.n_a, out.n_b) == (10, 10)
    same = sv.force_difference(_curve_trials("RL", 300, seed=2), _curve_trials("MPC", 300, seed=3), n_resamples=199)
    assert same.ci_low < 0 < same.ci_high and same.p_value > 0.05


def test_paper_procedure_raises_the_force_until_the_first_fall():
    rows = [(100, True, False, False), (150, False, False, True), (200, True, False, False),
            (250, False, True, False)]
    trials = pd.DataFrame([{"controller": "MPC", "policy_seed": np.nan, "direction": "+x", "seed": 100,
                            "force_n": f, "survived": s, "fell": fl, "skidded": sk} for f, s, fl, sk in rows])
    out = sv.paper_procedure(trials).iloc[0]
    # The paper's rule ignores the skid at 150 N and stops at the fall at 250 N; ours stops at the skid.
    assert out["max_before_fall_n"] == 200 and out["max_before_failure_n"] == 100 and out["non_monotone"]
    never = trials.assign(survived=True, fell=False, skidded=False)
    assert sv.paper_procedure(never).iloc[0]["max_before_fall_n"] == 250
    at_once = trials.assign(survived=False, fell=True, skidded=False)
    assert math.isnan(sv.paper_procedure(at_once).iloc[0]["max_before_fall_n"])


def test_empirical_survival_and_plot_mark_the_paper():
    trials = pd.concat([_curve_trials("RL", 380), _curve_trials("MPC", 220, seed=1)])
    emp = sv.empirical_survival(trials)
    row = emp[(emp["controller"] == "MPC") & (emp["force_n"] == 100)].iloc[0]
    assert row["n"] == 10 and row["low"] <= row["fraction"] <= row["high"]
    fig = sv.plot_survival_curves(trials, paper={"RL": {"+x": 520.0}, "MPC": {"+x": 260.0}},
                                  palette={"RL": "tab:blue", "MPC": "tab:orange"})
    ax = fig.axes[0]
    verticals = {line.get_xdata()[0] for line in ax.lines if len(set(line.get_xdata())) == 1}
    assert {520.0, 260.0} <= verticals and "N" in ax.get_xlabel()
    matplotlib.pyplot.close(fig)


def test_coverage_counts_forces_and_seeds_per_curve():
    trials = pd.concat([_curve_trials("RL", 380, policy_seeds=(0, 1, 2)), _curve_trials("MPC", 220, seed=1)])
    cov = sv.coverage(trials).set_index("controller")
    assert cov.loc["RL", "n_forces"] == 9 and cov.loc["RL", "n_seeds"] == 10 and cov.loc["RL", "n_policy_seeds"] == 3
    assert cov["ok"].all()
    few = sv.coverage(trials[trials["seed"] < 105]).set_index("controller")
    assert not few["ok"].any() and few.loc["MPC", "n_seeds"] == 5
