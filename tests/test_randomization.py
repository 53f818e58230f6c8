"""Domain randomization: draws within their ranges, from the nominal model every time, seeded, and
the training heightfields apart from every ground a trial walks on."""

from __future__ import annotations

import dataclasses
import json

import mujoco
import numpy as np
import pytest

from go1study import batchenv, rl, terrain
from go1study import env as go1env
from go1study import model as go1
from go1study.io import config_to_dict, env_config_from_dict
from go1study.randomization import TRAINING_TERRAIN_SEEDS, DomainRandomization, Randomizer

ON = DomainRandomization(enabled=True)


@pytest.fixture(scope="module")
def env():
    e = go1env.Go1WalkEnv(rl.randomized().env)
    yield e
    e.close()


def _nominal():
    return go1.make_model("uneven")


def test_each_reset_draws_within_the_ranges_from_the_nominal_model(env):
    nominal = _nominal()
    trunk, feet = env.layout.trunk_body, [mujoco.mj_name2id(nominal, mujoco.mjtObj.mjOBJ_GEOM, g) for g in go1.FOOT_GEOMS]
    masses = []
    for seed in range(12):
        env.reset(seed=seed)
        m, drawn = env.model, env.drawn
        assert ON.foot_friction[0] <= m.geom_friction[feet[0], 0] <= ON.foot_friction[1]
        assert np.all(m.geom_friction[feet, 0] == drawn["foot_friction"])
        assert m.body_mass[trunk] == pytest.approx(nominal.body_mass[trunk] + drawn["trunk_mass_kg"])
        assert np.abs(m.body_ipos[trunk, :2] - nominal.body_ipos[trunk, :2]).max() <= ON.com_offset_m + 1e-12
        ratio = m.actuator_forcerange[:, 1] / nominal.actuator_forcerange[:, 1]
        assert np.allclose(ratio, drawn["motor_strength"]) and ON.motor_strength[0] <= ratio[0] <= ON.motor_strength[1]
        kp = m.actuator_gainprm[:, 0]
        assert np.allclose(kp, 50.0 * drawn["kp_scale"]) and np.allclose(m.actuator_biasprm[:, 1], -kp)
        assert np.allclose(m.actuator_biasprm[:, 2], -1.0 * drawn["kv_scale"])
        # The subtree masses (which the centre-of-mass velocity sensor divides by) follow the new mass.
        assert m.body_subtreemass[0] == pytest.approx(nominal.body_subtreemass[0] + drawn["trunk_mass_kg"])
        masses.append(m.body_mass[trunk])
    # Draws do not accumulate: every mass lies within the range around the nominal, and they differ.
    assert np.ptp(masses) > 0.5 and max(masses) <= nominal.body_mass[trunk] + ON.trunk_mass_kg[1]


def test_the_same_seed_draws_the_same_robot_and_ground(env):
    env.reset(seed=7)
    first, field = dict(env.drawn), env.model.hfield_data.copy()
    env.reset(seed=8)
    env.reset(seed=7)
    assert env.drawn == first
    assert np.array_equal(env.model.hfield_data, field)


def test_terrain_episodes_use_training_fields_only_and_flat_episodes_flatten_the_field(env):
    kinds = set()
    hid = mujoco.mj_name2id(env.model, mujoco.mjtObj.mjOBJ_HFIELD, terrain.TERRAIN_NAME)
    for seed in range(20):
        env.reset(seed=seed)
        d, m = env.drawn, env.model
        if d["terrain_seed"] < 0:
            kinds.add("flat")
            assert m.hfield_size[hid, 2] == pytest.approx(1e-4) and not m.hfield_data.any()
        else:
            kinds.add("terrain")
            assert d["terrain_seed"] in TRAINING_TERRAIN_SEEDS
            assert m.hfield_size[hid, 2] == pytest.approx(d["terrain_amplitude_m"])
            cfg = dataclasses.replace(rl.randomized().env.scene, terrain_seed=d["terrain_seed"])
            want = terrain.terrain_data(cfg, m.hfield_nrow[hid], m.hfield_ncol[hid]).ravel()
            assert np.array_equal(m.hfield_data[m.hfield_adr[hid]:m.hfield_adr[hid] + want.size], want.astype(np.float32))
    assert kinds == {"flat", "terrain"}  # half and half: 20 resets see both
    # No ground a trial walks on is a training field: the trial seeds (0-9999) and field 0.
    assert TRAINING_TERRAIN_SEEDS.start >= 10_000


def test_a_randomized_env_walks_and_observes_finite_values(env):
    obs, _ = env.reset(seed=3)
    for _ in range(25):
        obs, reward, terminated, truncated, _ = env.step(np.zeros(12, dtype=np.float32))
        assert np.all(np.isfinite(obs)) and np.isfinite(reward)
        if terminated or truncated:
            break


def test_off_by_default_and_the_default_env_is_untouched():
    assert not go1env.default_config().randomization.enabled
    e = go1env.Go1WalkEnv()
    before = e.model.body_mass.copy()
    e.reset(seed=0)
    assert e.drawn == {} and np.array_equal(e.model.body_mass, before)


def test_config_round_trips_and_old_configs_read_as_off():
    cfg = rl.randomized().env
    d = json.loads(json.dumps(config_to_dict(cfg)))
    assert env_config_from_dict(d) == cfg
    del d["randomization"]  # a policy saved before the field existed
    assert not env_config_from_dict(d).randomization.enabled


def test_terrain_draws_need_the_uneven_scene():
    with pytest.raises(ValueError, match="terrain_fraction=0.5 needs the 'uneven' scene"):
        Randomizer(go1.make_model("flat"), ON, go1.scene("flat"))
    Randomizer(go1.make_model("flat"), dataclasses.replace(ON, terrain_fraction=0.0), go1.scene("flat"))


def test_the_batched_env_refuses_randomization_and_says_what_to_use():
    with pytest.raises(ValueError, match="vec_env='workers'"):
        batchenv.BatchedVecEnv(2, rl.randomized().env)


@pytest.mark.parametrize("field, value, match", [
    ("foot_friction", (0.5, 0.2), r"foot_friction\[1\]"),
    ("trunk_mass_kg", 1.0, "trunk_mass_kg must be a \\(low, high\\) pair"),
    ("com_offset_m", -0.01, "com_offset_m"),
    ("terrain_fraction", 1.5, "terrain_fraction"),
    ("enabled", "yes", "enabled must be a bool"),
])
def test_bad_ranges_name_the_field(field, value, match):
    with pytest.raises((ValueError, TypeError), match=match):
        DomainRandomization(**{field: value})


def test_randomized_preset_trains_the_study_recipe_on_drawn_physics():
    cfg, base = rl.randomized(), rl.tuned()
    assert cfg.vec_env == "workers" and cfg.env.scene.name == "uneven" and cfg.env.randomization.enabled
    assert cfg.env.reward == base.env.reward and cfg.env.push == base.env.push
    assert dataclasses.replace(cfg, env=base.env, vec_env=base.vec_env, rollouts=base.rollouts) == base
