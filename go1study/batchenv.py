"""``Go1Walk-v0`` for many envs at once: their physics in one C call per control step.

:class:`BatchedVecEnv` is a stable-baselines3 ``VecEnv`` with the semantics of
:class:`go1study.env.Go1WalkEnv` (the same observation, reward terms, trot clock, training pushes,
terminations, truncation and resets, seeded the same way) whose envs step together: one persistent
``mujoco.rollout.Rollout`` advances every env by one control period (the joint targets and the
push forces are its controls), and a second one-step rollout, in a copy of the model that only
detects the failure contacts and barely solves, evaluates the sensors at the states reached (what
the env's trailing ``mj_step1`` gives it). Observations, rewards, terminations and resets are numpy
over all envs; Python loops only over the envs that start a push or reset on a step.

The physics is the env's except for the constraint solver's warm start at the start of each
control period, which the rollout cannot hand back: it is estimated from the last substep's change
of velocity. The solver stops at its tolerance from either start, so velocities agree to about
1e-6 after a control step and drift apart slowly, as two runs of a chaotic system do
(``tests/test_batchenv.py`` compares the two side by side; given the env's own warm start, the
rollout reproduces its step bit for bit).

One batch per process runs on one thread: :func:`make` splits the envs over one process per core
(:class:`go1study.vecenv.WorkerVecEnv`), since two threads in one ``Rollout`` of this size lose
most of the second core. ``benchmarks/bench_env.py`` times one batch against raw ``mj_step``
doing the same physics; the sensing step and numpy cost about a quarter on top of the physics.
"""

from __future__ import annotations

import copy

import mujoco
import numpy as np
from gymnasium import spaces
from gymnasium.utils import seeding
from mujoco import rollout as mj_rollout
from stable_baselines3.common.vec_env.base_vec_env import VecEnv

from go1study import env as go1env
from go1study import model as go1
from go1study import terrain
from go1study._validate import check_int
from go1study.gait import TROT_OFFSETS

_STATE = mujoco.mjtState.mjSTATE_FULLPHYSICS
_CONTROL = mujoco.mjtState.mjSTATE_CTRL | mujoco.mjtState.mjSTATE_XFRC_APPLIED
_HOME32 = go1.HOME_JOINTS.astype(np.float32)
#: Position- and velocity-stage sensors the batch reads, gathered into one row per env, in this order.
_PV_SENSORS = ("trunk_vel_local", "imu_gyro", "com_vel", "trunk_xaxis", "trunk_yaxis", "trunk_zaxis", "trunk_xpos",
               *(f"foot_pos_{leg}" for leg in go1.LEGS), "failure_contact")
_VEL, _GYRO, _COM, _X, _Y, _Z, _TRUNK, _FEET = 0, 3, 6, 9, 12, 15, 18, 21
_FOUND, _DIST = 33, 34
#: Reward terms in Go1WalkEnv.reward_terms order: three kernels, eight squared terms, gait, schedule.
_TERM_NAMES = ("tracking_lin_vel", "tracking_fine", "tracking_yaw_rate", "heading", "lin_vel_z", "ang_vel_xy",
               "orientation", "height", "torques", "action_rate", "pose", "gait", "contact_schedule")
_SQ_STARTS = np.array([0, 1, 2, 4, 6, 7, 19, 31])  # segments of the squared-term matrix, one per term
_NSQ = 43


def _spec(config: go1env.EnvConfig) -> mujoco.MjSpec:
    """The env's model plus the sensors the batch reads instead of ``mjData`` fields."""
    spec = go1.make_spec(config.scene, config.model)
    S, O = mujoco.mjtSensor, mujoco.mjtObj

    def add(name, stype, objtype, objname):
        s = spec.add_sensor()
        s.name, s.type, s.objtype, s.objname = name, stype, objtype, objname
        return s

    add("trunk_yaxis", S.mjSENS_FRAMEYAXIS, O.mjOBJ_XBODY, "trunk")
    add("trunk_xpos", S.mjSENS_FRAMEPOS, O.mjOBJ_XBODY, "trunk")
    for act in spec.actuators:
        add(f"force_{act.name}", S.mjSENS_ACTUATORFRC, O.mjOBJ_ACTUATOR, act.name)
    # Any contact at all, closest first (in the sensing model only the failure pairs collide).
    s = add("failure_contact", S.mjSENS_CONTACT, O.mjOBJ_UNKNOWN, "")
    s.intprm[0] = (1 << int(mujoco.mjtConDataField.mjCONDATA_FOUND)) | (1 << int(mujoco.mjtConDataField.mjCONDATA_DIST))
    s.intprm[1] = 1  # reduce: mindist
    s.intprm[2] = 1  # num
    return spec


def _sensing_model(model: mujoco.MjModel, layout: go1.Layout) -> mujoco.MjModel:
    """A copy of ``model`` in which only the failure pairs (non-foot robot geom, ground) collide and
    little else is computed: one step of it gives the position and velocity sensors at its initial
    state exactly, and a contact sensor that reports the closest failure contact."""
    sensing = copy.deepcopy(model)
    ground = 1 << 30
    sensing.geom_contype[:] = 0
    sensing.geom_conaffinity[:] = 0
    sensing.geom_contype[layout.ground_geoms] = ground
    m = model
    g = layout.ground_geoms
    robot = [r for r in np.flatnonzero(layout.is_non_foot_robot_geom)
             if any((m.geom_contype[r] & m.geom_conaffinity[g]) | (m.geom_contype[g] & m.geom_conaffinity[r]))]
    sensing.geom_conaffinity[robot] = ground
    # Nothing after the velocity stage is read, so skip what costs there: forces, limits, the implicit step.
    sensing.opt.iterations = 1
    sensing.opt.ls_iterations = 1
    sensing.opt.integrator = mujoco.mjtIntegrator.mjINT_EULER
    D = mujoco.mjtDisableBit
    for flag in (D.mjDSBL_ACTUATION, D.mjDSBL_GRAVITY, D.mjDSBL_LIMIT, D.mjDSBL_FRICTIONLOSS, D.mjDSBL_EQUALITY,
                 D.mjDSBL_WARMSTART, D.mjDSBL_SPRING, D.mjDSBL_DAMPER):
        sensing.opt.disableflags |= flag
    return sensing


class BatchedVecEnv(VecEnv):
    """``n_envs`` copies of ``Go1Walk-v0`` with ``config``, stepped together in C.

    Args:
        n_envs: how many envs.
        config: the :class:`~go1study.env.EnvConfig` of every env (default: the env's default).
    """

    def __init__(self, n_envs: int, config: go1env.EnvConfig | None = None):
        config = go1env.default_config() if config is None else config
        if not isinstance(config, go1env.EnvConfig):
            raise TypeError(f"config must be an EnvConfig, got {config!r}")
        check_int("n_envs", n_envs, min_value=1)
        if config.randomization.enabled:
            raise ValueError("BatchedVecEnv steps every env on one model, so it cannot draw each env's physics "
                             "(EnvConfig.randomization.enabled=True): train randomized envs with "
                             "PPOConfig.vec_env='workers'")
        self.config = config
        self.model = _spec(config).compile()
        self.layout = lay = go1.Layout(self.model)
        self.sensing_model = _sensing_model(self.model, lay)
        self._data = mujoco.MjData(self.model)
        self._pool = mj_rollout.Rollout(nthread=None)
        self._models, self._datas = [self.model] * n_envs, [self._data]
        # The sensing model has the same sizes, so it shares the one MjData (warmer caches); every
        # rollout sets the full state, and the main one its warm start.
        self._sensing_models, self._sensing_datas = [self.sensing_model] * n_envs, [self._data]
        m, n = self.model, n_envs
        self._nstep = config.n_substeps
        self._nstate = mujoco.mj_stateSize(m, _STATE)
        self._ncontrol = mujoco.mj_stateSize(m, _CONTROL)
        # The state vector starts with time, qpos, qvel; slices keep the hot path on views.
        self._qvel = slice(1 + m.nq, 1 + m.nq + m.nv)
        jq, jv = lay.joint_qpos_slice, lay.joint_dof_slice
        self._jq = slice(1 + jq.start, 1 + jq.stop)
        self._jv = slice(1 + m.nq + jv.start, 1 + m.nq + jv.stop)
        self._xfrc = m.nu + 6 * lay.trunk_body + np.arange(3)  # the trunk's force in the control vector
        self._pv_cols = np.concatenate([np.arange(lay.sensor(s).start, lay.sensor(s).stop) for s in _PV_SENSORS])
        assert len(self._pv_cols) == _DIST + 1
        self._acc_cols = np.concatenate([[lay.sensor(f"foot_force_{leg}").start for leg in go1.LEGS],
                                         [lay.sensor(f"force_{m.actuator(i).name}").start for i in range(m.nu)]])
        self._uneven = config.scene.name == "uneven"
        w = config.reward
        self._kernel_widths = np.array([w.tracking_sigma, w.tracking_fine_sigma, 0.25])
        self._weights = np.array([getattr(w, name) for name in _TERM_NAMES])
        self._sq_cols = np.array([_COM + 2, _GYRO, _GYRO + 1, _X + 2, _Y + 2])
        self._command = np.array([config.command_vx_mps, 0.0, 0.0])
        self._max_steps = int(round(config.episode_s / config.control_dt_s))
        d = self._data
        go1.reset_to_home(m, d)
        self._home_state = np.zeros(self._nstate)
        mujoco.mj_getState(m, d, self._home_state, _STATE)
        feet_z = [d.sensordata[lay.sensor(f"foot_pos_{leg}").start + 2] for leg in go1.LEGS]
        self._home_height = float(d.xpos[lay.trunk_body, 2] - np.mean(feet_z))
        # Per-env state, all numpy.
        self._state = np.zeros((n, self._nstate))
        self._warm = np.zeros((n, m.nv))
        self._pos_vel = np.zeros((n, len(self._pv_cols)))  # _PV_SENSORS at the current states
        self._acc = np.zeros((n, len(self._acc_cols)))  # foot touch and actuator forces of the last substep
        self._control = np.zeros((n, self._nstep, self._ncontrol))
        self._out_state = np.zeros((n, self._nstep, self._nstate))
        self._out_sens = np.zeros((n, self._nstep, m.nsensordata))
        self._sense_state = np.zeros((n, 1, self._nstate))
        self._sense_out = np.zeros((n, 1, m.nsensordata))
        self._last_action = np.zeros((n, 12))
        self._steps = np.zeros(n, dtype=np.int64)
        self._lifetime_steps = np.zeros(n, dtype=np.int64)
        self._next_push_t = np.full(n, np.inf)
        self._push_end_t = np.full(n, -np.inf)
        self._push_start_t = np.full(n, -np.inf)
        self._push_force = np.zeros((n, 3))
        self._rngs = [seeding.np_random(None)[0] for _ in range(n)]
        self._actions = np.zeros((n, 12))
        self.render_mode = None
        obs_space = spaces.Box(-np.inf, np.inf, shape=(go1env.OBS_DIM,), dtype=np.float32)
        act_space = spaces.Box(-1.0, 1.0, shape=(12,), dtype=np.float32)
        super().__init__(n, obs_space, act_space)

    # -- resets -----------------------------------------------------------
    def _reset_envs(self, idx: np.ndarray, seeds) -> None:
        """``Go1WalkEnv.reset`` for envs ``idx``: home pose plus seeded joint noise, pushes rescheduled,
        and the sensors of the new states from one sensing rollout."""
        cfg, noise = self.config, self.config.init_joint_noise_rad
        lo, hi = cfg.push.interval_s
        for i, seed in zip(idx, seeds):  # each env's own random stream, as in the env
            if seed is not None:
                self._rngs[i], _ = seeding.np_random(int(seed))
            rng = self._rngs[i]
            self._state[i] = self._home_state
            if noise > 0:
                self._state[i, self._jq] += rng.uniform(-noise, noise, 12)
            self._next_push_t[i] = 0.0 + rng.uniform(lo, hi) if cfg.push.enabled else np.inf
        self._warm[idx] = 0.0  # a reset clears the solver's warm start
        self._last_action[idx] = 0.0
        self._steps[idx] = 0
        self._push_force[idx] = 0.0
        self._push_end_t[idx] = self._push_start_t[idx] = -np.inf
        k = len(idx)
        state, sens = np.empty((k, 1, self._nstate)), np.empty((k, 1, self.model.nsensordata))
        self._pool.rollout(self._sensing_models[:k], self._sensing_datas, self._state[idx],
                           np.zeros((k, 1, self._ncontrol)), control_spec=_CONTROL, skip_checks=True, nstep=1,
                           initial_warmstart=None, state=state, sensordata=sens, chunk_size=k)
        self._pos_vel[idx] = sens[:, 0, self._pv_cols]

    def reset(self):
        self._reset_envs(np.arange(self.num_envs), self._seeds)
        self._reset_seeds()
        self._reset_options()
        self.reset_infos = [{} for _ in range(self.num_envs)]
        return self._observe(slice(None))

    # -- stepping ---------------------------------------------------------
    def step_async(self, actions: np.ndarray) -> None:
        self._actions = np.clip(np.asarray(actions, dtype=np.float64).reshape(self.num_envs, 12), -1.0, 1.0)

    def _push_max_force_n(self, i: int) -> float:
        cfg = self.config.push
        if cfg.ramp_steps <= 0 or self._lifetime_steps[i] >= cfg.ramp_steps:
            return cfg.max_force_n
        return cfg.min_force_n + (cfg.max_force_n - cfg.min_force_n) * self._lifetime_steps[i] / cfg.ramp_steps

    def _apply_pushes(self, t: np.ndarray) -> None:
        cfg = self.config.push
        start = t >= self._next_push_t
        for i in np.flatnonzero(start):  # a push starts in a few envs a second
            rng = self._rngs[i]
            angle = rng.uniform(0, 2 * np.pi)
            mag = rng.uniform(cfg.min_force_n, self._push_max_force_n(i))
            self._push_force[i] = [mag * np.cos(angle), mag * np.sin(angle), 0.0]
            self._push_end_t[i] = t[i] + cfg.duration_s
            self._push_start_t[i] = t[i]
            lo, hi = cfg.interval_s
            self._next_push_t[i] = t[i] + rng.uniform(lo, hi)
        self._push_force[~start & (t >= self._push_end_t)] = 0.0

    def step_wait(self):
        n, cfg, w = self.num_envs, self.config, self.config.reward
        a, state = self._actions, self._state
        t0 = state[:, 0].copy()
        ctrl = self._control
        ctrl[:, :, :12] = (go1.HOME_JOINTS + cfg.action_scale_rad * a)[:, None, :]
        if cfg.push.enabled:
            self._apply_pushes(t0)
            ctrl[:, :, self._xfrc] = self._push_force[:, None, :]
        self._pool.rollout(self._models, self._datas, state, ctrl, control_spec=_CONTROL, skip_checks=True,
                           nstep=self._nstep, initial_warmstart=self._warm, state=self._out_state,
                           sensordata=self._out_sens, chunk_size=n)
        out = self._out_state
        # The next control period's solver starts from the last substep's change of velocity.
        prev_qvel = out[:, -2, self._qvel] if self._nstep > 1 else state[:, self._qvel]
        np.subtract(out[:, -1, self._qvel], prev_qvel, out=self._warm)
        self._warm /= self.model.opt.timestep
        state[:] = out[:, -1]
        self._pool.rollout(self._sensing_models, self._sensing_datas, state, ctrl[:, :1], control_spec=_CONTROL,
                           skip_checks=True, nstep=1, initial_warmstart=None, state=self._sense_state,
                           sensordata=self._sense_out, chunk_size=n)
        self._pos_vel[:] = self._sense_out[:, 0, self._pv_cols]
        # Touch and actuator forces come from the last substep, as the env's trailing mj_step1 leaves them.
        self._acc[:] = self._out_sens[:, -1, self._acc_cols]
        self._steps += 1
        self._lifetime_steps += 1

        # MuJoCo resets a simulation that diverges (a bad qpos, qvel or qacc), its time included.
        diverged = state[:, 0] < t0 + 0.5 * self.model.opt.timestep
        reward = np.add.reduce(self._reward_matrix(a), axis=0)  # row after row: the env's order
        np.maximum(reward, 0.0, out=reward)
        pv = self._pos_vel
        contact = (pv[:, _FOUND] > 0) & (pv[:, _DIST] <= 0.0)
        tipped = pv[:, _Z + 2] < 0.34  # trunk z-axis more than ~70 degrees from vertical
        terminated = contact | tipped
        reward += np.where(terminated, w.termination, w.alive)
        reward[diverged] = w.termination
        terminated |= diverged
        truncated = self._steps >= self._max_steps
        self._last_action[:] = a
        obs = self._observe(slice(None))
        if diverged.any():
            obs[diverged] = np.nan_to_num(obs[diverged], nan=0.0, posinf=0.0, neginf=0.0)
        dones = terminated | truncated
        infos = [{"TimeLimit.truncated": False} for _ in range(n)]
        done_idx = np.flatnonzero(dones)
        for i in done_idx:  # a few envs a second
            infos[i]["TimeLimit.truncated"] = bool(truncated[i] and not terminated[i])
            infos[i]["terminal_observation"] = obs[i].copy()
            self.reset_infos[i] = {}
        if len(done_idx):
            self._reset_envs(done_idx, [None] * len(done_idx))
            obs[done_idx] = self._observe(done_idx)
        return obs, reward.astype(np.float32), dones, infos

    def _phase(self, idx) -> np.ndarray:
        return (self._state[idx, 0] * self.config.reward.gait_cadence_hz) % 1.0

    def _observe(self, idx) -> np.ndarray:
        """The env's :class:`~go1study.env.Observer` for envs ``idx``, as float32 rows."""
        pv, st = self._pos_vel[idx], self._state[idx]
        obs = np.empty((len(pv), go1env.OBS_DIM), dtype=np.float32)
        obs[:, 0:6] = pv[:, _VEL:_VEL + 6]  # trunk velocity and gyro, trunk frame
        obs[:, 6] = -pv[:, _X + 2]
        obs[:, 7] = -pv[:, _Y + 2]
        obs[:, 8] = -pv[:, _Z + 2]
        yaw = np.arctan2(pv[:, _X + 1], pv[:, _X])
        obs[:, 9], obs[:, 10] = np.sin(yaw), np.cos(yaw)
        obs[:, 11:23] = st[:, self._jq]
        obs[:, 11:23] -= _HOME32
        obs[:, 23:35] = st[:, self._jv]
        obs[:, 23:35] *= 0.1
        obs[:, 35:47] = self._last_action[idx]
        obs[:, 47:50] = self._command
        angle = 2 * np.pi * self._phase(idx)
        obs[:, 50], obs[:, 51] = np.sin(angle), np.cos(angle)
        if self.config.obs_noise > 0:  # from each env's own stream, as the env draws it
            draws = [self._rngs[i].standard_normal(go1env.OBS_DIM) for i in np.arange(self.num_envs)[idx]]
            obs += self.config.obs_noise * go1env.OBS_NOISE_STD * np.array(draws)
        return obs

    def _terrain_heights(self, xy: np.ndarray) -> np.ndarray:
        """:func:`go1study.model.terrain_height` at many points ``(..., 2)``."""
        return terrain.ground_heights(self.model, xy[..., 0], xy[..., 1])

    def reward_terms(self, action: np.ndarray) -> dict[str, np.ndarray]:
        """:meth:`Go1WalkEnv.reward_terms` of every env: name -> ``(n_envs,)``, in the env's order.

        Evaluated at the current state, with ``action`` the one that led to it (before
        ``_last_action`` is updated)."""
        return dict(zip(_TERM_NAMES, self._reward_matrix(action)))

    def _reward_matrix(self, action: np.ndarray) -> np.ndarray:
        """The weighted terms as rows of a ``(13, n_envs)`` matrix, in few numpy calls: the squared
        terms from one product and one segmented sum, the three kernels from one ``exp``; summing
        its rows in order is the env's sum."""
        w, pv, st, cmd = self.config.reward, self._pos_vel, self._state, self._command
        add, mul = np.add.reduce, np.multiply
        n = len(pv)
        terms = np.empty((len(_TERM_NAMES), n))
        # The kernels: exp(-e / width) for the two velocity widths and the yaw rate.
        dv = pv[:, _COM:_COM + 2] - cmd[:2]
        err = add(mul(dv, dv), axis=1)
        dw = pv[:, _GYRO + 2] - cmd[2]
        terms[0] = terms[1] = -err
        terms[2] = -(dw * dw)
        terms[:3] /= self._kernel_widths[:, None]
        np.exp(terms[:3], out=terms[:3])
        # The squared terms: yaw, vz, (wx, wy), (x_z, y_z), height, torques, action change, pose.
        feet_z = pv[:, _FEET + 2:_FEET + 12:3]
        if self._uneven:
            feet_xy = np.stack([pv[:, _FEET:_FEET + 12:3], pv[:, _FEET + 1:_FEET + 12:3]], axis=-1)
            feet_z = feet_z - self._terrain_heights(feet_xy)
        sq = np.empty((n, _NSQ))
        sq[:, 0] = np.arctan2(pv[:, _X + 1], pv[:, _X])
        sq[:, 1:6] = pv[:, self._sq_cols]
        sq[:, 6] = pv[:, _TRUNK + 2] - add(feet_z, axis=1) / 4 - self._home_height
        sq[:, 7:19] = self._acc[:, 4:]
        np.subtract(action, self._last_action, out=sq[:, 19:31])
        np.subtract(st[:, self._jq], go1.HOME_JOINTS, out=sq[:, 31:43])
        terms[3:11] = np.add.reduceat(mul(sq, sq), _SQ_STARTS, axis=1).T
        # The trot schedule: one sine per foot gives the reference heights and the stance halves.
        lift = np.maximum(np.sin(2 * np.pi * (self._phase(slice(None))[:, None] + TROT_OFFSETS)), 0.0)
        gait_err = feet_z - go1.FOOT_RADIUS_M - w.swing_height_m * lift
        terms[11] = add(np.exp(-mul(gait_err, gait_err) / w.gait_sigma), axis=1) / 4
        if w.gait_push_grace_s > 0:
            terms[11][st[:, 0] - self._push_start_t < w.gait_push_grace_s] = 1.0
        load = np.minimum(self._acc[:, :4] / w.contact_force_n, 1.0)
        terms[12] = add(np.where(lift <= 0, load, 1.0 - load), axis=1) / 4
        terms *= self._weights[:, None]
        return terms

    # -- the rest of the VecEnv API -----------------------------------------
    def close(self) -> None:
        if self._pool is not None:
            self._pool.close()
            self._pool = None

    def get_attr(self, attr_name, indices=None):
        return [getattr(self, attr_name)] * len(self._get_indices(indices))

    def set_attr(self, attr_name, value, indices=None) -> None:
        raise AttributeError(f"BatchedVecEnv: the envs have no settable attribute {attr_name!r}")

    def env_method(self, method_name, *method_args, indices=None, **method_kwargs):
        raise AttributeError(f"BatchedVecEnv: the envs have no method {method_name!r}")

    def env_is_wrapped(self, wrapper_class, indices=None):
        return [False] * len(self._get_indices(indices))


def _share(configs: list) -> BatchedVecEnv:
    """One worker's share: its slice of the env configs (all the same) as one batch."""
    return BatchedVecEnv(len(configs), configs[0])


def make(config: go1env.EnvConfig, n_envs: int, *, n_workers: int = 1, seed: int | None = None) -> VecEnv:
    """``n_envs`` batched envs split over ``n_workers`` processes (this one included), one batch each.

    Env ``i`` is first reset with seed ``seed + i``, as ``stable_baselines3``'s ``make_vec_env``
    seeds the envs of a ``DummyVecEnv``. Wrap the result in ``VecMonitor`` for episode statistics.
    """
    if n_workers <= 1:
        venv: VecEnv = BatchedVecEnv(n_envs, config)
    else:
        from go1study.vecenv import WorkerVecEnv

        venv = WorkerVecEnv([config] * n_envs, n_workers=n_workers, share_cls=_share)
    if seed is not None:
        venv.seed(seed)
    return venv
