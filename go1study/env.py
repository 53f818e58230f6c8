"""The Gymnasium environment ``go1study/Go1Walk-v0``: walk straight along +x.

Control runs at ``1 / control_dt_s`` (50 Hz by default). Each control step sets
12 joint position targets, ``home + action_scale_rad * clip(action, -1, 1)``,
and advances the physics with ``mj_step2`` (finishing the substep whose
positions were computed last time), one ``mujoco.mj_step(model, data, nstep - 1)``
call and ``mj_step1``, with no Python loop over substeps. The trailing
``mj_step1`` brings contacts and sensors up to the present state, so the
observation, reward and failure check see the state that was just reached
(a bare ``mj_step`` leaves them one substep behind). The runner steps the
same way, so a policy sees the same numbers in both.

The observation is proprioception plus the command (52 numbers, see
:data:`OBS_LAYOUT`). The reward is a weighted sum of the terms in
:class:`RewardConfig`, clipped at zero so that staying alive is always worth
something, plus an ``alive`` bonus added after the clip; an episode
terminates on the paper's failure (a robot geom other than a foot touching
the ground), when the trunk tips past 70°, or when the simulation diverges.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import gymnasium as gym
import mujoco
import numpy as np

from go1study import model as go1
from go1study.randomization import DomainRandomization, Randomizer
from go1study.gait import in_stance, trot_reference_heights
from go1study._validate import check_int, check_positive, check_real

#: Observation blocks in order, with their sizes.
OBS_LAYOUT = (
    ("trunk_linvel_local", 3),  # m/s, trunk frame
    ("trunk_angvel_local", 3),  # rad/s, trunk frame
    ("projected_gravity", 3),  # unit vector, trunk frame
    ("heading", 2),  # sin(yaw), cos(yaw)
    ("joint_pos_offset", 12),  # rad, from home
    ("joint_vel", 12),  # rad/s, scaled by 0.1
    ("last_action", 12),
    ("command", 3),  # vx, vy (m/s), yaw rate (rad/s)
    ("gait_clock", 2),  # sin, cos of the trot phase
)
OBS_DIM = sum(n for _, n in OBS_LAYOUT)
#: Std of the training observation noise per block at ``EnvConfig.obs_noise = 1`` (in the
#: observation's units): about a cheap IMU's and joint encoder's errors; none on what the policy
#: itself sets (its last action, the command, the gait clock).
OBS_NOISE_STD = np.repeat(np.array([0.1, 0.2, 0.05, 0.05, 0.01, 0.15, 0.0, 0.0, 0.0], dtype=np.float32),
                          [n for _, n in OBS_LAYOUT])


@dataclass(frozen=True)
class RewardConfig:
    """Weights of the reward terms (0 disables a term). The total is clipped at >= 0."""

    tracking_lin_vel: float = 1.5
    """exp(-|v_xy - v_cmd|^2 / tracking_sigma): world-frame CoM velocity against the command."""
    tracking_sigma: float = 0.25
    """Width (m²/s²) of the velocity tracking kernel."""
    tracking_fine: float = 0.0
    """exp(-|v_xy - v_cmd|^2 / tracking_fine_sigma): a second, narrow velocity kernel. The wide one
    gets a standing robot moving but pays almost nothing for the last few cm/s (0.44 m/s against
    0.5 costs 1.4 % of it); this one pays for them (0 disables)."""
    tracking_fine_sigma: float = 0.02
    """Width (m²/s²) of the narrow velocity kernel (0.02 m²/s² ≈ (0.14 m/s)²)."""
    tracking_yaw_rate: float = 0.5
    """exp(-(w_z - w_cmd)^2 / 0.25)."""
    heading: float = -1.0
    """yaw^2: keeps the walk pointed along +x."""
    lin_vel_z: float = -2.0
    """v_z^2 of the trunk."""
    ang_vel_xy: float = -0.05
    """Roll and pitch rates squared."""
    orientation: float = -5.0
    """Squared horizontal part of gravity in the trunk frame (0 when level)."""
    height: float = -10.0
    """(trunk height above mean foot height - home value)^2, in m²."""
    torques: float = -1e-4
    """Sum of squared actuator torques (N²·m²)."""
    action_rate: float = -0.01
    """Sum of squared changes of the action between control steps."""
    pose: float = -0.05
    """Sum of squared joint offsets from home (rad²)."""
    gait: float = 0.75
    """mean over feet of exp(-(h - h_ref)^2 / gait_sigma): each foot's clearance against a trot schedule.

    Scored per foot, so a foot that never lifts (a three-legged gait) loses a
    quarter of the term instead of a few percent of it."""
    gait_sigma: float = 0.001
    """Width (m²) of each foot's gait kernel (0.001 m² ≈ (3 cm)²)."""
    gait_cadence_hz: float = 2.0
    """Trot frequency of the schedule and of the observation's clock (Hz)."""
    swing_height_m: float = 0.06
    """Peak foot clearance of the schedule (m)."""
    contact_schedule: float = 0.0
    """mean over feet of how well each foot's load follows the trot schedule: min(load /
    contact_force_n, 1) in the stance half, one minus it in the swing half (the MPC's
    ``contact_schedule`` residual as a reward; 0 disables). Foot heights alone pay almost in full
    for a foot that shuffles a centimetre off the ground; the touch sensors tell stance from swing."""
    contact_force_n: float = 40.0
    """Foot load (N) that counts as full stance in ``contact_schedule`` (about a third of the
    robot's weight on one foot)."""
    gait_push_grace_s: float = 0.0
    """For this long after a training push starts, the gait term pays in full, so recovery steps
    off the trot schedule are not penalized (s; 0 disables). Off in ``rl.tuned()`` (variants:
    ``data/ablations/ppo_recipe.csv``)."""
    termination: float = -2.0
    """Added once when an episode terminates on failure (not clipped)."""
    alive: float = 0.0
    """Added every step the robot has not failed, after the clip at zero: while it recovers from a
    push every other term is clipped away, and this is what still says that staying up pays."""

    def __post_init__(self):
        for f in dataclasses.fields(self):
            check_real(f"RewardConfig.{f.name}", getattr(self, f.name))
        check_positive("RewardConfig.tracking_sigma", self.tracking_sigma)
        check_positive("RewardConfig.tracking_fine_sigma", self.tracking_fine_sigma)
        check_positive("RewardConfig.gait_sigma", self.gait_sigma)
        check_positive("RewardConfig.gait_cadence_hz", self.gait_cadence_hz)
        check_positive("RewardConfig.contact_force_n", self.contact_force_n)
        check_real("RewardConfig.swing_height_m", self.swing_height_m, min_value=0.0, max_value=0.2)
        check_real("RewardConfig.gait_push_grace_s", self.gait_push_grace_s, min_value=0.0)


@dataclass(frozen=True)
class PushConfig:
    """Random pushes during training (robustness); off by default."""

    enabled: bool = False
    """Apply random horizontal pushes to the trunk."""
    max_force_n: float = 150.0
    """Largest push magnitude (N); each push draws uniformly from [min_force_n, max_force_n]."""
    min_force_n: float = 0.0
    """Smallest push magnitude (N). ``rl.tuned()`` uses 100 N, so that most training pushes are as
    hard as the 150 N test push (variants: ``data/ablations/ppo_recipe.csv``)."""
    duration_s: float = 0.2
    """Length of each push (s)."""
    interval_s: tuple[float, float] = (2.0, 5.0)
    """Time between pushes, drawn uniformly from this range (s)."""
    ramp_steps: int = 0
    """Curriculum: over each env's first ``ramp_steps`` control steps (counted across episodes), the
    largest push grows linearly from ``min_force_n`` to ``max_force_n``, so the policy learns to walk
    before it is shoved hard (0: full range from the start). ``rl.tuned()`` does not ramp (variants:
    ``data/ablations/ppo_recipe.csv``)."""

    def __post_init__(self):
        check_real("PushConfig.max_force_n", self.max_force_n, min_value=0.0)
        check_real("PushConfig.min_force_n", self.min_force_n, min_value=0.0, max_value=self.max_force_n)
        check_positive("PushConfig.duration_s", self.duration_s)
        check_int("PushConfig.ramp_steps", self.ramp_steps, min_value=0)
        lo, hi = self.interval_s
        check_positive("PushConfig.interval_s[0]", lo)
        check_real("PushConfig.interval_s[1]", hi, min_value=lo)


@dataclass(frozen=True)
class EnvConfig:
    """Everything that defines ``Go1Walk-v0``. Build variants with ``dataclasses.replace``."""

    scene: go1.SceneConfig = field(default_factory=go1.SceneConfig)
    """The ground (see :func:`go1study.model.scene`)."""
    model: go1.ModelConfig = field(default_factory=go1.ModelConfig)
    """Physics step, servo gains and torque limits."""
    control_dt_s: float = 0.02
    """Control period (s): 50 Hz; must be a multiple of the physics step."""
    command_vx_mps: float = 0.5
    """Commanded forward velocity along world +x (m/s)."""
    action_scale_rad: float = 0.5
    """Joint target offset per unit action (rad)."""
    episode_s: float = 20.0
    """Episode length before truncation (s)."""
    init_joint_noise_rad: float = 0.05
    """Uniform noise on the initial joint angles (rad)."""
    obs_noise: float = 0.0
    """Gaussian noise on the observations the env returns, as a multiple of :data:`OBS_NOISE_STD`
    (0: none). A training-time perturbation: the runner's policy controller sees the true state."""
    reward: RewardConfig = field(default_factory=RewardConfig)
    """Weights of the reward terms."""
    push: PushConfig = field(default_factory=PushConfig)
    """Random pushes during training (off by default)."""
    randomization: DomainRandomization = field(default_factory=DomainRandomization)
    """Per-episode physics and ground drawn at every reset (off by default; :func:`go1study.rl.randomized`)."""

    def __post_init__(self):
        if not isinstance(self.scene, go1.SceneConfig):
            raise TypeError(f"EnvConfig.scene must be a SceneConfig (see go1study.model.scene), got {self.scene!r}")
        if not isinstance(self.model, go1.ModelConfig):
            raise TypeError(f"EnvConfig.model must be a ModelConfig, got {self.model!r}")
        check_positive("EnvConfig.control_dt_s", self.control_dt_s)
        ratio = self.control_dt_s / self.model.timestep_s
        if abs(ratio - round(ratio)) > 1e-6 or round(ratio) < 1:
            raise ValueError(
                f"EnvConfig.control_dt_s must be a positive multiple of the physics step "
                f"{self.model.timestep_s} s, got {self.control_dt_s}"
            )
        check_real("EnvConfig.command_vx_mps", self.command_vx_mps, min_value=-2.0, max_value=2.0)
        check_positive("EnvConfig.action_scale_rad", self.action_scale_rad)
        check_positive("EnvConfig.episode_s", self.episode_s)
        check_real("EnvConfig.init_joint_noise_rad", self.init_joint_noise_rad, min_value=0.0, max_value=0.5)
        check_real("EnvConfig.obs_noise", self.obs_noise, min_value=0.0, max_value=10.0)
        if not isinstance(self.randomization, DomainRandomization):
            raise TypeError(f"EnvConfig.randomization must be a DomainRandomization, got {self.randomization!r}")

    @property
    def n_substeps(self) -> int:
        return int(round(self.control_dt_s / self.model.timestep_s))


def default_config() -> EnvConfig:
    """The env's default configuration (flat ground, 0.5 m/s, 50 Hz)."""
    return EnvConfig()


class Observer:
    """Builds the policy observation (float32, shape ``(OBS_DIM,)``) from a simulation state.

    Shared by the env and by the PPO controller in the runner, so that the
    policy sees exactly the same numbers in both. Indices are looked up once.
    """

    def __init__(self, layout: go1.Layout):
        self.trunk = layout.trunk_body
        self.vel = layout.sensor("trunk_vel_local")
        self.gyro = layout.sensor("imu_gyro")
        self.qpos = layout.joint_qpos_slice
        self.dof = layout.joint_dof_slice
        self.buf = np.zeros(OBS_DIM, dtype=np.float32)

    def __call__(self, data: mujoco.MjData, *, last_action: np.ndarray, command: np.ndarray,
                 phase: float) -> np.ndarray:
        b, sd = self.buf, data.sensordata
        xmat = data.xmat[self.trunk]
        b[0:3] = sd[self.vel]
        b[3:6] = sd[self.gyro]
        b[6:9] = -xmat[6:9]  # gravity (0, 0, -1) expressed in the trunk frame
        yaw = math.atan2(xmat[3], xmat[0])
        b[9], b[10] = math.sin(yaw), math.cos(yaw)
        b[11:23] = data.qpos[self.qpos]
        b[11:23] -= _HOME32
        b[23:35] = data.qvel[self.dof]
        b[23:35] *= 0.1
        b[35:47] = last_action
        b[47:50] = command
        angle = 2 * math.pi * phase
        b[50], b[51] = math.sin(angle), math.cos(angle)
        return b.copy()


_HOME32 = go1.HOME_JOINTS.astype(np.float32)
_INSTABILITY = (mujoco.mjtWarning.mjWARN_BADQACC, mujoco.mjtWarning.mjWARN_BADQVEL, mujoco.mjtWarning.mjWARN_BADQPOS)


class Go1WalkEnv(gym.Env):
    """Walk the Go1 straight along +x at a commanded velocity.

    Args:
        config: an :class:`EnvConfig`; defaults to :func:`default_config`.
        render_mode: ``"rgb_array"`` for offscreen frames, or None.
        **overrides: fields of :class:`EnvConfig` to replace (``gym.make`` passes them).
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 50}

    def __init__(self, config: EnvConfig | None = None, render_mode: str | None = None, **overrides):
        config = default_config() if config is None else config
        if not isinstance(config, EnvConfig):
            raise TypeError(f"config must be an EnvConfig, got {config!r}")
        if overrides:
            config = dataclasses.replace(config, **overrides)
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode must be None or 'rgb_array', got {render_mode!r}")
        self.config = config
        self.render_mode = render_mode
        self.model = go1.make_model(config.scene, config.model)
        self.data = mujoco.MjData(self.model)
        self.layout = go1.Layout(self.model)
        self._observer = Observer(self.layout)
        lay = self.layout
        self._trunk = lay.trunk_body
        self._s_com_vel = lay.sensor("com_vel")
        self._s_gyro = lay.sensor("imu_gyro")
        self._s_feet = [lay.sensor(f"foot_pos_{leg}") for leg in go1.LEGS]
        self._feet_z_idx = np.array([sl.start + 2 for sl in self._s_feet])
        self._foot_force_idx = np.array([lay.sensor(f"foot_force_{leg}").start for leg in go1.LEGS])
        self._uneven = config.scene.name == "uneven"
        self._nstep = config.n_substeps
        self._action_scale = config.action_scale_rad
        # Reference trunk height above the feet: the noise-free home pose.
        go1.reset_to_home(self.model, self.data)
        self._home_height = self._trunk_height_above_feet()
        self.action_space = gym.spaces.Box(-1.0, 1.0, shape=(12,), dtype=np.float32)
        self.observation_space = gym.spaces.Box(-np.inf, np.inf, shape=(OBS_DIM,), dtype=np.float32)
        self._command = np.array([config.command_vx_mps, 0.0, 0.0])
        self._last_action = np.zeros(12)
        self._max_steps = int(round(config.episode_s / config.control_dt_s))
        self._renderer = None
        # Draws change this env's own model at every reset (after the nominal home height above).
        self._randomizer = Randomizer(self.model, config.randomization, config.scene) \
            if config.randomization.enabled else None
        self.drawn: dict = {}
        self._steps = 0
        self._lifetime_steps = 0  # control steps over all episodes (the push curriculum's clock)
        self._next_push_t = np.inf
        self._push_end_t = -np.inf
        self._push_start_t = -np.inf

    # ------------------------------------------------------------------
    @property
    def phase(self) -> float:
        return (self.data.time * self.config.reward.gait_cadence_hz) % 1.0

    def _obs(self) -> np.ndarray:
        obs = self._observer(self.data, last_action=self._last_action, command=self._command, phase=self.phase)
        if self.config.obs_noise > 0:
            obs += self.config.obs_noise * OBS_NOISE_STD * self.np_random.standard_normal(OBS_DIM)
        return obs

    def _schedule_push(self):
        lo, hi = self.config.push.interval_s
        self._next_push_t = self.data.time + self.np_random.uniform(lo, hi)

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        m, d = self.model, self.data
        if self._randomizer is not None:
            self.drawn = self._randomizer.apply(self.np_random)
        go1.reset_to_home(m, d)
        noise = self.config.init_joint_noise_rad
        if noise > 0:
            d.qpos[self.layout.joint_qpos] += self.np_random.uniform(-noise, noise, 12)
        d.ctrl[:] = go1.HOME_JOINTS
        mujoco.mj_forward(m, d)
        self._last_action = np.zeros(12)
        self._steps = 0
        d.xfrc_applied[:] = 0.0
        self._push_end_t = -np.inf
        self._push_start_t = -np.inf
        if self.config.push.enabled:
            self._schedule_push()
        else:
            self._next_push_t = np.inf
        return self._obs(), {}

    def _trunk_height_above_feet(self) -> float:
        d = self.data
        return float(d.xpos[self._trunk, 2] - d.sensordata[self._feet_z_idx].mean())

    def _apply_random_push(self):
        d, cfg, t = self.data, self.config.push, self.data.time
        trunk = self.layout.trunk_body
        if t >= self._next_push_t:
            angle = self.np_random.uniform(0, 2 * np.pi)
            mag = self.np_random.uniform(cfg.min_force_n, self.push_max_force_n())
            d.xfrc_applied[trunk, :3] = [mag * np.cos(angle), mag * np.sin(angle), 0.0]
            self._push_end_t = t + cfg.duration_s
            self._push_start_t = t
            self._schedule_push()
        elif t >= self._push_end_t:
            d.xfrc_applied[trunk, :3] = 0.0

    def push_max_force_n(self) -> float:
        """The largest training push now (N): ``max_force_n``, or less while the curriculum ramps."""
        cfg = self.config.push
        if cfg.ramp_steps <= 0 or self._lifetime_steps >= cfg.ramp_steps:
            return cfg.max_force_n
        return cfg.min_force_n + (cfg.max_force_n - cfg.min_force_n) * self._lifetime_steps / cfg.ramp_steps

    def step(self, action):
        m, d, cfg = self.model, self.data, self.config
        action = np.clip(np.asarray(action, dtype=np.float64).reshape(12), -1.0, 1.0)
        d.ctrl[:] = go1.HOME_JOINTS + self._action_scale * action
        if cfg.push.enabled:
            self._apply_random_push()
        mujoco.mj_step2(m, d)
        if self._nstep > 1:
            mujoco.mj_step(m, d, nstep=self._nstep - 1)
        mujoco.mj_step1(m, d)
        self._steps += 1
        self._lifetime_steps += 1

        info = {}
        w = d.warning
        diverged = (w[_INSTABILITY[0]].number + w[_INSTABILITY[1]].number + w[_INSTABILITY[2]].number > 0
                    or not math.isfinite(d.qpos[2] + d.qvel.sum()))
        if diverged:
            info["failure_reason"] = "diverged"
            obs = np.nan_to_num(self._obs(), nan=0.0, posinf=0.0, neginf=0.0)
            self._last_action = action
            return obs, float(cfg.reward.termination), True, False, info

        terms = self.reward_terms(action)
        reward = max(0.0, sum(terms.values()))
        contact = go1.non_foot_ground_contact(self.layout, d)
        tipped = d.xmat[self._trunk, 8] < 0.34  # trunk z-axis more than ~70° from vertical
        terminated = contact is not None or bool(tipped)
        if terminated:
            reward += cfg.reward.termination
            info["failure_reason"] = contact or "tipped over"
        else:
            reward += cfg.reward.alive
        truncated = self._steps >= self._max_steps
        self._last_action = action
        info["reward_terms"] = terms
        return self._obs(), float(reward), terminated, truncated, info

    def reward_terms(self, action: np.ndarray) -> dict[str, float]:
        """Each weighted reward term for the current state and ``action`` (before clipping)."""
        w, d = self.config.reward, self.data
        sd = d.sensordata
        vx, vy, vz = sd[self._s_com_vel]
        wx, wy, wz = sd[self._s_gyro]
        xmat = d.xmat[self._trunk]
        yaw = math.atan2(xmat[3], xmat[0])
        err = (vx - self._command[0]) ** 2 + (vy - self._command[1]) ** 2
        feet_z = sd[self._feet_z_idx]
        if self._uneven:
            feet_z = feet_z - [go1.terrain_height(self.model, *sd[s][:2]) for s in self._s_feet]
        ref = trot_reference_heights(self.phase, w.swing_height_m)
        gait_err = feet_z - go1.FOOT_RADIUS_M - ref
        height = d.xpos[self._trunk, 2] - feet_z.mean() - self._home_height
        da = action - self._last_action
        dq = d.qpos[self.layout.joint_qpos_slice] - go1.HOME_JOINTS
        tau = d.actuator_force
        in_grace = d.time - self._push_start_t < w.gait_push_grace_s
        gait_score = 1.0 if in_grace else float(np.exp(-(gait_err * gait_err) / w.gait_sigma).mean())
        load = np.minimum(sd[self._foot_force_idx] / w.contact_force_n, 1.0)
        contact_score = float(np.where(in_stance(self.phase), load, 1.0 - load).mean())
        return {
            "tracking_lin_vel": w.tracking_lin_vel * math.exp(-err / w.tracking_sigma),
            "tracking_fine": w.tracking_fine * math.exp(-err / w.tracking_fine_sigma),
            "tracking_yaw_rate": w.tracking_yaw_rate * math.exp(-((wz - self._command[2]) ** 2) / 0.25),
            "heading": w.heading * yaw * yaw,
            "lin_vel_z": w.lin_vel_z * vz * vz,
            "ang_vel_xy": w.ang_vel_xy * (wx * wx + wy * wy),
            "orientation": w.orientation * (xmat[6] ** 2 + xmat[7] ** 2),
            "height": w.height * height * height,
            "torques": w.torques * float(tau @ tau),
            "action_rate": w.action_rate * float(da @ da),
            "pose": w.pose * float(dq @ dq),
            "gait": w.gait * gait_score,
            "contact_schedule": w.contact_schedule * contact_score,
        }

    def render(self):
        if self.render_mode != "rgb_array":
            return None
        from go1study.render import DEFAULT_CAMERA

        if self._renderer is None:
            self._renderer = mujoco.Renderer(self.model, height=240, width=320)
        self._renderer.update_scene(self.data, camera=DEFAULT_CAMERA)
        return self._renderer.render()

    def close(self):
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
