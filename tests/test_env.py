"""The Gymnasium env ``go1study/Go1Walk-v0``: checkers, spaces, determinism and stability on every scene."""

from __future__ import annotations

import math
import warnings

import gymnasium as gym
import mujoco
import numpy as np
import pytest

import go1study  # noqa: F401  (registers the env id)
from go1study import env as go1env
from go1study import model as go1

ENV_ID = "go1study/Go1Walk-v0"


def make(scene_name: str = "flat", **overrides) -> gym.Env:
    return gym.make(ENV_ID, scene=go1.scene(scene_name), **overrides)


def test_registered_on_import():
    assert ENV_ID in gym.registry
    env = gym.make(ENV_ID)
    try:
        assert isinstance(env.unwrapped, go1env.Go1WalkEnv)
        assert env.unwrapped.config.command_vx_mps == pytest.approx(0.5)  # the default command
    finally:
        env.close()


def test_control_rate_and_substeps():
    cfg = go1env.default_config()
    assert 1.0 / cfg.control_dt_s == pytest.approx(50.0)
    assert cfg.n_substeps * cfg.model.timestep_s == pytest.approx(cfg.control_dt_s)


def _unexpected(caught) -> list[str]:
    # Unbounded observations (proprioceptive velocities have no hard limit) are intended.
    return [str(w.message) for w in caught if "infinity" not in str(w.message)]


def test_gymnasium_checker(scene_name):
    from gymnasium.utils.env_checker import check_env

    env = make(scene_name)
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            check_env(env.unwrapped, skip_render_check=True)
        assert not _unexpected(caught)
    finally:
        env.close()


def test_stable_baselines3_checker(scene_name):
    from stable_baselines3.common.env_checker import check_env

    env = make(scene_name)
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            check_env(env, warn=True)
        assert not _unexpected(caught)
    finally:
        env.close()


def test_spaces_and_shapes():
    env = make()
    try:
        assert env.action_space.shape == (12,)
        assert env.observation_space.shape == (go1env.OBS_DIM,)
        assert go1env.OBS_DIM == sum(n for _, n in go1env.OBS_LAYOUT)
        obs, info = env.reset(seed=0)
        assert obs.shape == (go1env.OBS_DIM,) and obs.dtype == np.float32 and isinstance(info, dict)
        assert env.observation_space.contains(obs)
        obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
        assert obs.shape == (go1env.OBS_DIM,) and obs.dtype == np.float32
        assert isinstance(reward, float)
        assert isinstance(terminated, bool) and isinstance(truncated, bool) and isinstance(info, dict)
    finally:
        env.close()


def test_command_appears_in_observation():
    env = make(command_vx_mps=0.8)
    try:
        obs, _ = env.reset(seed=0)
        start = 0
        for name, size in go1env.OBS_LAYOUT:
            if name == "command":
                np.testing.assert_allclose(obs[start: start + size][0], 0.8, rtol=1e-6)
            start += size
    finally:
        env.close()


def _rollout(env: gym.Env, seed: int, n_steps: int) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    obs, _ = env.reset(seed=seed)
    observations, rewards = [obs], []
    for _ in range(n_steps):
        obs, reward, terminated, truncated, _ = env.step(rng.uniform(-1, 1, 12).astype(np.float32))
        observations.append(obs)
        rewards.append(reward)
        if terminated or truncated:
            obs, _ = env.reset()
            observations.append(obs)
    return np.array(observations), np.array(rewards)


def test_deterministic_under_a_seed():
    a, b = make(), make()
    try:
        obs_a, rew_a = _rollout(a, seed=7, n_steps=60)
        obs_b, rew_b = _rollout(b, seed=7, n_steps=60)
        np.testing.assert_array_equal(obs_a, obs_b)
        np.testing.assert_array_equal(rew_a, rew_b)
        # Reseeding the same env reproduces the first rollout too.
        obs_c, rew_c = _rollout(a, seed=7, n_steps=60)
        np.testing.assert_array_equal(obs_a, obs_c)
        np.testing.assert_array_equal(rew_a, rew_c)
    finally:
        a.close()
        b.close()


def test_different_seeds_give_different_starts():
    env = make()
    try:
        o1, _ = env.reset(seed=1)
        o2, _ = env.reset(seed=2)
        assert not np.array_equal(o1, o2)  # initial joint noise differs
    finally:
        env.close()


def test_no_nan_over_random_steps(scene_name):
    env = make(scene_name)
    try:
        obs, rewards = _rollout(env, seed=0, n_steps=300)
        assert np.isfinite(obs).all()
        assert np.isfinite(rewards).all()
    finally:
        env.close()


def test_terminates_when_the_robot_falls():
    # Full-range random actions flail the legs; within a few hundred steps the trunk hits the
    # ground at least once, which must end the episode with a reason.
    env = make()
    try:
        env.reset(seed=0)
        rng = np.random.default_rng(0)
        for _ in range(500):
            _, _, terminated, truncated, info = env.step(np.sign(rng.uniform(-1, 1, 12)).astype(np.float32))
            if terminated:
                assert info.get("failure_reason")
                break
            assert not truncated
        else:
            pytest.fail("500 steps of bang-bang random actions never terminated")
    finally:
        env.close()


@pytest.mark.parametrize("cls", [go1env.RewardConfig, go1env.PushConfig, go1env.EnvConfig], ids=lambda c: c.__name__)
def test_env_config_fields_are_documented(cls):
    import dataclasses

    from go1study import configdoc

    docs = configdoc.field_docs(cls)
    assert list(docs) == [f.name for f in dataclasses.fields(cls)] != []
    assert [name for name, doc in docs.items() if not doc.strip()] == []


def test_render_rgb_array():
    env = gym.make(ENV_ID, render_mode="rgb_array")
    try:
        env.reset(seed=0)
        frame = env.render()
        assert frame.ndim == 3 and frame.shape[2] == 3 and frame.dtype == np.uint8
        assert frame.std() > 5  # not a blank image
    finally:
        env.close()


def test_gait_term_scores_each_foot_against_the_trot_schedule():
    # Standing with all four feet down at phase 0.25: the schedule lifts FL and RR to the full
    # swing height and keeps FR and RL down, so two feet score ~1 and two score ~exp(-h²/σ).
    env = make()
    try:
        env.reset(seed=0)
        for _ in range(25):  # settle onto the feet
            env.step(np.zeros(12, dtype=np.float32))
        u = env.unwrapped
        w = u.config.reward
        u.data.time = 0.25 / w.gait_cadence_hz
        mujoco.mj_forward(u.model, u.data)
        got = u.reward_terms(np.zeros(12))["gait"]
        expected = w.gait * (0.5 + 0.5 * math.exp(-w.swing_height_m ** 2 / w.gait_sigma))
        assert got == pytest.approx(expected, rel=0.1)
        # One foot that never lifts costs a quarter of the term, not a few percent of it.
        assert got < 0.6 * w.gait
    finally:
        env.close()


def test_gait_term_pays_in_full_for_the_grace_after_a_training_push():
    push = go1env.PushConfig(enabled=True, max_force_n=100.0, interval_s=(0.1, 0.1))
    env = make(push=push, reward=go1env.RewardConfig(gait_push_grace_s=1.0))
    try:
        env.reset(seed=0)
        u = env.unwrapped
        w = u.config.reward
        for _ in range(8):  # the first push starts at 0.1 s and lasts 0.2 s
            env.step(np.zeros(12, dtype=np.float32))
        assert u.data.xfrc_applied[u.layout.trunk_body, :2].any(), "no push was applied"
        assert u.reward_terms(np.zeros(12))["gait"] == pytest.approx(w.gait)
    finally:
        env.close()


def applied_pushes(push: go1env.PushConfig, *, seed: int, steps: int = 60) -> list[tuple[float, float]]:
    """(push magnitude, the env's ceiling at that step) for every step with a push acting."""
    env = make(push=push)
    try:
        env.reset(seed=seed)
        u = env.unwrapped
        seen = []
        for _ in range(steps):
            env.step(np.zeros(12, dtype=np.float32))
            f = float(np.linalg.norm(u.data.xfrc_applied[u.layout.trunk_body, :2]))
            if f > 0:
                seen.append((f, u.push_max_force_n()))
        return seen
    finally:
        env.close()


def test_training_pushes_draw_between_the_floor_and_the_ceiling():
    push = go1env.PushConfig(enabled=True, min_force_n=80.0, max_force_n=90.0, interval_s=(0.1, 0.1))
    forces = [f for f, _ in applied_pushes(push, seed=1)]
    assert forces and min(forces) >= 80.0 - 1e-9 and max(forces) <= 90.0 + 1e-9


def test_push_curriculum_ramps_the_largest_push_across_episodes():
    push = go1env.PushConfig(enabled=True, min_force_n=20.0, max_force_n=220.0, ramp_steps=100)
    env = make(push=push)
    try:
        u = env.unwrapped
        env.reset(seed=0)
        assert u.push_max_force_n() == pytest.approx(20.0)
        for _ in range(50):
            env.step(np.zeros(12, dtype=np.float32))
        assert u.push_max_force_n() == pytest.approx(120.0)
        env.reset(seed=1)  # the curriculum's clock survives resets
        assert u.push_max_force_n() == pytest.approx(120.0)
        for _ in range(80):
            _, _, term, trunc, _ = env.step(np.zeros(12, dtype=np.float32))
            if term or trunc:
                env.reset()
        assert u.push_max_force_n() == pytest.approx(220.0)
    finally:
        env.close()


def test_ramped_training_pushes_stay_under_the_current_ceiling():
    push = go1env.PushConfig(enabled=True, max_force_n=300.0, interval_s=(0.1, 0.1), ramp_steps=10_000)
    seen = applied_pushes(push, seed=3)
    assert seen and all(f <= ceiling + 1e-9 for f, ceiling in seen)
    # 60 steps into a 10,000-step ramp the ceiling is at most 300 N * 60 / 10,000 = 1.8 N.
    assert max(f for f, _ in seen) <= 1.8 + 1e-9


def test_alive_bonus_is_added_after_the_clip_while_standing_only():
    rewards = {}
    for alive in (0.0, 1.0):
        env = make(reward=go1env.RewardConfig(alive=alive))
        try:
            env.reset(seed=0)
            rewards[alive] = [env.step(np.zeros(12, dtype=np.float32))[1] for _ in range(5)]
        finally:
            env.close()
    np.testing.assert_allclose(np.array(rewards[1.0]) - np.array(rewards[0.0]), 1.0, atol=1e-9)
    # A heavily negative step is clipped to 0 first, and the bonus comes on top of that clip.
    env = make(reward=go1env.RewardConfig(alive=0.5, pose=-1e6))
    try:
        env.reset(seed=0)
        _, reward, terminated, _, _ = env.step(np.ones(12, dtype=np.float32))
        assert not terminated
        assert reward == pytest.approx(0.5)
    finally:
        env.close()


def test_narrow_tracking_kernel_pays_for_the_last_few_centimetres_per_second():
    # Hold the robot's CoM velocity at 0.44 m/s against the 0.5 m/s command: the wide kernel
    # barely notices (1.4 % of its weight), the narrow one loses a sixth of its weight.
    env = make(reward=go1env.RewardConfig(tracking_fine=1.0, tracking_fine_sigma=0.02))
    try:
        env.reset(seed=0)
        u = env.unwrapped
        w = u.config.reward
        u.data.qvel[:] = 0.0
        u.data.qvel[0] = 0.44
        mujoco.mj_forward(u.model, u.data)
        terms = u.reward_terms(np.zeros(12))
        vx, vy, _ = u.data.sensordata[u._s_com_vel]
        err = (vx - 0.5) ** 2 + vy ** 2
        assert terms["tracking_fine"] == pytest.approx(math.exp(-err / 0.02))
        assert terms["tracking_lin_vel"] == pytest.approx(w.tracking_lin_vel * math.exp(-err / w.tracking_sigma))
        assert terms["tracking_lin_vel"] > 0.98 * w.tracking_lin_vel
        assert terms["tracking_fine"] < 0.9
    finally:
        env.close()
    # Off by default: the term is there but weighs nothing.
    env = make()
    try:
        env.reset(seed=0)
        assert env.unwrapped.reward_terms(np.zeros(12))["tracking_fine"] == 0.0
    finally:
        env.close()


def test_narrow_tracking_kernel_width_must_be_positive():
    with pytest.raises(ValueError, match="tracking_fine_sigma"):
        go1env.RewardConfig(tracking_fine_sigma=0.0)


def test_contact_schedule_term_scores_each_foot_load_against_the_trot():
    # Standing on four loaded feet at phase 0.25: FR and RL are due in stance and score their
    # capped load; FL and RR are due in swing and score one minus it. Hand-computed from the
    # touch sensors, then checked against the schedule's extremes.
    env = make(reward=go1env.RewardConfig(contact_schedule=2.0, contact_force_n=40.0))
    try:
        env.reset(seed=0)
        for _ in range(25):
            env.step(np.zeros(12, dtype=np.float32))
        u = env.unwrapped
        u.data.time = 0.25 / u.config.reward.gait_cadence_hz
        mujoco.mj_forward(u.model, u.data)
        load = np.array([u.data.sensordata[u.layout.sensor(f"foot_force_{leg}")][0] for leg in go1.LEGS])
        assert (load > 5.0).all()  # every foot carries weight
        frac = np.minimum(load / 40.0, 1.0)
        fl, fr, rl, rr = frac
        expected = 2.0 * ((1 - fl) + fr + rl + (1 - rr)) / 4
        got = u.reward_terms(np.zeros(12))["contact_schedule"]
        assert got == pytest.approx(expected, rel=1e-9)
        assert 0.0 < got < 2.0 * 0.9  # two feet on the ground against the schedule cost
    finally:
        env.close()
    env = make()
    try:
        env.reset(seed=0)
        assert env.unwrapped.reward_terms(np.zeros(12))["contact_schedule"] == 0.0  # off by default
    finally:
        env.close()


def test_contact_schedule_force_must_be_positive():
    with pytest.raises(ValueError, match="contact_force_n"):
        go1env.RewardConfig(contact_force_n=0.0)
