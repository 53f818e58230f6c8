"""The survival-curve experiment end to end, with a fake simulator: design, trials, outcomes, fit."""

from __future__ import annotations

import dataclasses

import numpy as np
import pandas as pd
import pytest

from go1study import experiments as ex
from go1study import survival
from go1study.experiments import pushcurve


@pytest.fixture
def stride_robot(monkeypatch):
    """A fake simulator: falls above 300 N, skids (vx stuck at 1.5 m/s) between 250 and 300 N, else walks on."""
    calls = []

    def fake(spec, scenario, **kw):
        push = scenario.pushes[0]
        calls.append((spec.label, scenario.seed, push.magnitude_n))
        t = np.round(np.arange(0, scenario.duration_s + 1e-9, 0.01), 2)
        falls, skids = push.magnitude_n > 300, 250 < push.magnitude_n <= 300
        after = t >= push.start_s
        frame = pd.DataFrame({"t": t, "vx": np.where(after & skids, 1.5, 0.5),
                              "nonfoot_contact": after & (t >= push.start_s + 0.3) & falls})
        frame["failed"] = frame["nonfoot_contact"].cummax()
        meta = {"scenario": {"command_vx_mps": 0.5, "pushes": [dataclasses.asdict(push)],
                             "scene": {"name": "flat"}}, "seed": scenario.seed, "label": spec.label,
                "failed": bool(falls), "failure_time_s": push.start_s + 0.3 if falls else None,
                "failure_reason": "non-foot ground contact" if falls else None, "realtime_factor": 1.0}
        return ex.Trajectory(frame=frame, meta=meta)

    monkeypatch.setattr(ex.trials, "run_cached", fake)
    monkeypatch.setattr(ex.trials, "run_many", lambda pairs, **kw: [fake(spec, sc) for spec, sc in pairs])
    return calls


def test_max_push_curve_runs_the_design_and_classifies_each_trial(stride_robot):
    seeds = (100, 101, 102)
    design = survival.curve_design({("A", "+x"): survival.force_grid(100, 400, 7)}, seeds,
                                   policy_seeds={"A": [0, 1]})
    specs = {("A", 0): ex.stand("A"), ("A", 1): ex.stand("A")}
    config = pushcurve.PushCurveConfig(push=ex.PushTrialConfig(earliest_s=1.0, spread_s=0.0))
    table = pushcurve.max_push_curve(specs, config, design=design, progress=False)
    assert len(table) == len(design) == len(stride_robot) == 2 * 7 * 3
    assert set(survival.DESIGN_COLUMNS + survival.OUTCOME_COLUMNS) <= set(table.columns)
    by_force = table.groupby("force_n")[list(survival.OUTCOME_COLUMNS)].all()
    assert by_force.loc[250.0, "survived"] and by_force.loc[300.0, "skidded"] and by_force.loc[350.0, "fell"]
    assert (table[list(survival.OUTCOME_COLUMNS)].sum(axis=1) == 1).all()
    curve = survival.survival_curves(table, n_resamples=99).iloc[0]
    assert 250 <= curve["f50_n"] <= 300 and curve["separated"]


def test_max_push_curve_checks_its_inputs(stride_robot):
    design = survival.curve_design({("A", "+x"): survival.force_grid(100, 400, 5)}, (100,))
    with pytest.raises(ValueError, match="controllers holds"):
        pushcurve.max_push_curve({"B": ex.stand("B")}, design=design, progress=False)
    with pytest.raises(ValueError, match="curve_design"):
        pushcurve.max_push_curve({"A": ex.stand("A")}, design=design.drop(columns="seed"), progress=False)


def test_push_curve_config_builds_grids_around_the_prior_over_evaluation_seeds(monkeypatch):
    cfg = pushcurve.PushCurveConfig()
    grids = cfg.grids(["RL", "MPC"])
    assert len(grids) == 8 and all(len(f) == 7 for f in grids.values())
    assert grids["MPC", "+x"][0] < 260 < grids["MPC", "+x"][-1] and grids["RL", "-x"][-1] >= 950 * 2 - 10
    design = cfg.design(["RL", "MPC"], {"RL": (0, 1, 2)})
    assert design["seed"].min() == 100 and design.groupby("controller")["seed"].nunique().min() == 10
    assert design.loc[design["controller"] == "RL", "policy_seed"].nunique() == 3
    with pytest.raises(ValueError, match="non-evaluation"):
        pushcurve.PushCurveConfig(seeds=(0, 1))
    with pytest.raises(ValueError, match="within_s"):
        pushcurve.PushCurveConfig(push=ex.PushTrialConfig(after_push_s=1.0))
    with pytest.raises(ValueError, match="no force for"):
        cfg.grids(["PD"])
    monkeypatch.setenv("GO1STUDY_FAST", "1")
    fast = pushcurve.PushCurveConfig.study()
    assert fast.seeds == (100,) and fast.push.after_push_s >= fast.rule.within_s
