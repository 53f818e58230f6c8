"""The predictive sampler: candidates around the previous best plan, rolled out and scored in one batch."""

from __future__ import annotations

import dataclasses
import time as _time
from typing import TYPE_CHECKING

import mujoco
import numpy as np
from mujoco import rollout as mj_rollout

from go1study import costs as costlib
from go1study import model as go1
from go1study.planner.config import PlannerConfig
from go1study.planner.splines import interpolate, interpolation_matrix

if TYPE_CHECKING:
    from go1study.planner.controller import PlanRecorder


def planning_model(scene: go1.SceneConfig, model_cfg: go1.ModelConfig) -> mujoco.MjModel:
    """The scene compiled for rollouts: its dynamics and its costs' sensors, without what a rollout
    would compute at every step and never read. The visual meshes go (they neither collide nor
    carry mass: the bodies' inertias are explicit), and so do the accelerometers (no cost reads one,
    and one makes every step run a post-constraint pass). States and the other sensors are the
    same bit for bit (``tests/test_planner.py``; timing: ``benchmarks/bench_planning_model.py``)."""
    spec = go1.make_spec(scene, model_cfg)
    for geom in list(spec.geoms):
        if geom.type == mujoco.mjtGeom.mjGEOM_MESH and geom.contype == 0 and geom.conaffinity == 0:
            spec.delete(geom)
    for sensor in list(spec.sensors):
        if sensor.type == mujoco.mjtSensor.mjSENS_ACCELEROMETER:
            spec.delete(sensor)
    return spec.compile()


class PredictiveSampler:
    """Plans joint-target splines for the Go1 by predictive sampling.

    Args:
        config: the :class:`PlannerConfig`.
        scene: the scene the robot is in (the planning model includes its terrain).
        model_cfg: the simulated robot's settings; the planning model copies its
            gains and limits and uses ``config.planning_timestep_s``.
        seed: seed of the sampling noise.
    """

    def __init__(self, config: PlannerConfig, scene: go1.SceneConfig, *, model_cfg: go1.ModelConfig | None = None,
                 seed: int = 0):
        if not isinstance(config, PlannerConfig):
            raise TypeError(f"config must be a PlannerConfig, got {config!r}")
        self.config = config
        model_cfg = go1.ModelConfig() if model_cfg is None else model_cfg
        self.model_cfg = dataclasses.replace(model_cfg, timestep_s=config.planning_timestep_s,
                                             feet_only_collisions=config.feet_only_collisions,
                                             solver_iterations=config.solver_iterations,
                                             friction_cone=config.planning_cone)
        self.model = planning_model(scene, self.model_cfg)
        if not config.planning_warmstart:
            self.model.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_WARMSTART
        if not config.planning_frictionloss:
            self.model.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_FRICTIONLOSS
        self.layout = go1.Layout(self.model)
        self.nstate = mujoco.mj_stateSize(self.model, mujoco.mjtState.mjSTATE_FULLPHYSICS)
        H, K, N, nu = config.horizon_steps, config.n_knots, config.n_samples, self.model.nu
        self.H, self.K, self.N = H, K, N
        self.knot_offsets = np.linspace(0.0, config.horizon_s, K) if K > 1 else np.zeros(1)
        self.step_offsets = np.arange(H) * config.planning_timestep_s
        self.W = interpolation_matrix(self.knot_offsets, self.step_offsets, config.interpolation)
        self.lo, self.hi = self.model.actuator_ctrlrange[:, 0].copy(), self.model.actuator_ctrlrange[:, 1].copy()
        # Noise std per knot and control: (K, nu); a zero first row keeps the immediate action.
        # sigma_wide is the std of the second half of the noisy candidates (wide_exploration).
        def noise_std(exploration: float) -> np.ndarray:
            std = np.tile(exploration * 0.5 * (self.hi - self.lo), (K, 1))
            if not config.perturb_first_knot and K > 1:
                std[0] = 0.0
            return std

        self.sigma = noise_std(config.exploration)
        self.sigma_wide = noise_std(config.wide_exploration) if config.wide_exploration > 0 else self.sigma
        nthread = config.threads
        self._pool = mj_rollout.Rollout(nthread=nthread if nthread > 1 else None)
        self._datas = [mujoco.MjData(self.model) for _ in range(max(1, nthread))]
        self._models = [self.model] * N
        self.knots = np.zeros((N, K, nu))
        self.ctrl = np.zeros((N, H, nu))
        self.state_out = np.zeros((N, H, self.nstate))
        self.sens_out = np.zeros((N, H, self.model.nsensordata))
        self.init_state = np.zeros((N, self.nstate))
        self.cost = config.cost
        self.rng = np.random.default_rng(seed)
        self.recorder: PlanRecorder | None = None
        self.predicted_qpos = None
        self.reset(seed=seed)
        self.reset_stats()

    def reset_stats(self) -> None:
        """Zero the counters: replans, wall time in plan() (total and longest) and in rollouts,
        candidates rolled out, replans that ran more than one round (extra rounds or refinement)."""
        self.stats = {"replans": 0, "plan_wall_s": 0.0, "rollout_wall_s": 0.0, "rollouts": 0, "extra_replans": 0,
                      "plan_wall_max_s": 0.0}

    def reset(self, *, seed: int | None = None, t0: float = 0.0) -> None:
        """Forget the plan (back to holding the home pose) and optionally reseed."""
        if seed is not None:
            self.rng = np.random.default_rng(seed)
        self.plan_t0 = t0
        self.plan_knots = np.tile(go1.HOME_JOINTS, (self.K, 1))
        self.runners_up = np.zeros((0, self.K, self.model.nu))
        self.best_cost = np.nan
        self.last_costs = None
        self._cost_baseline = None
        self._refine_until = -np.inf

    def close(self) -> None:
        self._pool.close()

    def set_goal(self, goal_vx_mps: float) -> None:
        self.cost = self.cost.with_params(goal_vx_mps=float(goal_vx_mps))

    def action(self, t: float) -> np.ndarray:
        """The current best plan evaluated at time ``t`` (12 joint targets)."""
        return interpolate(self.plan_t0 + self.knot_offsets, self.plan_knots, np.array([t]),
                           self.config.interpolation)[0]

    def _rollout(self, knots: np.ndarray) -> np.ndarray:
        """Roll out the first ``len(knots)`` candidates; their total costs."""
        n = len(knots)
        ctrl, state, sens = self.ctrl[:n], self.state_out[:n], self.sens_out[:n]
        np.einsum("hk,nku->nhu", self.W, knots, out=ctrl)
        t0 = _time.perf_counter()
        # skip_checks: shapes and dtypes are fixed at construction (no singleton expansion).
        self._pool.rollout(self._models[:n], self._datas, self.init_state[:n], ctrl, state=state,
                           sensordata=sens, nstep=self.H, skip_checks=True)
        self.stats["rollout_wall_s"] += _time.perf_counter() - t0
        self.stats["rollouts"] += n
        batch = costlib.RolloutBatch(
            time=state[..., 0], qpos=state[..., 1:1 + self.model.nq], qvel=state[..., 1 + self.model.nq:],
            ctrl=ctrl, sensordata=sens, layout=self.layout, params=self.cost.params,
            kp=self.model_cfg.kp, kv=self.model_cfg.kv, torque_limits=self.model_cfg.torque_limits())
        costs = self.cost.evaluate(batch)
        return np.where(np.isfinite(costs), costs, np.inf)

    def plan(self, data: mujoco.MjData) -> float:
        """Replan from the state in ``data``; returns the best total cost."""
        wall0 = _time.perf_counter()
        t = float(data.time)
        self._copy_state(data)
        # The previous best (and, as a refinement option, the last replan's runners-up), resampled
        # at the current time in one call: plans are stacked along the values' second axis.
        kept = len(self.runners_up)
        previous = np.concatenate([self.plan_knots[None], self.runners_up]) if kept else self.plan_knots[None]
        knots = self.knots
        knots[:1 + kept] = interpolate(self.plan_t0 + self.knot_offsets, previous.swapaxes(0, 1),
                                       t + self.knot_offsets, self.config.interpolation).swapaxes(0, 1)
        self._sample_around(knots[0].copy(), knots[1 + kept:])
        costs = self._rollout(knots)
        best = int(np.argmin(costs))
        best_knots, best_cost = knots[best].copy(), costs[best]
        self._keep_prediction(best)
        if self.config.keep_elites:
            order = [i for i in np.argsort(costs) if i != best and np.isfinite(costs[i])]
            self.runners_up = knots[order[: self.config.keep_elites]].copy()
        extra = self._wants_extra_compute(t, best_cost)
        self.stats["extra_replans"] += extra
        for _ in range(self.config.iterations - 1 if extra else 0):
            # Another round of predictive sampling around the winner so far (candidate 0), as
            # MuJoCo MPC's planning loop runs while the physics advances.
            knots[0] = best_knots
            self._sample_around(best_knots, knots[1:])
            costs = self._rollout(knots)
            i = int(np.argmin(costs))
            if costs[i] < best_cost:
                best_knots, best_cost = knots[i].copy(), costs[i]
                self._keep_prediction(i)
        R = self.config.refine_samples or self.N
        iterations = self.config.refine_iterations if extra else 0
        for it in range(iterations):
            # Cross-entropy refinement: refit the mean to the elites, shrink the spread.
            elite = np.argsort(costs)[: self.config.n_elite]
            mean = knots[elite].mean(axis=0)
            spread = self.sigma * 0.5 ** (it + 1)
            knots[0] = best_knots
            noise = self.rng.standard_normal((R - 1, self.K, self.model.nu)) * spread
            np.clip(mean + noise, self.lo, self.hi, out=knots[1:R])
            costs = self._rollout(knots[:R])
            i = int(np.argmin(costs))
            if costs[i] < best_cost:
                best_knots, best_cost = knots[i].copy(), costs[i]
                self._keep_prediction(i)
        self.plan_knots, self.plan_t0, self.best_cost = best_knots, t, float(best_cost)
        self.last_costs = costs.copy()
        self.stats["replans"] += 1
        if self.recorder is not None:
            self.recorder.record(t, self.best_cost, self.predicted_qpos, self.action(t), data)
        wall = _time.perf_counter() - wall0
        self.stats["plan_wall_s"] += wall
        self.stats["plan_wall_max_s"] = max(self.stats["plan_wall_max_s"], wall)
        return self.best_cost

    def _sample_around(self, nominal: np.ndarray, out: np.ndarray) -> None:
        """Fill ``out`` (n, K, nu) with the nominal plus Gaussian noise, clamped to the control range."""
        fresh = len(out)
        if self.config.antithetic:
            half = self.rng.standard_normal(((fresh + 1) // 2, self.K, self.model.nu))
            noise = np.concatenate([half, -half])[:fresh]
        else:
            noise = self.rng.standard_normal((fresh, self.K, self.model.nu))
        noise[: fresh // 2] *= self.sigma
        noise[fresh // 2:] *= self.sigma_wide
        np.clip(nominal + noise, self.lo, self.hi, out=out)

    def _keep_prediction(self, candidate: int) -> None:
        if self.recorder is not None:
            self.predicted_qpos = self.state_out[candidate, :, 1:1 + 7].copy()

    def _wants_extra_compute(self, t: float, first_round_cost: float) -> bool:
        """Whether this replan runs what comes after its first round (more rounds, refinement):
        always, or on demand (``refine_cost_ratio``) while the first round's cost is high."""
        cfg = self.config
        if cfg.iterations == 1 and cfg.refine_iterations == 0:
            return False
        if cfg.refine_cost_ratio == 0.0:
            return True
        if not np.isfinite(first_round_cost):
            self._refine_until = t + cfg.refine_hold_s
        elif self._cost_baseline is None:
            self._cost_baseline = first_round_cost
        elif first_round_cost > cfg.refine_cost_ratio * self._cost_baseline:
            self._refine_until = t + cfg.refine_hold_s
        elif t >= self._refine_until:
            rate = min(1.0, cfg.replan_period_s / cfg.refine_baseline_s)
            self._cost_baseline += rate * (first_round_cost - self._cost_baseline)
        return t < self._refine_until

    def _copy_state(self, data: mujoco.MjData) -> None:
        # The real simulation may use another MjModel (full collisions): copy its state by layout.
        nq, nv = self.model.nq, self.model.nv
        self.init_state[:, 0] = data.time
        self.init_state[:, 1:1 + nq] = data.qpos
        self.init_state[:, 1 + nq:1 + nq + nv] = data.qvel

    def rollout_candidates(self) -> dict[str, np.ndarray]:
        """The last replan's candidates (for figures): times, controls, costs, best index."""
        n = self.N if self.last_costs is None else len(self.last_costs)  # the last round's size
        return {"time": self.state_out[:n, :, 0].copy(), "ctrl": self.ctrl[:n].copy(),
                "costs": None if self.last_costs is None else self.last_costs.copy(),
                "knot_times": self.plan_t0 + self.knot_offsets, "knots": self.knots[:n].copy()}
