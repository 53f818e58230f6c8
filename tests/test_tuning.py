"""Tuning: the Optuna study resumes from SQLite; the planner sweep is cached; choose() ranks as documented."""

from __future__ import annotations

import dataclasses
import sys

import pandas as pd
import pytest

from go1study import experiments, rl, tuning
from go1study import planner as plannerlib

#: PPO trials of a couple of hundred steps on 2 envs, scored on a 0.5 s walk.
TINY_BASE = dataclasses.replace(rl.tuned(), n_envs=2, n_steps=64, batch_size=64, n_epochs=1)
TINY_SPACE = tuning.PPOSearchSpace(n_steps=(64,), batch_size=(64, 128), n_epochs=(1,))
TINY_PLANNER = plannerlib.PlannerConfig(n_samples=4, horizon_s=0.04, n_knots=2, replan_period_s=0.02,
                                        control_dt_s=0.01, nthread=1)


@pytest.fixture(autouse=True)
def private_cache(tmp_path, monkeypatch):
    """Every test gets its own cache: nothing leaks into .cache/ or between tests."""
    monkeypatch.setenv("GO1STUDY_CACHE", str(tmp_path / "cache"))
    return tmp_path


def _tiny_study(storage, n_trials):
    return tuning.tune_ppo(n_trials, 128, storage=storage, study_name="tiny", base=TINY_BASE, space=TINY_SPACE,
                           eval_duration_s=0.5, progress=False)


def test_optuna_study_resumes_from_sqlite(tmp_path):
    storage = f"sqlite:///{tmp_path / 'study.sqlite3'}"
    first = _tiny_study(storage, 1)
    assert len(first.trials) == 1
    study = _tiny_study(storage, 1)
    assert [t.number for t in study.trials] == [0, 1]
    assert all(t.state.name == "COMPLETE" for t in study.trials)
    # A resumed study draws a new point rather than replaying the first run's draw.
    assert study.trials[0].params["learning_rate"] != study.trials[1].params["learning_rate"]
    for t in study.trials:
        assert 0.0 <= t.value <= 1.0
        assert (tmp_path / "tiny_trials" / f"trial_{t.number:04d}" / "model.zip").is_file()
        assert {"mean_vx_mps", "falls", "policy_dir"} <= set(t.user_attrs)
    frame = tuning.trials_frame(study)
    assert {"number", "state", "score", "learning_rate", "n_steps", "mean_vx_mps"} <= set(frame.columns)
    # max_total_trials counts the trials already stored: nothing more runs.
    assert len(tuning.tune_ppo(3, 128, storage=storage, study_name="tiny", base=TINY_BASE, space=TINY_SPACE,
                               eval_duration_s=0.5, progress=False, max_total_trials=2).trials) == 2


def test_default_storage_is_an_sqlite_file_in_the_cache(private_cache):
    url = tuning.default_storage("abc")
    assert url.startswith("sqlite:///") and url.endswith("abc.sqlite3")
    assert str(private_cache / "cache") in url


def test_config_from_params_clips_the_batch_to_the_rollout():
    cfg = tuning.config_from_params(TINY_BASE, {"batch_size": 4096, "learning_rate": 1e-3}, timesteps=500)
    assert cfg.batch_size == TINY_BASE.n_envs * TINY_BASE.n_steps
    assert (cfg.learning_rate, cfg.total_timesteps) == (1e-3, 500)
    with pytest.raises(ValueError, match="not PPOConfig fields"):
        tuning.config_from_params(TINY_BASE, {"lr": 1e-3})


def test_missing_optuna_says_how_to_install(monkeypatch):
    monkeypatch.setitem(sys.modules, "optuna", None)
    with pytest.raises(ImportError, match=r"\[tune\]"):
        tuning.require_optuna()


@pytest.mark.parametrize("kwargs, error, name", [
    ({"learning_rate": (1e-3,)}, ValueError, "learning_rate"),
    ({"learning_rate": (1e-3, 1e-4)}, ValueError, "learning_rate"),
    ({"ent_coef": (0.0, 0.1)}, ValueError, "ent_coef"),
    ({"n_steps": ()}, ValueError, "n_steps"),
    ({"batch_size": (1,)}, ValueError, "batch_size"),
    ({"n_epochs": (2.5,)}, TypeError, "n_epochs"),
])
def test_bad_search_space_names_the_field(kwargs, error, name):
    with pytest.raises(error, match=rf"PPOSearchSpace\.{name}"):
        tuning.PPOSearchSpace(**kwargs)


def test_tracking_score():
    assert tuning.tracking_score(0.5, 0.5, 1.0) == 1.0
    assert tuning.tracking_score(0.25, 0.5, 1.0) == pytest.approx(0.5)
    assert tuning.tracking_score(0.5, 0.5, 0.5) == pytest.approx(0.5)
    assert tuning.tracking_score(-0.3, 0.5, 1.0) == 0.0


def test_ensure_trained_reuses_a_matching_policy(tmp_path):
    cfg = dataclasses.replace(TINY_BASE, total_timesteps=128)
    out, trained = tuning.ensure_trained(cfg, tmp_path / "p", progress=False)
    assert trained and tuning.trained_with(out, cfg)
    assert tuning.ensure_trained(cfg, out, progress=False) == (out, False)
    assert not tuning.trained_with(out, dataclasses.replace(cfg, seed=1))


# --------------------------------------------------------------------------------------
# Planner sweep
# --------------------------------------------------------------------------------------
GRID = {"n_samples": [2, 4], "horizon_s": [0.03, 0.05]}


def test_planner_sweep_columns_and_cache(tmp_path, monkeypatch):
    df = tuning.sweep_planner(TINY_PLANNER, GRID, seeds=[0], duration_s=0.2, root=tmp_path, progress=False)
    assert list(df.columns) == ["n_samples", "horizon_s", *tuning.SWEEP_COLUMNS]
    assert len(df) == 4
    assert sorted(zip(df["n_samples"], df["horizon_s"])) == [(2, 0.03), (2, 0.05), (4, 0.03), (4, 0.05)]
    assert df["fell"].dtype == bool
    assert (df["plan_ms_mean"] > 0).all() and (df["realtime_factor"] > 0).all()
    assert (df["vx_tracking_error_mps"] >= 0).all()
    assert df["trial_key"].nunique() == 4

    # A second sweep loads every trial from the cache: the runner must not be called.
    def no_run(*args, **kwargs):
        raise AssertionError("runner.run called for a cached trial")

    monkeypatch.setattr(experiments.trials, "run", no_run)
    again = tuning.sweep_planner(TINY_PLANNER, GRID, seeds=[0], duration_s=0.2, root=tmp_path, progress=False)
    pd.testing.assert_frame_equal(df, again, check_dtype=False)


def test_bad_grids_are_rejected():
    with pytest.raises(ValueError, match="not a PlannerConfig field"):
        tuning.sweep_planner(TINY_PLANNER, {"samples": [2]}, progress=False)
    with pytest.raises(ValueError, match="must not be empty"):
        tuning.sweep_planner(TINY_PLANNER, {"n_samples": []}, progress=False)
    with pytest.raises(TypeError, match="grid"):
        tuning.sweep_planner(TINY_PLANNER, {}, progress=False)
    with pytest.raises(ValueError, match="PlannerConfig.n_samples"):
        tuning.grid_configs(TINY_PLANNER, {"n_samples": [0]})
    with pytest.raises(TypeError, match="base"):
        tuning.grid_configs({"n_samples": 4}, GRID)


def _fake_sweep(rows):
    cols = ["n_samples", "horizon_s", "fell", "vx_tracking_error_mps", "plan_ms_mean"]
    df = pd.DataFrame(rows, columns=cols)
    df["label"] = [tuning.sweep_label({"n_samples": n, "horizon_s": h}) for n, h in zip(df.n_samples, df.horizon_s)]
    df["seed"], df["mean_vx_mps"], df["vy_variance"], df["realtime_factor"] = 0, 0.5, 0.01, 0.5
    return df


def test_choose_ranks_falls_then_tracking_then_compute():
    df = _fake_sweep([
        (8, 0.2, True, 0.00, 5.0),    # best tracking, but it fell
        (16, 0.2, False, 0.10, 10.0),
        (32, 0.3, False, 0.05, 30.0),  # best tracking among those that stand
        (16, 0.3, False, 0.06, 20.0),  # within the tolerance of the best, cheaper: wins
    ])
    best = tuning.choose(df, tracking_tolerance_mps=0.02)
    assert (best["n_samples"], best["horizon_s"]) == (16, 0.3)
    strict = tuning.choose(df, tracking_tolerance_mps=0.0)
    assert (strict["n_samples"], strict["horizon_s"]) == (32, 0.3)
    cfg = tuning.config_of(TINY_PLANNER, best)
    assert (cfg.n_samples, cfg.horizon_s) == (16, 0.3) and isinstance(cfg.n_samples, int)
    assert cfg.n_knots == TINY_PLANNER.n_knots


def test_choose_counts_falls_over_seeds():
    df = _fake_sweep([(8, 0.2, False, 0.0, 1.0), (8, 0.2, True, 0.0, 1.0), (16, 0.2, False, 0.3, 9.0),
                      (16, 0.2, False, 0.3, 9.0)])
    df["seed"] = [0, 1, 0, 1]
    summary = tuning.summarize_sweep(df)
    assert list(summary["falls"]) == [1, 0] and list(summary["seeds"]) == [2, 2]
    assert list(summary["fall_rate"]) == [0.5, 0.0]
    assert tuning.choose(df)["n_samples"] == 16


def test_summaries_need_a_sweep_frame():
    with pytest.raises(ValueError, match="sweep_planner"):
        tuning.summarize_sweep(pd.DataFrame())
    with pytest.raises(ValueError, match="PlannerConfig field"):
        tuning.summarize_sweep(pd.DataFrame({"a": [1]}))
