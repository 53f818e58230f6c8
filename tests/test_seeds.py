"""Evaluation seeds and tuning seeds are disjoint, and results tables can be checked against them."""

from __future__ import annotations

import pandas as pd
import pytest

from go1study import seeds


def test_evaluation_and_tuning_seeds_are_disjoint(monkeypatch):
    monkeypatch.delenv("GO1STUDY_FAST", raising=False)
    assert seeds.evaluation_seeds() == tuple(range(100, 110))
    monkeypatch.setenv("GO1STUDY_FAST", "1")
    assert seeds.evaluation_seeds() == (100, 101)
    assert seeds.evaluation_seeds(12)[-1] == 111
    assert not set(seeds.tuning_seeds(100)) & set(seeds.evaluation_seeds(50))
    with pytest.raises(ValueError, match="n must be <= 100"):
        seeds.tuning_seeds(101)


@pytest.mark.parametrize("seed, ok", [(100, True), (109.0, True), (99, False), (0, False), (-1, False),
                                      (100.5, False), (float("nan"), False), ("x", False)])
def test_is_evaluation_seed(seed, ok):
    assert seeds.is_evaluation_seed(seed) is ok


def test_check_evaluation_seeds_names_the_table_and_the_seeds():
    good = pd.DataFrame({"controller": ["RL", "MPC"], "seed": [100, 105]})
    assert seeds.check_evaluation_seeds(good, name="push") is good
    bad = pd.DataFrame({"seed": [0, 100, 3, 3]})
    with pytest.raises(ValueError, match=r"push_x: seed holds 2 non-evaluation seed\(s\) \(0, 3\)"):
        seeds.check_evaluation_seeds(bad, name="push_x")
    with pytest.raises(ValueError, match="no 'seed' column"):
        seeds.check_evaluation_seeds(pd.DataFrame({"x": [1]}))
    with pytest.raises(ValueError, match="1 non-evaluation"):
        seeds.check_evaluation_seeds([100, 42])


def test_write_results_refuses_tuning_seeds_in_full_mode(tmp_path, monkeypatch):
    from go1study.experiments import results

    monkeypatch.setattr(results, "RESULTS_DIR", tmp_path / "results")
    monkeypatch.setenv("GO1STUDY_CACHE", str(tmp_path / "cache"))
    monkeypatch.delenv("GO1STUDY_FAST", raising=False)
    tuned = pd.DataFrame({"controller": ["RL"], "seed": [3]})
    with pytest.raises(ValueError, match="results table 'push_x': seed holds 1 non-evaluation"):
        results.write_results("push_x", tuned)
    assert not (tmp_path / "results" / "push_x.csv").exists()
    assert results.write_results("push_x", tuned.assign(seed=100)).is_file()
    assert results.write_results("push_x", tuned, evaluation_seeds=False).is_file()  # a tuning table
    monkeypatch.setenv("GO1STUDY_FAST", "1")  # a smoke run only warns
    with pytest.warns(UserWarning, match="non-evaluation"):
        results.write_results("push_x", tuned)
