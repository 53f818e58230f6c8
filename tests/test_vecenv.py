"""WorkerVecEnv: the envs split over worker processes give the same numbers as one DummyVecEnv."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from go1study import env as go1env
from go1study import rl, training
from go1study.vecenv import _spin, split

#: Short episodes and strong pushes, so that envs terminate and truncate (and auto-reset) within the test.
CFG = dataclasses.replace(
    rl.tuned(), n_envs=5, seed=7, vec_env="dummy", rollouts="sb3",  # the reference the workers must match
    env=dataclasses.replace(rl.tuned().env, episode_s=0.4,
                            push=go1env.PushConfig(enabled=True, min_force_n=300.0, max_force_n=400.0,
                                                   interval_s=(0.1, 0.3))))


def test_spin_returns_when_a_message_is_waiting_or_when_its_time_is_up():
    import multiprocessing as mp
    import time

    a, b = mp.Pipe()
    t0 = time.perf_counter()
    _spin(b, 0.05)
    assert time.perf_counter() - t0 >= 0.05 and not b.poll(0)  # nothing came: it gave up after its time
    a.send("step")
    t0 = time.perf_counter()
    _spin(b, 5.0)
    assert time.perf_counter() - t0 < 1.0 and b.recv() == "step"  # returned at once, the message unread
    a.close()
    _spin(b, 5.0)  # a closed pipe is readable (its EOF): recv raises, spinning does not hang
    with pytest.raises(EOFError):
        b.recv()


def test_split_gives_contiguous_shares_that_differ_by_at_most_one():
    shares = split(7, 3)
    assert [list(s) for s in shares] == [[0, 1, 2], [3, 4], [5, 6]]
    assert [len(s) for s in split(16, 2)] == [8, 8]


@pytest.mark.parametrize("n_envs, n_workers", [(4, 0), (4, 5), (0, 1)])
def test_split_rejects_impossible_counts(n_envs, n_workers):
    with pytest.raises(ValueError, match=r"n_(envs|workers)"):
        split(n_envs, n_workers)


def test_worker_count_defaults_to_one_per_core_capped_by_the_envs():
    assert training.worker_count(dataclasses.replace(CFG, n_workers=3)) == 3
    assert 1 <= training.worker_count(dataclasses.replace(CFG, n_workers=0)) <= CFG.n_envs


def test_bad_worker_count_names_the_field():
    with pytest.raises(ValueError, match=r"PPOConfig\.n_workers"):
        dataclasses.replace(CFG, vec_env="workers", n_workers=CFG.n_envs + 1)


@pytest.fixture(scope="module")
def pair():
    dummy = training.make_vec_env(CFG)
    workers = training.make_vec_env(dataclasses.replace(CFG, vec_env="workers", n_workers=2))
    yield dummy, workers
    dummy.close()
    workers.close()


def test_workers_step_exactly_like_dummy_through_resets(pair):
    dummy, workers = pair
    assert [len(s) for s in workers.venv.shares] == [3, 2]
    assert np.array_equal(dummy.reset(), workers.reset())
    rng = np.random.default_rng(0)
    done_count, truncated = 0, 0
    for t in range(120):
        act = rng.uniform(-1.0, 1.0, (CFG.n_envs, 12)).astype(np.float32)
        (oa, ra, da, ia), (ob, rb, db, ib) = dummy.step(act), workers.step(act)
        assert np.array_equal(oa, ob) and np.array_equal(ra, rb) and np.array_equal(da, db), f"step {t}"
        assert ra.dtype == rb.dtype and oa.dtype == ob.dtype
        for a, b in zip(ia, ib):
            assert a.keys() == b.keys(), f"step {t}"
            if "terminal_observation" in a:
                assert np.array_equal(a["terminal_observation"], b["terminal_observation"])
                assert a["episode"] == {**b["episode"], "t": a["episode"]["t"]}  # Monitor's wall clock differs
                truncated += a["TimeLimit.truncated"]
        done_count += int(da.sum())
    # The test only means something if envs were reset along the way, by a fall and by the time limit.
    assert done_count >= CFG.n_envs and 0 < truncated < done_count


def test_attribute_calls_reach_the_env_they_name(pair):
    dummy, workers = pair
    assert workers.get_attr("config") == [CFG.env] * CFG.n_envs
    # Envs 4 and 1 live in different workers; the answers come back in the order asked.
    workers.set_attr("probe", "a", indices=[1])
    workers.set_attr("probe", "b", indices=[4])
    assert workers.get_attr("probe", indices=[4, 1]) == ["b", "a"]
    assert workers.env_method("push_max_force_n", indices=[3, 0]) == dummy.env_method("push_max_force_n",
                                                                                      indices=[3, 0])
    from stable_baselines3.common.monitor import Monitor

    assert workers.env_is_wrapped(Monitor, indices=[2, 3]) == [True, True]


def test_training_with_workers_gives_the_same_policy_as_dummy(tmp_path):
    tiny = dataclasses.replace(CFG, total_timesteps=640, n_steps=64, batch_size=64, n_epochs=2)
    a = rl.train(tiny, tmp_path / "dummy", progress=False)
    b = rl.train(dataclasses.replace(tiny, vec_env="workers", n_workers=2), tmp_path / "workers", progress=False)
    pa = rl.PPOController(a).model.policy.state_dict()
    pb = rl.PPOController(b).model.policy.state_dict()
    assert pa.keys() == pb.keys()
    for k in pa:
        assert np.array_equal(pa[k].numpy(), pb[k].numpy()), k


def test_a_script_without_a_main_guard_gets_told_how_to_fix_it(tmp_path):
    import subprocess
    import sys

    script = tmp_path / "unguarded.py"
    script.write_text("import dataclasses\nfrom go1study import rl, training\n"
                      "cfg = dataclasses.replace(rl.tuned(), n_envs=2, vec_env='workers', rollouts='sb3', n_workers=2)\n"
                      "training.make_vec_env(cfg)\n")
    out = subprocess.run([sys.executable, str(script)], capture_output=True, text=True, timeout=120)
    assert out.returncode != 0
    last = out.stderr.strip().splitlines()[-1]
    assert last.startswith("RuntimeError: WorkerVecEnv: a worker process exited while starting"), last
    assert 'if __name__ == "__main__":' in last and "vec_env='dummy'" in last
