"""The batched training env against ``Go1Walk-v0``, stepped side by side from the same seeds."""

from __future__ import annotations

import dataclasses

import mujoco
import numpy as np
import pytest
from mujoco import rollout as mj_rollout

from go1study import batchenv, rl
from go1study import env as go1env
from go1study import model as go1


def _pushed_config(**overrides) -> go1env.EnvConfig:
    """``rl.tuned()``'s env (its reward terms and 100-200 N pushes), pushes every 0.5-1 s so a short run has many."""
    env = rl.tuned().env
    return dataclasses.replace(env, push=dataclasses.replace(env.push, interval_s=(0.5, 1.0)), **overrides)


def _side_by_side(config, n_envs: int, steps: int, action_scale: float, seed: int = 0):
    """Step a BatchedVecEnv and one Go1WalkEnv per env (auto-reset as DummyVecEnv does) with the same
    random actions; return both runs' observations, rewards and dones, step by step."""
    batch = batchenv.BatchedVecEnv(n_envs, config)
    batch.seed(seed)
    envs = [go1env.Go1WalkEnv(config) for _ in range(n_envs)]
    obs_b = [batch.reset()]
    obs_e = [np.stack([e.reset(seed=seed + i)[0] for i, e in enumerate(envs)])]
    rew_b, rew_e, done_b, done_e = [], [], [], []
    rng = np.random.default_rng(seed)
    for _ in range(steps):
        actions = (action_scale * rng.uniform(-1, 1, (n_envs, 12))).astype(np.float32)
        o, r, d, _ = batch.step(actions)
        obs_b.append(o), rew_b.append(r), done_b.append(d)
        row_o, row_r, row_d = [], [], []
        for i, env in enumerate(envs):
            oi, ri, term, trunc, _ = env.step(actions[i])
            if term or trunc:
                oi, _ = env.reset()
            row_o.append(oi), row_r.append(ri), row_d.append(term or trunc)
        obs_e.append(np.stack(row_o)), rew_e.append(np.array(row_r, dtype=np.float32)), done_e.append(row_d)
    batch.close()
    return (np.array(obs_b), np.array(rew_b), np.array(done_b)), (np.array(obs_e), np.array(rew_e), np.array(done_e))


def test_matches_go1walk_side_by_side():
    """Observations, rewards and terminations of the batch against Go1Walk-v0, with training pushes.

    The physics is the same (the next test shows it bit for bit) except for one input the rollout
    cannot hand back between calls: the constraint solver's warm start at the start of each control
    period, which the batch estimates. The solver stops at its tolerance (1e-8) from either start,
    so the two runs' velocities differ by about 1e-6 after one control step and the difference
    grows slowly, as in any chaotic contact simulation. Over 4 s of random walking with a push
    every 0.5-1 s that keeps observations (order 1; joint velocities are scaled by 0.1) and
    rewards within 1e-2, and every termination and reset on the same step. A sign error, a wrong
    sensor or a term off by one control step moves them by 0.1 or more.
    """
    (ob, rb, db), (oe, re, de) = _side_by_side(_pushed_config(), n_envs=4, steps=200, action_scale=0.6)
    assert np.array_equal(ob[:2], oe[:2])  # reset and first step: same warm start (zero), same bits
    assert np.array_equal(rb[0], re[0])
    assert np.array_equal(db, de), "terminations and truncations on the same steps"
    assert db.sum() >= 2, "the run must include terminations for the comparison to cover them"
    np.testing.assert_allclose(ob, oe, atol=1e-2, rtol=0)
    np.testing.assert_allclose(rb, re, atol=1e-2, rtol=0)
    assert np.median(np.abs(ob - oe)) < 1e-5


def test_physics_is_the_envs_given_its_warm_start():
    """With the env's own warm start, one control period in the batch's rollout is Go1Walk-v0's, bit for bit."""
    cfg = _pushed_config()
    env = go1env.Go1WalkEnv(cfg)
    env.reset(seed=3)
    rng = np.random.default_rng(3)
    for _ in range(30):
        env.step(rng.uniform(-0.5, 0.5, 12))
    batch = batchenv.BatchedVecEnv(1, cfg)
    m, spec = batch.model, batchenv._STATE
    state0 = np.zeros(mujoco.mj_stateSize(env.model, spec))
    mujoco.mj_getState(env.model, env.data, state0, spec)
    warm = env.data.qacc_warmstart.copy()
    action = rng.uniform(-0.5, 0.5, 12)
    env._next_push_t = np.inf  # no push starts on this step
    env.step(action)
    expected = np.zeros_like(state0)
    mujoco.mj_getState(env.model, env.data, expected, spec)
    control = np.zeros((1, cfg.n_substeps, mujoco.mj_stateSize(m, batchenv._CONTROL)))
    control[0, :, :12] = go1.HOME_JOINTS + cfg.action_scale_rad * action
    control[0][:, batch._xfrc] = env.data.xfrc_applied[batch.layout.trunk_body, :3]
    data = mujoco.MjData(m)
    states, _ = mj_rollout.rollout(m, data, state0[None], control, control_spec=batchenv._CONTROL,
                                   initial_warmstart=warm[None])
    assert np.array_equal(states[0, -1], expected)
    cold, _ = mj_rollout.rollout(m, data, state0[None], control, control_spec=batchenv._CONTROL,
                                 initial_warmstart=np.zeros((1, m.nv)))
    assert 0 < np.abs(cold[0, -1] - expected).max() < 1e-3  # only the warm start differs, and only a little


def test_reward_terms_match_the_envs():
    cfg = _pushed_config()
    batch = batchenv.BatchedVecEnv(2, cfg)
    batch.seed(5)
    batch.reset()
    envs = [go1env.Go1WalkEnv(cfg) for _ in range(2)]
    for i, e in enumerate(envs):
        e.reset(seed=5 + i)
    action = np.full((2, 12), 0.2)
    batch.step(action.astype(np.float32))
    for e in envs:
        e.step(action[0].astype(np.float32))
    second = np.full((2, 12), -0.1)
    terms = batch.reward_terms(second)
    for i, e in enumerate(envs):
        ref = e.reward_terms(second[i])
        assert list(terms) == list(ref)  # the same terms in the same order (the order of the sum)
        for name, value in terms.items():
            assert value[i] == pytest.approx(ref[name], rel=1e-12, abs=1e-12), name


def test_uneven_ground_matches():
    """The foot heights are measured above the heightfield, as in the env."""
    cfg = dataclasses.replace(go1env.default_config(), scene=go1.scene("uneven"))
    (ob, rb, db), (oe, re, de) = _side_by_side(cfg, n_envs=2, steps=60, action_scale=0.3, seed=1)
    assert np.array_equal(db, de)
    batch = batchenv.BatchedVecEnv(1, cfg)
    points = np.random.default_rng(0).uniform(-3, 3, (200, 2))
    expected = [go1.terrain_height(batch.model, x, y) for x, y in points]
    assert np.count_nonzero(expected) > 100  # most points off the flat start
    np.testing.assert_array_equal(batch._terrain_heights(points), expected)
    np.testing.assert_allclose(rb, re, atol=1e-2, rtol=0)  # the tolerance of the flat-ground test, same reason
    np.testing.assert_allclose(ob, oe, atol=1e-2, rtol=0)
    assert np.median(np.abs(ob - oe)) < 1e-5


def test_truncation_and_terminal_observation():
    cfg = dataclasses.replace(go1env.default_config(), episode_s=0.1)  # 5 control steps
    batch = batchenv.BatchedVecEnv(3, cfg)
    batch.seed(0)
    batch.reset()
    for step in range(5):
        obs, _, dones, infos = batch.step(np.zeros((3, 12), np.float32))
    assert dones.all()
    assert all(info["TimeLimit.truncated"] for info in infos)
    assert all(info["terminal_observation"].shape == (go1env.OBS_DIM,) for info in infos)
    assert not np.array_equal(obs, np.stack([info["terminal_observation"] for info in infos]))
    assert np.all(batch._steps == 0) and np.allclose(batch._state[:, 0], 0.0)  # reset after the last step


def test_worker_processes_give_the_same_numbers():
    cfg = _pushed_config()
    runs = []
    for workers in (1, 2):
        venv = batchenv.make(cfg, 4, n_workers=workers, seed=7)
        out = [venv.reset()]
        rng = np.random.default_rng(0)
        for _ in range(20):
            out.append(venv.step(rng.uniform(-1, 1, (4, 12)).astype(np.float32))[0])
        venv.close()
        runs.append(np.array(out))
    assert np.array_equal(runs[0], runs[1])


def test_ppo_trains_with_the_batched_env(tmp_path):
    cfg = dataclasses.replace(rl.tuned(), vec_env="batched", rollouts="sb3", n_envs=4, n_workers=2, total_timesteps=512,
                              n_steps=64, batch_size=128, n_epochs=1)
    out = rl.train(cfg, tmp_path, progress=False)
    assert (out / "model.zip").is_file()
    assert rl.load_config(out).vec_env == "batched"


def test_bad_arguments():
    with pytest.raises(ValueError, match="n_envs"):
        batchenv.BatchedVecEnv(0)
    with pytest.raises(TypeError, match="EnvConfig"):
        batchenv.BatchedVecEnv(2, config="flat")
    with pytest.raises(ValueError, match="PPOConfig.vec_env"):
        rl.PPOConfig(vec_env="gpu")


def test_observation_noise_is_the_envs_and_only_in_the_observations():
    """With ``obs_noise`` the batch draws each env's noise from that env's stream, as Go1Walk-v0
    does: the same noisy observations on the first steps, bit for bit, and within the side-by-side
    tolerance after. Against the run without noise, the first steps' physics and rewards are the
    same and the observations differ by unit noise in units of OBS_NOISE_STD, none where it is 0."""
    noisy = _pushed_config(obs_noise=1.0)
    (ob, rb, db), (oe, re, de) = _side_by_side(noisy, n_envs=3, steps=20, action_scale=0.3)
    assert np.array_equal(ob[:2], oe[:2])
    np.testing.assert_allclose(ob, oe, atol=1e-2, rtol=0)
    assert np.array_equal(db, de)
    (ob0, rb0, _), _ = _side_by_side(_pushed_config(), n_envs=3, steps=20, action_scale=0.3)
    err = (ob - ob0)[:2].reshape(-1, go1env.OBS_DIM) / np.where(go1env.OBS_NOISE_STD > 0, go1env.OBS_NOISE_STD, 1)
    assert 0.7 < err[:, go1env.OBS_NOISE_STD > 0].std() < 1.3  # unit noise in units of the stds
    assert np.array_equal(err[:, go1env.OBS_NOISE_STD == 0], np.zeros_like(err[:, go1env.OBS_NOISE_STD == 0]))
    assert np.array_equal(rb[0], rb0[0])
    with pytest.raises(ValueError, match="EnvConfig.obs_noise"):
        dataclasses.replace(noisy, obs_noise=-1.0)
