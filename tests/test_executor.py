"""The trial executor: the same results on every back-end, failures that cost one trial, thread budgets."""

from __future__ import annotations

import os

import mujoco
import pandas as pd
import numpy as np
import pytest

from go1study import executor
from go1study import model as go1

DASK2 = executor.ExecutorConfig(kind="dask", workers=2)


def short_walk(seed: int) -> np.ndarray:
    """0.3 s of the Go1 under seeded random joint targets: the final qpos and qvel."""
    m = go1.make_model("flat")
    d = mujoco.MjData(m)
    go1.reset_to_home(m, d)
    rng = np.random.default_rng(seed)
    for _ in range(15):
        d.ctrl[:] = go1.HOME_JOINTS + 0.3 * rng.uniform(-1, 1, 12)
        mujoco.mj_step(m, d, nstep=10)
    return np.concatenate([d.qpos, d.qvel])


def dies_on_marker(item):
    """A trial whose worker process dies on item "die" (as a crash in C would end it)."""
    if item == "die":
        os._exit(3)
    return item * 2


def raises_on_marker(item):
    if item == "raise":
        raise RuntimeError("bad trial")
    return item * 2


def threads_here(_item) -> int:
    return executor.rollout_threads()


@pytest.fixture(scope="module")
def dask_cluster():
    pytest.importorskip("distributed")
    yield DASK2
    executor.close()


@pytest.mark.parametrize("text, expected", [
    ("", executor.ExecutorConfig()),
    ("inline", executor.ExecutorConfig()),
    ("processes", executor.ExecutorConfig(kind="processes")),
    ("processes:3", executor.ExecutorConfig(kind="processes", workers=3)),
    ("dask", executor.ExecutorConfig(kind="dask")),
    ("dask:2", executor.ExecutorConfig(kind="dask", workers=2)),
    ("dask:tcp://10.0.0.5:8786", executor.ExecutorConfig(kind="dask", address="tcp://10.0.0.5:8786")),
])
def test_parse(text, expected):
    assert executor.parse(text) == expected


@pytest.mark.parametrize("text", ["threads", "processes:0", "processes:x", "inline:2", "dask:0"])
def test_parse_rejects(text):
    with pytest.raises(ValueError, match="GO1STUDY_EXECUTOR"):
        executor.parse(text)


def test_env_var_picks_the_backend(monkeypatch):
    monkeypatch.setenv(executor.ENV_VAR, "processes:2")
    assert executor.resolve(None) == executor.ExecutorConfig(kind="processes", workers=2)
    assert executor.resolve("inline").kind == "inline"  # the keyword wins
    monkeypatch.delenv(executor.ENV_VAR)
    assert executor.resolve(None).kind == "inline"


def test_config_rejects_bad_fields():
    with pytest.raises(ValueError, match="ExecutorConfig.kind"):
        executor.ExecutorConfig(kind="threads")
    with pytest.raises(ValueError, match="ExecutorConfig.address"):
        executor.ExecutorConfig(kind="processes", address="tcp://x:1")


def test_threads_per_worker_never_oversubscribes():
    assert executor.threads_per_worker(1, 8) == 8
    assert executor.threads_per_worker(3, 8) == 2
    assert executor.threads_per_worker(16, 8) == 1
    for workers in range(1, 10):
        assert workers * executor.threads_per_worker(workers, 8) <= max(8, workers)


def test_processes_match_inline_bit_for_bit():
    seeds = [0, 1, 2]
    inline = executor.run(short_walk, seeds, executor="inline")
    pool = executor.run(short_walk, seeds, executor="processes:2")
    for a, b in zip(inline, pool):
        assert a.tobytes() == b.tobytes()
    assert not np.array_equal(inline[0], inline[1])  # the seeds matter, so equality means something


def test_dask_local_cluster_matches_inline_bit_for_bit(dask_cluster):
    seeds = [0, 1, 2]
    inline = executor.run(short_walk, seeds, executor="inline")
    done = []
    remote = executor.run(short_walk, seeds, executor=dask_cluster, on_result=lambda i, v: done.append(i))
    assert sorted(done) == [0, 1, 2]
    for a, b in zip(inline, remote):
        assert a.tobytes() == b.tobytes()


@pytest.mark.parametrize("backend", ["processes:2", "dask"])
def test_a_dead_worker_costs_only_its_trial(backend, request):
    cfg = request.getfixturevalue("dask_cluster") if backend == "dask" else backend
    items = [1, 2, "die", 3, 4, 5]
    stored = {}
    out = executor.run(dies_on_marker, items, executor=cfg, on_result=stored.__setitem__)
    assert [type(r) for r in out].count(executor.TrialFailure) == 1
    assert isinstance(out[2], executor.TrialFailure) and out[2].index == 2
    assert [out[i] for i in (0, 1, 3, 4, 5)] == [2, 4, 6, 8, 10]
    assert stored == {0: 2, 1: 4, 3: 6, 4: 8, 5: 10}  # every other trial reached the caller as it finished


@pytest.mark.parametrize("backend", ["inline", "processes:2"])
def test_a_raising_trial_is_recorded(backend):
    out = executor.run(raises_on_marker, [1, "raise", 2], executor=backend)
    assert out[0] == 2 and out[2] == 4
    assert executor.failures(out) == [out[1]]
    assert "bad trial" in out[1].error


def test_progress_counts_finished_trials(capsys):
    executor.run(raises_on_marker, [1, 2, 3], executor="processes:2", progress=True, desc="walks")
    err = capsys.readouterr().err
    assert "walks" in err and "3/3" in err


def test_workers_get_their_share_of_the_cores(dask_cluster):
    share = executor.threads_per_worker(2)
    assert executor.run(threads_here, [0, 1, 2], executor="processes:2") == [share] * 3
    assert executor.run(threads_here, [0, 1], executor=dask_cluster) == [share] * 2


def test_inline_runs_in_this_process_in_order():
    seen = []
    out = executor.run(lambda x: seen.append(x) or x, [3, 1, 2], executor="inline", on_result=lambda i, v: None)
    assert seen == [3, 1, 2] and out == [3, 1, 2]


# --------------------------------------------------------------------------------------
# Trials through the executor: the cache stays the single source
# --------------------------------------------------------------------------------------
def _short_trials():
    """Short trials (0.3 s walks, one with a push) of each controller kind: a few seconds in all, most of it
    loading the PPO policy (one trial, so that one worker loads it)."""
    from go1study import experiments, planner

    walk = experiments.walk_scenario(0, duration_s=0.3)
    push = experiments.push_scenario(1, "+x", force_n=150.0, duration_push_s=0.1, earliest_s=0.1, spread_s=0.1,
                                     after_push_s=0.1)
    stand, rl_spec = experiments.stand(), experiments.ppo()
    return [(stand, walk), (stand, push), (rl_spec, push), (experiments.mpc(planner.fast()), walk)]


def test_trials_on_a_dask_cluster_match_in_process_bit_for_bit(dask_cluster, tmp_path):
    from go1study import experiments

    pairs = _short_trials()
    here = experiments.run_many(pairs, root=tmp_path / "inline", executor="inline")
    there = experiments.run_many(pairs, root=tmp_path / "dask", executor=dask_cluster)
    for (spec, _), a, b in zip(pairs, here, there):
        assert a.meta["trial_key"] == b.meta["trial_key"]
        pd.testing.assert_frame_equal(a.frame, b.frame, check_exact=True, obj=spec.label)
    assert not here[0].frame.equals(here[2].frame)  # the controllers differ, so equality means something
    # Every trial was written to the cache here as it arrived; a rerun loads them all.
    again = experiments.run_many(pairs, root=tmp_path / "dask", executor=dask_cluster)
    assert all(t.meta["cached"] for t in again)


def test_a_failed_trial_costs_only_itself_and_a_rerun_resumes(tmp_path, monkeypatch):
    from go1study import experiments
    from go1study.experiments import trials

    pairs = _short_trials()[:4]
    bad_key = experiments.trial_key(*pairs[1])
    real = trials.simulate

    def flaky(job):
        if job[2] == bad_key:
            raise RuntimeError("interrupted")
        return real(job)

    monkeypatch.setattr(trials, "simulate", flaky)
    with pytest.raises(experiments.TrialsFailed, match="1 trial"):
        experiments.run_many(pairs, root=tmp_path, executor="inline")
    monkeypatch.setattr(trials, "simulate", real)
    done = experiments.run_many(pairs, root=tmp_path, executor="inline")
    assert [t.meta["cached"] for t in done] == [True, False, True, True]  # only the lost trial ran again


def test_sweep_takes_the_executor_from_the_environment(tmp_path, monkeypatch):
    from go1study import experiments

    monkeypatch.setenv("GO1STUDY_CACHE", str(tmp_path))
    monkeypatch.setenv(executor.ENV_VAR, "processes:2")
    pairs = _short_trials()[:2]
    table = experiments.sweep([pairs[0][0]], [sc for _, sc in pairs], progress=False)
    assert len(table) == 2 and set(table["controller"]) == {"stand"}
    assert all((experiments.trials_dir() / k / "meta.json").is_file() for k in table["trial_key"])
