"""The MPC reliability study: its trials, the resumable cache, the bars and the compute curve."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pandas as pd
import pytest

from go1study import planner, reliability
from go1study import reliability_report as report

FAST = reliability.ReliabilityConfig.fast()
TINY = planner.PlannerConfig(n_samples=4, horizon_s=0.05, nthread=1)


@pytest.mark.parametrize("condition", reliability.CONDITIONS)
def test_every_condition_builds_its_scenario(condition):
    sc = reliability.scenario(condition, 100, reliability.ReliabilityConfig.paper())
    if condition == "flat_60s":
        assert sc.duration_s == 60.0 and not sc.pushes
    elif condition in reliability.PUSH_CONDITIONS:
        (push,) = sc.pushes
        assert push.magnitude_n == pytest.approx(150.0) and push.duration_s == 0.2
        assert 4.0 <= push.start_s <= 6.0
        assert sc.duration_s == pytest.approx(push.end_s + 3.0)
    else:
        assert sc.duration_s == 20.0 and sc.scene.name == condition.split("_")[0]
    if condition == "uneven_20s":
        # Evaluation trials walk on heightfields drawn from their own seed.
        assert sc.scene.terrain_seed == 100


def test_the_push_time_is_the_seeds_and_the_same_for_every_direction():
    starts = {c: reliability.scenario(c, 105).pushes[0].start_s for c in reliability.PUSH_CONDITIONS}
    assert len(set(starts.values())) == 1
    assert reliability.scenario("push_+x", 106).pushes[0].start_s != starts["push_+x"]


def test_bad_condition_names_the_field():
    with pytest.raises(ValueError, match="condition"):
        reliability.scenario("push_up", 100)


def test_sweep_resumes_from_the_cache_without_rerunning(tmp_path, monkeypatch):
    first = reliability.sweep({"tiny": TINY}, ("flat_60s", "push_-y"), (100,), cfg=FAST, progress=False,
                              root=tmp_path)
    assert list(first.columns) == list(reliability.COLUMNS)
    assert len(first) == 2 and len(list(tmp_path.glob("*.json"))) == 2

    def boom(*a, **k):
        raise AssertionError("a cached trial was run again")

    monkeypatch.setattr(reliability, "trial_row", boom)
    again = reliability.sweep({"renamed": TINY}, ("flat_60s", "push_-y"), (100,), cfg=FAST, progress=False,
                              root=tmp_path)
    pd.testing.assert_frame_equal(first.drop(columns="planner"), again.drop(columns="planner"))
    assert (again["planner"] == "renamed").all()


def test_the_thread_count_shares_the_cache_entry():
    assert reliability.trial_key(TINY, "flat_60s", 100, FAST) == reliability.trial_key(
        dataclasses.replace(TINY, nthread=2), "flat_60s", 100, FAST)
    assert reliability.trial_key(TINY, "flat_60s", 100, FAST) != reliability.trial_key(
        dataclasses.replace(TINY, iterations=2), "flat_60s", 100, FAST)


def test_the_code_fingerprint_ignores_docstrings_and_preset_builders_but_not_code(tmp_path):
    a = tmp_path / "a.py"
    src = {str(a): ("-", {"preset"})}
    a.write_text('"""Module."""\ndef f():\n    """Doc."""\n    return 1  # why\n')
    base = reliability.code_fingerprint(src)
    a.write_text('"""Another module text."""\ndef f():\n    """Other doc."""\n    return 1\n\ndef preset():\n    return 3\n')
    assert reliability.code_fingerprint(src) == base
    a.write_text('"""Module."""\ndef f():\n    return 2\n')
    assert reliability.code_fingerprint(src) != base
    # "+" keeps only the named definitions.
    a.write_text('def f():\n    return 1\n\ndef g():\n    return 5\n')
    kept = reliability.code_fingerprint({str(a): ("+", {"f"})})
    a.write_text('def f():\n    return 1\n\ndef g():\n    return 6\n')
    assert reliability.code_fingerprint({str(a): ("+", {"f"})}) == kept


def test_the_trial_sources_name_definitions_that_exist():
    import ast
    from pathlib import Path

    pkg = Path(reliability.__file__).parent
    for name, (_, names) in reliability._TRIAL_SOURCES.items():
        defined = {reliability._definition_name(n) for n in ast.parse((pkg / name).read_text()).body}
        assert names <= defined | {"study"}, (name, names - defined)


def _table(walk_falls, push_falls, n_walks=10, n_pushes=40, met=40):
    rows = []
    for i in range(n_walks):
        rows.append({"planner": "p", "condition": "flat_60s", "seed": 100 + i, "failed": i < walk_falls,
                     "duration_s": 30.0 if i < walk_falls else 60.0,
                     "mean_vx_mps": 0.49, "met_push_bar": np.nan, "fall_cause": "foreseen" if i < walk_falls else None,
                     "rollouts_per_s": 3200.0, "planning_steps_per_s": 96000.0, "iterations": 1, "n_samples": 32,
                     "vx_rms_error_mps": 0.1, "realtime_factor": 0.8})
    for i in range(n_pushes):
        rows.append({"planner": "p", "condition": reliability.PUSH_CONDITIONS[i % 4], "seed": 100 + i // 4,
                     "failed": i < push_falls, "mean_vx_mps": 0.5, "met_push_bar": i >= n_pushes - met,
                     "fall_cause": None, "rollouts_per_s": 3200.0, "planning_steps_per_s": 96000.0,
                     "iterations": 1, "n_samples": 32, "vx_rms_error_mps": 0.1, "realtime_factor": 0.8})
    return pd.DataFrame(rows)


@pytest.mark.parametrize("walk_falls, push_falls, met, expect", [
    (0, 1, 38, [True, True, True]),
    (1, 1, 38, [False, True, True]),
    (0, 2, 40, [True, False, True]),
    (0, 0, 37, [True, True, False]),
])
def test_bars_count_falls_and_recoveries(walk_falls, push_falls, met, expect):
    b = report.bars(_table(walk_falls, push_falls, met=met), "p", reliability.ReliabilityConfig.paper())
    assert b["met"].tolist() == expect


def test_the_compute_curve_has_one_row_per_planner_in_order_of_compute():
    t = pd.concat([_table(3, 2, met=30).assign(planner="small", rollouts_per_s=3200.0),
                   _table(0, 0).assign(planner="big", rollouts_per_s=6400.0)])
    curve = report.compute_curve(t)
    assert curve["planner"].tolist() == ["small", "big"]
    assert curve["walk_falls"].tolist() == [3, 0] and curve["push_falls"].tolist() == [2, 0]
    assert curve["pushes_back"].tolist() == [30, 40]
    # small: 3 walks of 30 s and 7 of 60 s, 8.5 minutes in all, 3 falls.
    assert curve["walk_min"].tolist() == [8.5, 10.0]
    assert curve["falls_per_min"].iloc[0] == pytest.approx(3 / 8.5) and curve["falls_per_min"].iloc[1] == 0
    assert curve["falls_per_min_low"].iloc[0] < 3 / 8.5 < curve["falls_per_min_high"].iloc[0]
    c = report.compare_walk_falls(t, "small", "big")
    assert c.test_name == "Poisson E-test" and c.diff == pytest.approx(3 / 8.5) and (c.n_a, c.n_b) == (10, 10)
    with pytest.raises(ValueError, match="no flat_60s walks of planner 'none'"):
        report.compare_walk_falls(t, "small", "none")
    assert report.push_falls(t, "small") == (2, 40) and report.push_falls(t, "none") == (0, 0)
    f = report.falls_by_condition(t)
    assert f.loc[(f.planner == "small") & (f.condition == "flat_60s"), "falls_k_of_n"].item() == "3 of 10"


def test_a_process_pool_gives_the_rows_of_the_inline_run(tmp_path):
    # Everything but the wall-clock real-time factor is the same, whichever back-end ran it.
    args = dict(conditions=("flat_60s", "push_+y"), seeds=(100, 101), cfg=FAST, progress=False)
    inline = reliability.sweep({"tiny": TINY}, root=tmp_path / "a", executor="inline", **args)
    pooled = reliability.sweep({"tiny": TINY}, root=tmp_path / "b", executor="processes:2", **args)
    assert len(list((tmp_path / "b").glob("*.json"))) == 4
    drop = ["realtime_factor"]
    pd.testing.assert_frame_equal(inline.drop(columns=drop), pooled.drop(columns=drop))


def test_cached_only_runs_nothing_and_keeps_what_is_cached(tmp_path, monkeypatch):
    reliability.sweep({"tiny": TINY}, ("flat_60s",), (100,), cfg=FAST, progress=False, root=tmp_path)

    def boom(*a, **k):
        raise AssertionError("cached_only ran a trial")

    monkeypatch.setattr(reliability, "trial_row", boom)
    t = reliability.sweep({"tiny": TINY}, ("flat_60s",), (100, 101), cfg=FAST, progress=False, root=tmp_path,
                          cached_only=True)
    assert t["seed"].tolist() == [100]


def test_a_missing_reliability_table_names_the_command_that_writes_it(tmp_path, monkeypatch):
    from go1study.experiments import results

    monkeypatch.setattr(results, "results_path", lambda name: tmp_path / f"{name}.csv")
    with pytest.raises(FileNotFoundError, match=r"python -m go1study.reliability bars"):
        results.read_results("mpc_reliability")


def test_push_falls_count_the_chosen_directions_and_stretches_of_seeds():
    rows = [{"planner": "p", "condition": c, "seed": s, "failed": c == "push_+y" and s in (3, 25, 26, 101)}
            for s in [*range(1, 41), 100, 101] for c in reliability.PUSH_CONDITIONS]
    rows.append({"planner": "q", "condition": "push_+y", "seed": 1, "failed": True})
    t = pd.DataFrame(rows)
    assert report.push_falls(t, "p") == (4, 168)
    assert report.push_falls(t, "p", ("push_+y", "push_-y")) == (4, 84)
    s = report.falls_by_seed_stretch(t, "p", ("push_+y",))
    assert s["seeds"].tolist() == ["1-20", "21-40", "100-101"]
    assert s["kind"].tolist() == ["tuning", "tuning", "evaluation"]
    assert s["falls_k_of_n"].tolist() == ["1 of 20", "2 of 20", "1 of 2"]
    assert (s["ci_low"] <= s["fell"]).all() and (s["fell"] <= s["ci_high"]).all()
    with pytest.raises(ValueError, match="conditions"):
        report.push_falls(t, "p", ("flat_60s",))


def test_the_curve_can_run_a_later_stretch_of_tuning_seeds():
    assert reliability.curve_seed_range(1, 3) == (1, 2, 3)
    assert reliability.curve_seed_range(41, 44) == (41, 42, 43, 44)
    with pytest.raises(ValueError, match=r"--first-seed must be <= 44, got 45"):
        reliability.curve_seed_range(45, 44)
    with pytest.raises(ValueError, match=r"--seeds must be <= 99, got 100"):
        reliability.curve_seed_range(1, 100)


def test_a_partial_curve_run_replaces_only_its_planners_rows(tmp_path, monkeypatch):
    path = tmp_path / "mpc_compute.csv"
    old = pd.concat([_table(1, 0).assign(planner="a"), _table(2, 0).assign(planner="b")])
    report.write_compute_table(old, path=path, extra={"planners": {"a": {"n": 1}, "b": {"n": 2}}})
    merged = report.merge_curve_rows(_table(0, 0).assign(planner="b"), path=path)
    assert merged.groupby("planner")["failed"].sum().to_dict() == {"a": 1, "b": 0}
    assert len(merged) == len(old)
    # The meta keeps the other planners' configs and names the commit that ran each planner.
    monkeypatch.setattr(report, "COMPUTE_TABLE", path)
    meta = report.curve_meta({"b": TINY}, FAST, partial=True)
    assert set(meta["planners"]) == {"a", "b"} and meta["planners"]["a"] == {"n": 1}
    assert set(meta["planner_commits"]) == {"a", "b"}
    assert set(report.curve_meta({"b": TINY}, FAST, partial=False)["planners"]) == {"b"}


def test_speed_steadiness_sees_a_stride_oscillation_that_the_mean_hides():
    t = np.arange(0.0, 20.0, 0.01)
    steady = pd.DataFrame({"t": t, "vx": 0.5 + 0.01 * np.sin(2 * np.pi * 2.0 * t)})
    wobbly = pd.DataFrame({"t": t, "vx": 0.5 + 0.2 * np.sin(2 * np.pi * 0.5 * t)})
    a, b = report.speed_steadiness(steady), report.speed_steadiness(wobbly)
    assert a["vx_mean_mps"] == pytest.approx(0.5, abs=0.005) and b["vx_mean_mps"] == pytest.approx(0.5, abs=0.01)
    assert a["share_in_band"] == 1.0 and a["vx_smoothed_std_mps"] < 0.01
    # A 0.5 Hz swing of 0.2 m/s survives the 0.2 s smoothing: inside the 0.1 m/s band a third of the time.
    assert 0.12 < b["vx_smoothed_std_mps"] < 0.15 and 0.28 < b["share_in_band"] < 0.38
    # The 2 Hz trot-like oscillation is at the cadence, not below it; the 0.5 Hz swing is all slow.
    assert a["slow_share"] < 0.01 and b["slow_share"] > 0.99
    with pytest.raises(ValueError, match="after_s"):
        report.speed_steadiness(steady.iloc[:10])


def test_feet_at_push_walks_each_seed_to_its_push_start():
    feet = report.feet_at_push(TINY, [100, 101], FAST, executor="inline", progress=False)
    assert feet["seed"].tolist() == [100, 101]
    for _, r in feet.iterrows():
        assert r["push_start_s"] == reliability.push_start_s(int(r["seed"]), FAST)
        assert r["push_start_s"] - 0.02 < r["t_s"] <= r["push_start_s"] + 1e-9
        assert r["feet_down"] == 4 - r["contacts"].count("-") and len(r["contacts"]) == 4


def test_falls_by_feet_down_joins_the_trials_on_their_seed():
    trials = pd.DataFrame([{"planner": "p", "condition": c, "seed": s, "failed": s == 3 and c == "push_-y"}
                           for s in (1, 2, 3) for c in reliability.PUSH_CONDITIONS])
    feet = pd.DataFrame({"seed": [1, 2, 3], "feet_down": [2, 2, 1]})
    t = report.falls_by_feet_down(trials, feet, "p")
    assert t["feet_down"].tolist() == [1, 2] and t["falls_k_of_n"].tolist() == ["1 of 2", "0 of 4"]
    assert t["ci_low"].iloc[0] < 0.5 < t["ci_high"].iloc[0]
    with pytest.raises(ValueError, match="conditions"):
        report.falls_by_feet_down(trials, feet, "p", ("uneven_20s",))


def test_the_feet_table_merges_each_planners_walks(tmp_path):
    path = tmp_path / "feet.csv"
    report.write_push_feet({"a": TINY}, (1, 2), FAST, path=path)
    table, _ = report.write_push_feet({"b": TINY, "a": TINY}, (2,), FAST, path=path)
    assert sorted(zip(table["planner"], table["seed"])) == [("a", 1), ("a", 2), ("b", 2)]
    # The same walks give the same feet, whichever run wrote them.
    assert table[table["seed"] == 2].groupby("planner")["contacts"].first().nunique() == 1
    meta = json.loads(path.with_suffix(".meta.json").read_text())
    assert set(meta["planners"]) == {"a", "b"} and meta["rows"] == 3


def test_the_study_planner_is_the_curves_two_round_planner_and_differs_from_oneround_only_as_named():
    study, oneround = planner.study(), planner.oneround()
    curve = report.curve_planners(full=True)
    assert study == curve["tuned_fp20_cc_cold_vi_v3_e10_it2"] and oneround == curve["tuned_fp20_cc_cold_vi"]
    assert planner.PRESETS["study"]() == study and planner.PRESETS["oneround"]() == oneround
    changed = {f.name for f in dataclasses.fields(study) if getattr(study, f.name) != getattr(oneround, f.name)}
    assert changed == {"exploration", "iterations", "cost"}
    assert (study.iterations, study.exploration) == (2, 0.1)
    assert study.rollouts_per_replan == 2 * oneround.rollouts_per_replan
    weights = [{t.residual: t.weight for t in c.cost.terms} for c in (oneround, study)]
    assert weights[1] == {**weights[0], "velocity": 3 * weights[0]["velocity"]}


def test_the_bars_of_one_planner_keep_the_other_presets_rows_and_move_a_renamed_presets(tmp_path, monkeypatch):
    from go1study.experiments import results
    from go1study.io import config_to_dict

    monkeypatch.setattr(results, "results_dir", lambda: tmp_path)
    tuned, one = config_to_dict(planner.tuned()), config_to_dict(planner.oneround())
    old = pd.concat([_table(1, 0).assign(planner="study"), _table(2, 0).assign(planner="paper"),
                     _table(3, 0).assign(planner="gone"), _table(0, 0).assign(planner="tuned")])
    # "study" ran what is oneround() now: its rows move there. "paper" ran another config than the
    # preset's today and "gone" is no preset: their rows go. "tuned" is rerun.
    results.write_results("mpc_reliability", old, extra={"planners": {"study": one, "paper": tuned, "gone": tuned,
                                                                      "tuned": tuned}})
    merged, extra = report.merge_bars_rows(pd.concat([_table(0, 3).assign(planner="tuned"),
                                                      _table(0, 2).assign(planner="study")]),
                                           {"tuned": TINY, "study": planner.study()})
    assert merged.groupby("planner")["failed"].sum().to_dict() == {"oneround": 1, "study": 2, "tuned": 3}
    assert len(merged) == 3 * len(old) // 4
    assert extra["planners"]["oneround"] == one and extra["planners"]["tuned"]["n_samples"] == TINY.n_samples
    assert extra["planners"]["study"] == config_to_dict(planner.study())
    assert set(extra["planners"]) == set(extra["planner_commits"]) == {"oneround", "study", "tuned"}


def test_a_stored_config_that_lacks_a_field_added_since_is_still_its_preset():
    from go1study.io import config_to_dict

    stored = json.loads(json.dumps(config_to_dict(planner.study()), default=str))
    del stored["cost"]["params"]["duty_factor"]
    assert report.same_config(planner.study(), {**stored, "nthread": 1})
    assert not report.same_config(planner.study(), {**stored, "n_samples": 31})
    assert report.planner_named(stored) == "`planner.study()`"
    assert report.planner_named(config_to_dict(report.curve_planners(full=True)["tuned_fp20"])) == \
        "`tuned_fp20` of the compute curve"


def test_cached_only_bars_with_trials_missing_write_no_table(tmp_path, monkeypatch, capsys):
    from go1study.experiments import results

    monkeypatch.setattr(results, "results_dir", lambda: tmp_path / "results")
    monkeypatch.setattr(reliability, "trials_dir", lambda: tmp_path / "trials")
    reliability.main(["bars", "--planners", "study", "--seeds", "1", "--cached-only"])
    assert "0 of 7 trials are cached" in capsys.readouterr().out
    assert not (tmp_path / "results").exists() or not any((tmp_path / "results").iterdir())
