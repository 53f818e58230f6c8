"""PPO rollouts collected by the env workers (go1study.sampling) against what the policy and the env say."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import torch
from stable_baselines3.common.vec_env import VecNormalize

from go1study import batchenv, rl, sampling, training

CFG = dataclasses.replace(rl.tuned(), n_envs=4, n_workers=2, n_steps=40, batch_size=80, n_epochs=1, seed=3,
                          total_timesteps=160)


def collect(cfg: rl.PPOConfig):
    """One rollout of a fresh WorkerPPO with ``cfg``: the model (its buffer filled) and its env."""
    venv = training.make_vec_env(cfg)
    model = sampling.WorkerPPO("MlpPolicy", venv, n_steps=cfg.n_steps, batch_size=cfg.batch_size, gamma=cfg.gamma,
                               seed=cfg.seed, device="cpu",
                               policy_kwargs={"net_arch": {"pi": list(cfg.net_arch), "vf": list(cfg.net_arch)},
                                              "log_std_init": cfg.log_std_init})
    _, callback = model._setup_learn(cfg.n_steps * cfg.n_envs, None)
    assert model.collect_rollouts(venv, callback, model.rollout_buffer, cfg.n_steps)
    return model, venv


@pytest.fixture(scope="module")
def rollout():
    model, venv = collect(CFG)
    yield model, venv
    venv.close()


def test_the_numpy_policy_is_the_torch_policy(rollout):
    model, _ = rollout
    obs = np.random.default_rng(0).standard_normal((7, 52)).astype(np.float32)
    mean, value = sampling.mean_and_value(sampling.numpy_policy(model.policy), obs)
    with torch.no_grad():
        t = torch.from_numpy(obs)
        ref_mean = model.policy.get_distribution(t).distribution.mean.numpy()
        ref_value = model.policy.predict_values(t).numpy()[:, 0]
    np.testing.assert_allclose(mean, ref_mean, atol=1e-5)
    np.testing.assert_allclose(value, ref_value, atol=1e-5)


def test_the_buffer_holds_what_the_policy_saw_and_did(rollout):
    model, _ = rollout
    buf = model.rollout_buffer
    assert buf.full and buf.pos == CFG.n_steps
    obs = torch.from_numpy(buf.observations.reshape(-1, 52))
    actions = torch.from_numpy(buf.actions.reshape(-1, 12))
    with torch.no_grad():
        values, log_prob, _ = model.policy.evaluate_actions(obs, actions)
    np.testing.assert_allclose(log_prob.numpy(), buf.log_probs.reshape(-1), atol=2e-4)
    np.testing.assert_allclose(values.numpy()[:, 0], buf.values.reshape(-1), atol=1e-5)
    assert np.all(buf.episode_starts[0] == 1.0)  # the first step follows the reset
    assert np.abs(buf.actions).max() > 1.0 or np.std(buf.actions) > 0.05  # unclipped samples, not means


def test_the_env_gives_the_same_transitions_replayed_one_batch_in_one_process(rollout):
    model, venv = rollout
    buf = model.rollout_buffer
    ref = VecNormalize(batchenv.make(CFG.env, CFG.n_envs, seed=CFG.seed), gamma=CFG.gamma, clip_obs=10.0,
                       norm_reward=CFG.normalize_reward)
    ref.reset()
    rewards = []
    for k in range(CFG.n_steps):
        _, r, dones, _ = ref.step(np.clip(buf.actions[k], -1.0, 1.0))
        rewards.append(r)
    ref.close()
    assert CFG.n_steps * CFG.env.control_dt_s < CFG.env.episode_s  # no time-limit bootstrap to add back
    # The same raw observations in the same order give the same statistics, and the same rewards.
    np.testing.assert_allclose(venv.obs_rms.mean, ref.obs_rms.mean, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(venv.obs_rms.var, ref.obs_rms.var, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(buf.rewards, np.array(rewards), rtol=1e-6, atol=1e-7)
    np.testing.assert_allclose(venv.ret_rms.var, ref.ret_rms.var, rtol=1e-9)


def test_the_split_over_processes_does_not_change_the_rollout(rollout):
    model, _ = rollout
    one, venv = collect(dataclasses.replace(CFG, n_workers=1))
    venv.close()
    a, b = model.rollout_buffer, one.rollout_buffer
    np.testing.assert_allclose(a.actions, b.actions, atol=1e-5)
    np.testing.assert_allclose(a.observations, b.observations, atol=1e-4)
    np.testing.assert_allclose(a.rewards, b.rewards, atol=1e-5)


def test_ppo_trains_with_worker_rollouts_and_saves_a_loadable_policy(tmp_path):
    out = rl.train(CFG, tmp_path, progress=False)
    cfg = rl.load_config(out)
    assert cfg.rollouts == "workers" and cfg.vec_env == "batched"
    curve = (out / "learning_curve.csv").read_text().splitlines()
    assert len(curve) == 1 + CFG.total_timesteps // (CFG.n_steps * CFG.n_envs)
    ctl = rl.PPOController(out)
    assert ctl.obs_mean is not None


def test_a_callback_that_stops_ends_the_rollout_early():
    from stable_baselines3.common.callbacks import BaseCallback

    class StopAt(BaseCallback):
        def _on_step(self):
            return self.n_calls < 3

    cfg = dataclasses.replace(CFG, n_steps=4 * sampling.STATS_SYNC_STEPS, batch_size=64)
    venv = training.make_vec_env(cfg)
    model = sampling.WorkerPPO("MlpPolicy", venv, n_steps=cfg.n_steps, batch_size=cfg.batch_size, device="cpu")
    _, callback = model._setup_learn(cfg.n_steps * cfg.n_envs, StopAt())
    assert not model.collect_rollouts(venv, callback, model.rollout_buffer, cfg.n_steps)
    # Stopped on the third step of the first stretch, filed while the second ran; no third was run.
    assert model.num_timesteps == 3 * cfg.n_envs
    assert model.rollout_buffer.pos == sampling.STATS_SYNC_STEPS
    here = venv.venv.remotes[0].venv  # the share stepped in this process
    assert np.all(here._lifetime_steps == 2 * sampling.STATS_SYNC_STEPS)
    venv.close()


def test_bad_settings_say_what_is_allowed():
    with pytest.raises(ValueError, match="PPOConfig.rollouts.*'gpu'"):
        dataclasses.replace(CFG, rollouts="gpu")
    with pytest.raises(ValueError, match="vec_env='batched'.*'dummy'"):
        dataclasses.replace(CFG, vec_env="dummy")
    venv = sampling.make(CFG.env, 2, n_workers=1, seed=0)
    with pytest.raises(ValueError, match="one argument tuple per share"):
        venv.call_shares("collect", [(), ()])
    venv.close()


def test_a_share_runs_the_policy_on_one_blas_thread(monkeypatch):
    from threadpoolctl import threadpool_info

    def blas_threads():
        return {i["num_threads"] for i in threadpool_info() if i["user_api"] == "blas"}

    seen = []
    real = sampling.mean_and_value

    def spy(params, obs):
        seen.append(blas_threads())
        return real(params, obs)

    monkeypatch.setattr(sampling, "mean_and_value", spy)
    before = blas_threads()
    model = sampling.WorkerPPO("MlpPolicy", batchenv.make(CFG.env, 1, seed=0), n_steps=8, batch_size=8, device="cpu")
    share = sampling.PolicyShare([(CFG.env, 0, 0)])
    share.reset()
    params = sampling.numpy_policy(model.policy)
    share.collect(params, None, 0.99, 3)  # blas=1, the default
    assert seen and all(s == {1} for s in seen)
    assert blas_threads() == before  # restored afterwards
    seen.clear()
    share.collect(params, None, 0.99, 2, None)  # BLAS's own choice, as the benchmark compares
    assert seen and all(s == before for s in seen)
