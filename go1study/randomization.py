"""Domain randomization: every training episode draws the robot's and the ground's physics anew.

The paper ends by proposing domain randomization for RL's weak generalization to new ground;
:func:`go1study.rl.randomized` is that recipe. :class:`DomainRandomization` states each range and
why it is that wide; :class:`Randomizer` applies one draw to an env's own compiled model at reset
(from the nominal values it saved, so draws never accumulate). The evaluation grounds are never
drawn: training heightfields come from seeds of their own (:data:`TRAINING_TERRAIN_SEEDS`).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import mujoco
import numpy as np

from go1study import model as go1
from go1study import terrain
from go1study._validate import check_int, check_real

#: Heightfield seeds the randomized recipe trains on: disjoint from every ground a trial walks on
#: (the terrain experiment's field 0, the reliability study's fields of the trial seeds 0–9999).
TRAINING_TERRAIN_SEEDS = range(10_000, 20_000)


def _check_range(name: str, value, *, min_value: float, max_value: float) -> tuple[float, float]:
    if not isinstance(value, (tuple, list)) or len(value) != 2:
        raise TypeError(f"{name} must be a (low, high) pair, got {value!r}")
    lo = check_real(f"{name}[0]", value[0], min_value=min_value, max_value=max_value)
    hi = check_real(f"{name}[1]", value[1], min_value=lo, max_value=max_value)
    return float(lo), float(hi)


@dataclass(frozen=True)
class DomainRandomization:
    """Per-episode ranges of the physics a randomized policy trains on (all drawn uniformly).

    Off by default; :func:`go1study.rl.randomized` turns it on. Each range is centred on or
    spans the study's model, wide enough to cover what differs between this simulation, the
    paper's and a real Go1, and no wider: every extra unit of range is training spent on robots
    the evaluation never meets.
    """

    enabled: bool = False
    """Draw the ranges below at every reset (False: the nominal model, as ``Go1Walk-v0``)."""
    foot_friction: tuple[float, float] = (0.15, 1.0)
    """Sliding friction of the feet (they win every contact): below the slippery scene's 0.2 to
    rubber on dry concrete; the default ground is 0.6."""
    trunk_mass_kg: tuple[float, float] = (-1.0, 2.0)
    """Mass added to the trunk (kg): down to the paper's 12.0 kg robot from this model's 12.74,
    up to a small payload."""
    com_offset_m: float = 0.03
    """Largest shift of the trunk's centre of mass along x and y (m): battery and payload placement."""
    motor_strength: tuple[float, float] = (0.85, 1.15)
    """Scale of every motor's torque limit: motor-to-motor spread and battery level."""
    kp_scale: tuple[float, float] = (0.85, 1.15)
    """Scale of the servo stiffness (50 N·m/rad nominal): firmware and cable differences."""
    kv_scale: tuple[float, float] = (0.7, 1.3)
    """Scale of the servo damping (1 N·m·s/rad nominal), less well known than the stiffness."""
    terrain_fraction: float = 0.5
    """Share of episodes on a heightfield; the rest are flat. Needs the ``uneven`` scene."""
    terrain_amplitude_m: tuple[float, float] = (0.01, 0.08)
    """Peak-to-valley height of an episode's heightfield (m): past the 0.05 m of the test ground."""

    def __post_init__(self):
        if not isinstance(self.enabled, bool):
            raise TypeError(f"DomainRandomization.enabled must be a bool, got {self.enabled!r}")
        ranges = {"foot_friction": (0.01, 5.0), "trunk_mass_kg": (-5.0, 10.0), "motor_strength": (0.1, 3.0),
                  "kp_scale": (0.1, 3.0), "kv_scale": (0.0, 5.0), "terrain_amplitude_m": (0.0, 0.3)}
        for name, (lo, hi) in ranges.items():
            object.__setattr__(self, name, _check_range(f"DomainRandomization.{name}", getattr(self, name),
                                                        min_value=lo, max_value=hi))
        check_real("DomainRandomization.com_offset_m", self.com_offset_m, min_value=0.0, max_value=0.1)
        check_real("DomainRandomization.terrain_fraction", self.terrain_fraction, min_value=0.0, max_value=1.0)


def from_dict(d: dict | None) -> DomainRandomization:
    """Rebuild from :func:`go1study.io.config_to_dict` output; None (a config saved before the
    field existed) is the default, off."""
    return DomainRandomization(**(d or {}))


class Randomizer:
    """Applies draws of ``cfg`` to one compiled env model in place.

    Args:
        model: the env's own model (changed in place at every :meth:`apply`).
        cfg: the ranges.
        scene_cfg: the scene the model was built from (its heightfield's layout, for new fields).
    """

    def __init__(self, model: mujoco.MjModel, cfg: DomainRandomization, scene_cfg: go1.SceneConfig):
        if cfg.terrain_fraction > 0 and scene_cfg.name != "uneven":
            raise ValueError(f"DomainRandomization.terrain_fraction={cfg.terrain_fraction} needs the 'uneven' scene "
                             f"(it has the heightfield to redraw), got scene {scene_cfg.name!r}: set "
                             "EnvConfig.scene=go1study.model.scene('uneven') or terrain_fraction=0")
        self.model, self.cfg, self.scene_cfg = model, cfg, scene_cfg
        lay = go1.Layout(model)
        self._feet = np.array([mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, g) for g in go1.FOOT_GEOMS])
        self._trunk = lay.trunk_body
        self._nominal = {name: getattr(model, name).copy() for name in
                         ("geom_friction", "body_mass", "body_ipos", "actuator_forcerange", "actuator_gainprm",
                          "actuator_biasprm")}
        self._hfield = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_HFIELD, terrain.TERRAIN_NAME)
        self._data = mujoco.MjData(model)

    def apply(self, rng: np.random.Generator) -> dict:
        """Draw one robot and ground into the model; returns what was drawn (for the episode's info)."""
        m, c, nom = self.model, self.cfg, self._nominal
        for name, value in nom.items():
            getattr(m, name)[:] = value
        drawn = {"foot_friction": float(rng.uniform(*c.foot_friction)),
                 "trunk_mass_kg": float(rng.uniform(*c.trunk_mass_kg)),
                 "com_offset_m": [float(x) for x in rng.uniform(-c.com_offset_m, c.com_offset_m, 2)],
                 "motor_strength": float(rng.uniform(*c.motor_strength)), "kp_scale": float(rng.uniform(*c.kp_scale)),
                 "kv_scale": float(rng.uniform(*c.kv_scale))}
        m.geom_friction[self._feet, 0] = drawn["foot_friction"]
        m.body_mass[self._trunk] += drawn["trunk_mass_kg"]
        m.body_ipos[self._trunk, :2] += drawn["com_offset_m"]
        m.actuator_forcerange[:] *= drawn["motor_strength"]
        # Position servos: force = kp * (target - q) - kv * qdot, as gain kp and biases -kp, -kv.
        kp, kv = nom["actuator_gainprm"][:, 0] * drawn["kp_scale"], -nom["actuator_biasprm"][:, 2] * drawn["kv_scale"]
        m.actuator_gainprm[:, 0], m.actuator_biasprm[:, 1], m.actuator_biasprm[:, 2] = kp, -kp, -kv
        if self._hfield >= 0:
            on_terrain = rng.uniform() < c.terrain_fraction
            drawn["terrain_seed"] = int(rng.integers(TRAINING_TERRAIN_SEEDS.start, TRAINING_TERRAIN_SEEDS.stop)) \
                if on_terrain else -1
            drawn["terrain_amplitude_m"] = float(rng.uniform(*c.terrain_amplitude_m)) if on_terrain else 0.0
            self._set_terrain(drawn["terrain_seed"], drawn["terrain_amplitude_m"])
        mujoco.mj_setConst(m, self._data)  # the subtree masses the centre-of-mass sensors divide by
        return drawn

    def _set_terrain(self, seed: int, amplitude_m: float) -> None:
        m, h = self.model, self._hfield
        nrow, ncol, adr = m.hfield_nrow[h], m.hfield_ncol[h], m.hfield_adr[h]
        if seed >= 0:
            cfg = dataclasses.replace(self.scene_cfg, terrain_seed=check_int("terrain_seed", seed, min_value=0))
            m.hfield_data[adr:adr + nrow * ncol] = terrain.terrain_data(cfg, nrow, ncol).ravel()
        else:  # flat: the ground does not depend on the episodes before
            m.hfield_data[adr:adr + nrow * ncol] = 0.0
        m.hfield_size[h, 2] = max(amplitude_m, 1e-4)
