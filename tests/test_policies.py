"""Every shipped policy on the bars' trials: folder names, the outcome of a trial by hand, the table."""

from __future__ import annotations

import json
import shutil

import numpy as np
import pandas as pd
import pytest

from go1study import reliability
from go1study.experiments import policies
from go1study.runner import Trajectory

CFG = reliability.ReliabilityConfig.fast()


@pytest.mark.parametrize("name, recipe", [("ppo_tuned", "tuned"), ("ppo_tuned_s2", "tuned"),
                                          ("ppo_randomized_s10", "randomized")])
def test_recipe_comes_from_the_folder_name(name, recipe):
    assert policies.recipe_of(f"/x/{name}") == recipe


@pytest.mark.parametrize("name", ["tuned", "ppo_", "ppo_Tuned", "sac_tuned"])
def test_a_folder_not_named_for_its_recipe_is_an_error(name):
    with pytest.raises(ValueError, match=name):
        policies.recipe_of(name)


def test_shipped_policies_are_the_folders_with_weights(tmp_path):
    shipped = policies.shipped_policies()
    assert "ppo_tuned" in [d.name for d in shipped]
    src = shipped[0]
    for name, seed in (("ppo_tuned_s2", 2), ("ppo_tuned_s1", 1)):
        d = tmp_path / name
        shutil.copytree(src, d)
        meta = json.loads((d / "meta.json").read_text())
        (d / "meta.json").write_text(json.dumps({**meta, "seed": seed}))
    (tmp_path / "ppo_empty").mkdir()
    assert [d.name for d in policies.shipped_policies(tmp_path)] == ["ppo_tuned_s1", "ppo_tuned_s2"]


def _trajectory(t, vx, yaw, y=None, *, failed=False, push=None):
    frame = pd.DataFrame({"t": t, "vx": vx, "vy": np.zeros_like(t), "yaw": yaw, "x": 0.4 * t,
                          "y": np.zeros_like(t) if y is None else y})
    meta = {"failed": failed, "failure_time_s": 1.0 if failed else None, "failure_reason": "x" if failed else None,
            "scenario": {"pushes": [push] if push else []}}
    return Trajectory(frame=frame, meta=meta)


def test_outcome_of_a_walk_by_hand():
    t = np.arange(0, 3.0, 0.01)
    # The heading turns by 0.1 rad across the ±π seam: the drift is 5.73°, not 354°.
    yaw = np.angle(np.exp(1j * (np.pi - 0.05 + 0.1 * t / t[-1])))
    row = policies.outcome(_trajectory(t, np.where(t >= CFG.settle_after_s, 0.45, 0.0), yaw, y=-0.02 * t),
                           "flat_60s", CFG)
    assert row["heading_drift_deg"] == pytest.approx(np.degrees(0.1))
    assert row["mean_vx_mps"] == pytest.approx(0.45)
    assert row["vx_rms_error_mps"] == pytest.approx(0.05)
    assert row["lateral_drift_m"] == pytest.approx(-0.02 * t[-1])
    assert row["distance_m"] == pytest.approx(np.hypot(0.4, 0.02) * t[-1])  # net, from start to end
    assert row["vy_variance"] == 0.0
    assert np.isnan(row["met_push_bar"]) and not row["failed"]


@pytest.mark.parametrize("recover_at, failed, met", [(0.3, False, True), (0.4, False, False), (0.3, True, False)])
def test_outcome_of_a_push_by_hand(recover_at, failed, met):
    # The fast trials: back within 0.5 s of the push end, watched 0.6 s after it. The 0.2 s trailing
    # mean of a step from 1.5 to 0.5 m/s is within 0.1 m/s of 0.5 once 0.18 s of the window are past it.
    push = {"start_s": 1.0, "duration_s": 0.2}
    t = np.arange(0, 1.8, 0.005)
    vx = np.where((t > 1.0) & (t < 1.2 + recover_at), 1.5, 0.5)
    row = policies.outcome(_trajectory(t, vx, np.zeros_like(t), failed=failed, push=push), "push_+x", CFG)
    assert row["push_start_s"] == 1.0 and row["met_push_bar"] is met
    assert row["settling_time_s"] == pytest.approx(recover_at + 0.18, abs=0.01)


def test_a_push_trial_that_ends_before_the_push_ends_misses_the_bar():
    push = {"start_s": 1.0, "duration_s": 0.2}
    t = np.arange(0, 1.1, 0.01)
    row = policies.outcome(_trajectory(t, np.full_like(t, 0.5), np.zeros_like(t), failed=True, push=push),
                           "push_-y", CFG)
    assert row["met_push_bar"] is False and row["settling_time_s"] == np.inf


def test_the_shipped_policy_on_two_short_trials():
    tuned = [d for d in policies.shipped_policies() if d.name == "ppo_tuned"]
    table = policies.evaluate(tuned, conditions=("flat_60s", "push_+y"), seeds=(100,),
                              cfg=CFG, progress=False)
    assert list(table.columns) == policies.COLUMNS
    assert table["condition"].tolist() == ["flat_60s", "push_+y"]
    assert set(table["recipe"]) == {"tuned"} and set(table["policy_seed"]) == {0}
    assert table["trial_key"].nunique() == 2
    b = policies.bars(table)
    assert len(b) == 1 and b.loc[0, "walks"].endswith("of 1 fell") and b.loc[0, "push_falls"].endswith("of 1")


def test_bars_count_falls_and_pushes_back_in_band():
    rows = [{"recipe": "tuned", "policy_seed": 0, "policy": "p", "condition": "flat_60s", "failed": False,
             "mean_vx_mps": v, "heading_drift_deg": d, "met_push_bar": np.nan} for v, d in ((0.48, 2.0), (0.52, -4.0))]
    rows += [{"recipe": "tuned", "policy_seed": 0, "policy": "p", "condition": "push_+x", "failed": f,
              "mean_vx_mps": 0.5, "heading_drift_deg": 0.0, "met_push_bar": m}
             for f, m in [(False, True)] * 37 + [(True, False)] + [(False, False)] * 2]
    b = policies.bars(pd.DataFrame(rows)).iloc[0]
    assert b["walk_bar"] and b["heading_drift_deg"] == pytest.approx(3.0)
    assert b["push_falls"] == "1 of 40" and b["push_back_in_band"] == "37 of 40" and not b["push_bar"]


@pytest.mark.parametrize("kwargs, match", [({"conditions": ("flat_20s",)}, "conditions"),
                                           ({"policy_dirs": []}, "no policy folders")])
def test_bad_evaluation_input_says_what_is_allowed(kwargs, match):
    with pytest.raises(ValueError, match=match):
        policies.evaluate(**{"seeds": (100,), "cfg": CFG, "progress": False, **kwargs})


def _rows(policy, condition, seeds, failed=False):
    return [{**dict.fromkeys(policies.COLUMNS, np.nan), "recipe": policy.split("_")[1], "policy_seed": 0,
             "policy": policy, "condition": condition, "seed": s, "failed": failed} for s in seeds]


def test_merge_replaces_the_new_policies_rows_and_keeps_the_others():
    old = pd.DataFrame(_rows("ppo_tuned", "flat_60s", (100, 101)) + _rows("ppo_long", "flat_60s", (100,), True))
    new = pd.DataFrame(_rows("ppo_long", "flat_60s", (100, 101)))
    out = policies.merged(old, new)
    assert list(out.columns) == policies.COLUMNS
    assert out[["policy", "seed"]].values.tolist() == [["ppo_long", 100], ["ppo_long", 101],
                                                       ["ppo_tuned", 100], ["ppo_tuned", 101]]
    assert not out.loc[out["policy"] == "ppo_long", "failed"].any()  # the old ppo_long row is gone
    with pytest.raises(ValueError, match="lacks columns.*without --merge"):
        policies.merged(old.drop(columns=["trial_key"]), new)


def test_the_cli_merges_into_the_table_and_records_each_policys_commit(monkeypatch, tmp_path):
    from go1study.experiments import results

    monkeypatch.setattr(results, "results_dir", lambda: tmp_path)
    old = pd.DataFrame(_rows("ppo_tuned", "flat_60s", (100,)))
    results.write_results("rl_policies", old, extra={"policies": ["ppo_tuned"]})
    monkeypatch.setattr(policies, "evaluate", lambda dirs, **kw: pd.DataFrame(_rows("ppo_long", "flat_60s", (100,))))
    with pytest.raises(SystemExit):  # measured on other trials (no config recorded): not mergeable
        policies.main(["--policies", "data/policies/ppo_long", "--merge"])
    results.write_results("rl_policies", old, config=reliability.default_config(), extra={"policies": ["ppo_tuned"]})
    record = json.loads((tmp_path / "rl_policies.meta.json").read_text())
    record["git_commit"] = "0ld0ld0"
    (tmp_path / "rl_policies.meta.json").write_text(json.dumps(record))
    policies.main(["--policies", "data/policies/ppo_long", "--merge"])
    table = pd.read_csv(tmp_path / "rl_policies.csv")
    assert sorted(table["policy"]) == ["ppo_long", "ppo_tuned"]
    extra = json.loads((tmp_path / "rl_policies.meta.json").read_text())["extra"]
    assert extra["policies"] == ["ppo_long", "ppo_tuned"]
    assert extra["policy_commits"]["ppo_tuned"] == "0ld0ld0"
    assert extra["policy_commits"]["ppo_long"] not in ("0ld0ld0", None)
