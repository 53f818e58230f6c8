"""PPO's experience collected inside the env workers: each runs the policy on its own batched envs.

Stable-baselines3's ``collect_rollouts`` asks the policy for every control step of every env in the
training process, so on each step the env workers wait for it, and it waits for them. Here each
worker process (:class:`go1study.vecenv.WorkerVecEnv`, the training process holding the first share)
steps a :class:`PolicyShare`: a :class:`go1study.batchenv.BatchedVecEnv` that also evaluates a numpy
copy of the policy (the same network, float32) and draws the action noise itself, so the workers
run a stretch of control steps without a word to each other. :class:`WorkerPPO` is PPO with that
collection; its update is stable-baselines3's own.

What a rollout holds is what ``collect_rollouts`` would store — the observations the policy saw,
its unclipped actions, values and log-probabilities, the normalized rewards with the value of a
truncated episode's last observation added, the episode starts — with two differences, both
deliberate:

- the observation statistics the policy normalizes with are refreshed every
  :data:`STATS_SYNC_STEPS` control steps rather than every step (they are updated with every
  step's observations, in order, as ``VecNormalize`` updates them, so they end each rollout the
  same);
- each env draws its action noise from its own stream, seeded by the training seed and the env's
  index, so a run does not depend on how the envs are split over processes.

``tests/test_sampling.py`` checks both, and that the stored log-probabilities and values are the
torch policy's. ``benchmarks/bench_train.py --rollouts sb3,workers`` times the two collections.
"""

from __future__ import annotations

import contextlib
import time

import numpy as np
import torch
from stable_baselines3 import PPO
from stable_baselines3.common.vec_env import VecNormalize
from threadpoolctl import ThreadpoolController

from go1study import batchenv
from go1study import env as go1env
from go1study.vecenv import WorkerVecEnv

#: Control steps between two refreshes of the observation statistics the workers normalize with.
STATS_SYNC_STEPS = 16
#: How long a worker polls for its next stretch of steps before it blocks (s): longer than the training
#: process takes between two stretches, since waking a blocked process costs milliseconds here.
WORKER_SPIN_S = 0.05
_LOG_SQRT_2PI = 0.5 * np.log(2 * np.pi)
_threadpools: ThreadpoolController | None = None


def blas_threads(n: int | None = 1):
    """A context in which numpy's BLAS runs on ``n`` threads (None: as many as BLAS likes). Each
    worker has a core of its own, and BLAS starts threads of its own for a large enough matrix
    product (a policy of 256 units does), which then contend with the other workers for the
    cores; ``benchmarks/bench_rollout_blas.py`` times both."""
    global _threadpools
    if n is None:
        return contextlib.nullcontext()
    if _threadpools is None:
        _threadpools = ThreadpoolController()
    return _threadpools.limit(limits=n, user_api="blas")


def numpy_policy(policy) -> dict:
    """The arrays of an SB3 ``MlpPolicy`` with tanh layers: ``pi`` and ``vf`` as ``[(W, b), ...]``
    (``W`` transposed for ``x @ W``) ending in the action and value heads, and ``log_std``."""
    from torch import nn

    ext = policy.mlp_extractor
    if policy.activation_fn is not nn.Tanh or not policy.share_features_extractor:
        raise ValueError("numpy_policy copies an MlpPolicy with tanh activations and a shared flatten extractor, "
                         f"got activation {policy.activation_fn!r}")

    def layers(seq, head):
        linears = [m for m in seq if isinstance(m, nn.Linear)] + [head]
        return [(m.weight.detach().numpy().T.astype(np.float32), m.bias.detach().numpy().astype(np.float32))
                for m in linears]

    return {"pi": layers(ext.policy_net, policy.action_net), "vf": layers(ext.value_net, policy.value_net),
            "log_std": policy.log_std.detach().numpy().astype(np.float32)}


def _mlp(layers, x: np.ndarray) -> np.ndarray:
    for W, b in layers[:-1]:
        x = np.tanh(x @ W + b)
    W, b = layers[-1]
    return x @ W + b


def mean_and_value(params: dict, obs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The policy's action mean ``(n, 12)`` and value ``(n,)`` at normalized observations ``obs``."""
    return _mlp(params["pi"], obs), _mlp(params["vf"], obs)[:, 0]


def normalize(obs: np.ndarray, stats) -> np.ndarray:
    """``VecNormalize.normalize_obs`` with ``stats = (mean, var, epsilon, clip)``, or ``obs`` when None."""
    if stats is None:
        return obs.astype(np.float32)
    mean, var, eps, clip = stats
    return np.clip((obs - mean) / np.sqrt(var + eps), -clip, clip).astype(np.float32)


class PolicyShare(batchenv.BatchedVecEnv):
    """One worker's envs, batched, plus the policy that acts on them for :meth:`collect`.

    Args:
        items: ``(config, env_index, seed)`` per env, all with the same config; the env's index in
            the whole vectorized env and the training seed pick its action noise stream.
    """

    def __init__(self, items):
        configs, index, seeds = zip(*items)
        super().__init__(len(items), configs[0])
        self._noise = [np.random.default_rng((int(s), int(i), 0xAC7)) for i, s in zip(index, seeds)]
        self._raw_obs = None
        self._episode = np.zeros(len(items))  # return and length of each running episode
        self._episode_len = np.zeros(len(items), dtype=np.int64)
        self._t0 = time.time()

    def reset(self):
        self._raw_obs = super().reset()
        self._episode[:] = 0.0
        self._episode_len[:] = 0
        return self._raw_obs

    def collect(self, params: dict, stats, gamma: float, n_steps: int, blas: int | None = 1) -> dict:
        """Run ``n_steps`` control steps with the policy ``params`` (:func:`numpy_policy`) acting on
        observations normalized with ``stats`` (:func:`normalize`), numpy's BLAS on ``blas``
        threads (:func:`blas_threads`); the arrays a rollout stores, each ``(n_steps, n_envs, ...)``,
        and the episodes that ended."""
        n, std = self.num_envs, np.exp(params["log_std"])
        log_p0 = -float(np.sum(params["log_std"])) - _LOG_SQRT_2PI * len(std)
        noise = np.stack([rng.standard_normal((n_steps, 12), dtype=np.float32) for rng in self._noise], axis=1)
        out = {"obs": np.empty((n_steps, n, go1env.OBS_DIM), np.float32),
               "next_raw_obs": np.empty((n_steps, n, go1env.OBS_DIM), np.float32),
               "actions": np.empty((n_steps, n, 12), np.float32), "values": np.empty((n_steps, n), np.float32),
               "log_probs": np.empty((n_steps, n), np.float32), "rewards": np.empty((n_steps, n), np.float32),
               "dones": np.empty((n_steps, n), bool), "terminal_values": np.zeros((n_steps, n), np.float32)}
        episodes = []
        with blas_threads(blas):
            for k in range(n_steps):
                obs = normalize(self._raw_obs, stats)
                mean, value = mean_and_value(params, obs)
                action = mean + std * noise[k]
                self.step_async(np.clip(action, -1.0, 1.0))
                raw, reward, done, infos = self.step_wait()
                self._episode += reward
                self._episode_len += 1
                for i in np.flatnonzero(done):
                    episodes.append({"r": round(float(self._episode[i]), 6), "l": int(self._episode_len[i]),
                                     "t": round(time.time() - self._t0, 6)})
                    self._episode[i], self._episode_len[i] = 0.0, 0
                    if infos[i]["TimeLimit.truncated"]:  # bootstrap from the value where time, not a fall, ended it
                        last = normalize(infos[i]["terminal_observation"][None], stats)
                        out["terminal_values"][k, i] = gamma * mean_and_value(params, last)[1][0]
                out["obs"][k], out["next_raw_obs"][k], out["actions"][k] = obs, raw, action
                out["values"][k], out["rewards"][k], out["dones"][k] = value, reward, done
                out["log_probs"][k] = log_p0 - 0.5 * np.sum(noise[k] * noise[k], axis=1)
                self._raw_obs = raw
        out["episodes"] = episodes
        return out


def make(config: go1env.EnvConfig, n_envs: int, *, n_workers: int, seed: int) -> WorkerVecEnv:
    """``n_envs`` :class:`PolicyShare` envs over ``n_workers`` processes (this one included); env ``i``
    is first reset with seed ``seed + i``, as :func:`go1study.batchenv.make` seeds them."""
    venv = WorkerVecEnv([(config, i, seed) for i in range(n_envs)], n_workers=n_workers, share_cls=PolicyShare,
                        spin_s=WORKER_SPIN_S)
    venv.seed(seed)
    return venv


def _update_stats(rms, batches: np.ndarray) -> None:
    """``rms.update(batches[j])`` for each step ``j`` in order, the moments of all steps taken at once."""
    means, variances = np.mean(batches, axis=1), np.var(batches, axis=1)
    for mean, var in zip(means, variances):
        rms.update_from_moments(mean, var, batches.shape[1])


class WorkerPPO(PPO):
    """Stable-baselines3's PPO whose rollouts the env workers collect (:class:`PolicyShare`).

    Its env is a ``VecNormalize`` around :func:`make`'s vectorized env (normalizing observations,
    rewards or neither); the model it saves is a plain PPO model. While the workers run a stretch of
    steps, the training process files the previous stretch (reward normalization, the rollout
    buffer, the callback) before it runs its own share.
    """

    def collect_rollouts(self, env, callback, rollout_buffer, n_rollout_steps: int) -> bool:
        if not isinstance(env, VecNormalize) or not isinstance(env.venv, WorkerVecEnv):
            raise TypeError(f"WorkerPPO trains on VecNormalize(sampling.make(...)), got {env!r}")
        workers, n_shares = env.venv, len(env.venv.shares)
        self.policy.set_training_mode(False)
        rollout_buffer.reset()
        callback.on_rollout_start()
        params = numpy_policy(self.policy)
        pending, stopped = [], []

        def file_pending():
            if pending and not stopped and not self._file(env, callback, rollout_buffer, pending.pop()):
                stopped.append(True)

        for start in range(0, n_rollout_steps, STATS_SYNC_STEPS):
            if stopped:  # the callback asked to stop: collect no further
                return False
            k = min(STATS_SYNC_STEPS, n_rollout_steps - start)
            stats = (env.obs_rms.mean, env.obs_rms.var, env.epsilon, env.clip_obs) if env.norm_obs else None
            parts = workers.call_shares("collect", [(params, stats, self.gamma, k)] * n_shares, meanwhile=file_pending)
            got = {key: np.concatenate([p[key] for p in parts], axis=1) for key in parts[0] if key != "episodes"}
            got["episodes"] = [e for p in parts for e in p["episodes"]]
            if env.norm_obs:  # the next stretch normalizes with these
                _update_stats(env.obs_rms, got["next_raw_obs"])
            pending.append(got)
        file_pending()
        if stopped:
            return False
        self._last_obs = env.normalize_obs(got["next_raw_obs"][-1])
        with torch.no_grad():
            values = self.policy.predict_values(torch.from_numpy(self._last_obs))
        rollout_buffer.compute_returns_and_advantage(last_values=values, dones=got["dones"][-1])
        callback.update_locals(locals())
        callback.on_rollout_end()
        return True

    def _file(self, env: VecNormalize, callback, buf, got: dict) -> bool:
        """Store one stretch as ``collect_rollouts`` would have, step by step: ``VecNormalize``'s
        return statistics and reward normalization, the timeout bootstrap, the buffer, the callback."""
        k, n = got["rewards"].shape
        returns = np.empty((k, n))
        for j in range(k):
            env.returns = env.returns * env.gamma + got["rewards"][j]
            returns[j] = env.returns
            env.returns[got["dones"][j]] = 0
        means, variances = np.mean(returns, axis=1), np.var(returns, axis=1)
        rewards = np.empty((k, n), np.float32)
        for j in range(k):
            env.ret_rms.update_from_moments(means[j], variances[j], n)
            rewards[j] = env.normalize_reward(got["rewards"][j]) + got["terminal_values"][j]
        # RolloutBuffer.add for k steps at once.
        p = buf.pos
        starts = np.concatenate([self._last_episode_starts[None], got["dones"][:-1]]).astype(np.float32)
        buf.observations[p:p + k], buf.actions[p:p + k], buf.rewards[p:p + k] = got["obs"], got["actions"], rewards
        buf.episode_starts[p:p + k], buf.values[p:p + k], buf.log_probs[p:p + k] = starts, got["values"], got["log_probs"]
        buf.pos += k
        buf.full = buf.pos == buf.buffer_size
        self._last_episode_starts = got["dones"][-1]
        self.ep_info_buffer.extend(got["episodes"])
        for _ in range(k):
            self.num_timesteps += env.num_envs
            callback.update_locals(locals())
            if not callback.on_step():
                return False
        return True
