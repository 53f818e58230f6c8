"""Predictive sampling, as in MuJoCo MPC, in Python over ``mujoco.rollout``.

Every ``replan_period_s`` of *simulated* time the planner:

1. reads the true state of the simulation;
2. makes N candidate plans, each a spline of K knots over the horizon:
   candidate 0 is the previous best plan resampled at the current time (so
   the plan never gets worse), the others add Gaussian noise of
   ``std = exploration × half the control range`` at every knot, clamped to
   the range;
3. rolls all candidates out on a planning model (the same robot and terrain,
   optionally with feet-only collisions and fewer solver iterations) with
   ``mujoco.rollout.Rollout`` (a persistent thread pool, preallocated buffers);
4. scores them with a :class:`~go1study.costs.Cost`, vectorized in numpy
   over candidates and steps, and keeps the lowest.

Between replans the controller applies the best spline evaluated at the
current time. Because planning happens in simulated time, results do not
depend on how fast the computer is; only the real-time factor does.

An optional derivative-free refinement (``refine_iterations > 0``) runs a
few cross-entropy iterations per replan: it resamples around the mean of the
elite candidates with a shrinking spread. Plain predictive sampling
(``refine_iterations = 0``) is the paper's method and the default.
"""

from __future__ import annotations

import dataclasses
import os
import time as _time
from dataclasses import dataclass, field

import mujoco
import numpy as np
from mujoco import rollout as mj_rollout

from go1study import costs as costlib
from go1study import model as go1
from go1study._validate import check_choice, check_int, check_positive, check_real

INTERPOLATIONS = ("zero", "linear", "cubic")


# --------------------------------------------------------------------------------------
# Splines
# --------------------------------------------------------------------------------------
def interpolate(knot_times: np.ndarray, knot_values: np.ndarray, query_times: np.ndarray, kind: str) -> np.ndarray:
    """Evaluate a spline through ``(knot_times, knot_values)`` at ``query_times``.

    Args:
        knot_times: (K,) increasing knot times.
        knot_values: (K, ...) values at the knots.
        query_times: (Q,) times; outside the knots the end values are held.
        kind: ``zero`` (hold the previous knot), ``linear`` or ``cubic``
            (Hermite with finite-difference slopes, as MJPC's cubic spline).

    Returns:
        (Q, ...) values. The map is linear in ``knot_values``.
    """
    check_choice("kind", kind, INTERPOLATIONS)
    tk = np.asarray(knot_times, dtype=float)
    vk = np.asarray(knot_values, dtype=float)
    q = np.clip(np.asarray(query_times, dtype=float), tk[0], tk[-1])
    K = len(tk)
    if K == 1:
        return np.repeat(vk[:1], len(q), axis=0)
    seg = np.clip(np.searchsorted(tk, q, side="right") - 1, 0, K - 2)
    t0, t1 = tk[seg], tk[seg + 1]
    u = (q - t0) / (t1 - t0)
    shape = (len(q),) + (1,) * (vk.ndim - 1)
    u = u.reshape(shape)
    p0, p1 = vk[seg], vk[seg + 1]
    if kind == "zero":
        return np.where(u >= 1.0, p1, p0)
    if kind == "linear":
        return p0 + u * (p1 - p0)
    # Finite-difference slopes: central inside, one-sided at the ends.
    slopes = np.empty_like(vk)
    slopes[1:-1] = (vk[2:] - vk[:-2]) / (tk[2:] - tk[:-2]).reshape((-1,) + (1,) * (vk.ndim - 1))
    slopes[0] = (vk[1] - vk[0]) / (tk[1] - tk[0])
    slopes[-1] = (vk[-1] - vk[-2]) / (tk[-1] - tk[-2])
    dt = (t1 - t0).reshape(shape)
    u2, u3 = u * u, u * u * u
    h00, h10, h01, h11 = 2 * u3 - 3 * u2 + 1, u3 - 2 * u2 + u, -2 * u3 + 3 * u2, u3 - u2
    return h00 * p0 + h10 * dt * slopes[seg] + h01 * p1 + h11 * dt * slopes[seg + 1]


def interpolation_matrix(knot_times: np.ndarray, query_times: np.ndarray, kind: str) -> np.ndarray:
    """(Q, K) matrix W with ``interpolate(knot_times, V, query_times, kind) == W @ V``."""
    return interpolate(knot_times, np.eye(len(knot_times)), query_times, kind)


# --------------------------------------------------------------------------------------
# Configuration
# --------------------------------------------------------------------------------------
@dataclass(frozen=True)
class PlannerConfig:
    """Predictive-sampling settings. Presets: :func:`paper`, :func:`tuned`, :func:`refined`."""

    n_samples: int = 10
    """Candidate plans per replan, including the previous best."""
    horizon_s: float = 0.35
    """Planning horizon (s)."""
    planning_timestep_s: float = 0.01
    """Physics step of the planning model (s)."""
    n_knots: int = 3
    """Spline knots spread evenly over the horizon."""
    interpolation: str = "cubic"
    """``zero``, ``linear`` or ``cubic``."""
    exploration: float = 0.1
    """Noise std as a fraction of half the control range."""
    replan_period_s: float = 0.01
    """Simulated time between replans (s)."""
    control_dt_s: float = 0.01
    """How often the runner asks for an action (s): the spline is evaluated each time."""
    feet_only_collisions: bool = True
    """Planning model ignores every robot contact but the feet (cheaper, same dynamics otherwise)."""
    solver_iterations: int = 100
    """Constraint-solver iterations of the planning model."""
    planning_cone: str = "elliptic"
    """Friction cone of the planning model: ``elliptic`` (as the simulation) or ``pyramidal``
    (cheaper per step; see ``benchmarks/bench_planner.py``)."""
    nthread: int | None = None
    """Rollout threads; None uses every core."""
    iterations: int = 1
    """Rounds of predictive sampling per replan, each around the previous round's winner (which
    stays candidate 0): the compute MuJoCo MPC spends planning asynchronously between physics
    steps, emulated in simulated time."""
    refine_iterations: int = 0
    """Extra cross-entropy iterations per replan (0: plain predictive sampling)."""
    keep_elites: int = 0
    """Refinement: candidates 1..k are the previous replan's runners-up, resampled at the
    current time, instead of fresh noise (0: plain predictive sampling)."""
    antithetic: bool = False
    """Refinement: draw the noise in mirrored pairs (+e, -e) around the nominal plan, for a
    less noisy estimate of the mean; off by default (variants: ``data/ablations/planner.csv``)."""
    perturb_first_knot: bool = True
    """Add noise to the knot at the current time too, as MJPC does (False keeps every candidate's
    immediate action on the nominal plan): it is the planner's feedback on the immediate action,
    so it stays on (variants: ``data/ablations/planner.csv``)."""
    wide_exploration: float = 0.0
    """The second half of the noisy candidates explore with this std (fraction of half the control
    range) instead of ``exploration``, so each replan tries both small and large corrections (0:
    every candidate uses ``exploration``; variants: ``data/ablations/planner.csv``)."""
    n_elite: int = 4
    """Cross-entropy: candidates averaged into the next mean."""
    refine_samples: int | None = None
    """Refinement: candidates per cross-entropy iteration, the previous winner included (None:
    ``n_samples``); fewer make an iteration cheaper (variants: ``data/ablations/planner.csv``)."""
    refine_cost_ratio: float = 0.0
    """Refinement on demand: run the cross-entropy iterations only while the first round's best
    cost is above this multiple of its running baseline (a stumble or a push), and for
    ``refine_hold_s`` after (0: refine at every replan), to spend the compute only where it is
    needed. The baseline is an exponential average, over ``refine_baseline_s`` of simulated time,
    of the best costs of the replans that did not refine. Off in every preset (variants:
    ``data/ablations/planner.csv``)."""
    refine_hold_s: float = 0.5
    """Refinement on demand: keep refining this long after the cost last crossed the ratio (s)."""
    refine_baseline_s: float = 1.0
    """Refinement on demand: time constant of the cost baseline (s)."""
    planning_warmstart: bool = True
    """Start the planning model's constraint solver from the last step's accelerations (MuJoCo's
    default); False starts it from the unconstrained ones, which reaches the same solution to the
    solver's tolerance in fewer Newton iterations along a walk, so rollouts are cheaper. Off in
    :func:`refined` (timings: ``data/ablations/planner.csv``)."""
    planning_frictionloss: bool = True
    """Keep the joints' dry friction (0.2 N·m per joint in the shipped MJCF) in the planning model;
    False drops it there only (12 fewer constraint rows per step: cheaper rollouts of a slightly
    different model). Off in :func:`refined` (timings: ``data/ablations/planner.csv``)."""
    cost: costlib.Cost = field(default_factory=costlib.walking)
    """The planning cost."""

    def __post_init__(self):
        check_int("PlannerConfig.n_samples", self.n_samples, min_value=1, max_value=4096)
        check_positive("PlannerConfig.horizon_s", self.horizon_s)
        check_positive("PlannerConfig.planning_timestep_s", self.planning_timestep_s)
        if self.horizon_s < self.planning_timestep_s:
            raise ValueError(f"PlannerConfig.horizon_s must be >= planning_timestep_s "
                             f"({self.planning_timestep_s}), got {self.horizon_s}")
        check_int("PlannerConfig.n_knots", self.n_knots, min_value=1, max_value=32)
        check_choice("PlannerConfig.interpolation", self.interpolation, INTERPOLATIONS)
        check_real("PlannerConfig.exploration", self.exploration, min_value=0.0, max_value=2.0)
        check_real("PlannerConfig.wide_exploration", self.wide_exploration, min_value=0.0, max_value=2.0)
        check_positive("PlannerConfig.replan_period_s", self.replan_period_s)
        check_positive("PlannerConfig.control_dt_s", self.control_dt_s)
        check_int("PlannerConfig.solver_iterations", self.solver_iterations, min_value=1)
        check_choice("PlannerConfig.planning_cone", self.planning_cone, go1.FRICTION_CONES)
        if self.nthread is not None:
            check_int("PlannerConfig.nthread", self.nthread, min_value=1, max_value=256)
        check_int("PlannerConfig.iterations", self.iterations, min_value=1, max_value=64)
        check_int("PlannerConfig.refine_iterations", self.refine_iterations, min_value=0, max_value=20)
        check_int("PlannerConfig.n_elite", self.n_elite, min_value=1)
        check_real("PlannerConfig.refine_cost_ratio", self.refine_cost_ratio, min_value=0.0)
        if 0.0 < self.refine_cost_ratio <= 1.0:
            raise ValueError(f"PlannerConfig.refine_cost_ratio must be 0 (always refine) or above 1, "
                             f"got {self.refine_cost_ratio}")
        check_real("PlannerConfig.refine_hold_s", self.refine_hold_s, min_value=0.0)
        check_positive("PlannerConfig.refine_baseline_s", self.refine_baseline_s)
        if self.refine_samples is not None:
            check_int("PlannerConfig.refine_samples", self.refine_samples, min_value=2, max_value=self.n_samples)
        for flag in ("planning_warmstart", "planning_frictionloss"):
            if not isinstance(getattr(self, flag), bool):
                raise TypeError(f"PlannerConfig.{flag} must be a bool, got {getattr(self, flag)!r}")
        check_int("PlannerConfig.keep_elites", self.keep_elites, min_value=0, max_value=self.n_samples - 1)
        if not isinstance(self.antithetic, bool):
            raise TypeError(f"PlannerConfig.antithetic must be a bool, got {self.antithetic!r}")
        if not isinstance(self.perturb_first_knot, bool):
            raise TypeError(f"PlannerConfig.perturb_first_knot must be a bool, got {self.perturb_first_knot!r}")
        if not isinstance(self.cost, costlib.Cost):
            raise TypeError(f"PlannerConfig.cost must be a go1study.costs.Cost, got {self.cost!r}")

    @property
    def horizon_steps(self) -> int:
        return max(1, int(round(self.horizon_s / self.planning_timestep_s)))

    @property
    def threads(self) -> int:
        return self.nthread if self.nthread is not None else (os.cpu_count() or 1)

    @property
    def rollouts_per_replan(self) -> int:
        """Candidates rolled out per replan: every sampling round and refinement iteration."""
        return self.n_samples * self.iterations + (self.refine_samples or self.n_samples) * self.refine_iterations

    @property
    def planning_steps_per_s(self) -> float:
        """Planning-model steps simulated per second of simulated time: the planner's compute."""
        return self.rollouts_per_replan * self.horizon_steps / self.replan_period_s


def paper() -> PlannerConfig:
    """The authors' MJPC settings: 10 candidates, 0.35 s, 0.01 s, 3 cubic knots, exploration 0.1, their cost."""
    return PlannerConfig(n_samples=10, horizon_s=0.35, planning_timestep_s=0.01, n_knots=3,
                         interpolation="cubic", exploration=0.1, cost=costlib.paper_task())


def tuned() -> PlannerConfig:
    """What walks here: 32 candidates, 0.3 s, 4 cubic knots, exploration 0.15, a pyramidal
    planning cone and the walking cost.

    Candidates, horizon and knots come from the planner sweep (:func:`go1study.tuning.sweep_planner`);
    exploration and the cone from 20 s walks, which show falls that the sweep's short walks do not.
    The larger noise gives the planner authority over the immediate action, which is how it
    catches a stumble; the pyramidal cone makes each planning step cheaper. The variants tried:
    ``data/ablations/planner.csv``.
    """
    return PlannerConfig(n_samples=32, horizon_s=0.3, planning_timestep_s=0.01, n_knots=4,
                         interpolation="cubic", exploration=0.15, replan_period_s=0.01,
                         planning_cone="pyramidal", cost=costlib.walking())


def with_refinement(cfg: PlannerConfig) -> PlannerConfig:
    """``cfg`` plus what :func:`refined` adds to :func:`tuned`: one cross-entropy iteration per
    replan, planned in a model without the joints' dry friction and with the solver started cold."""
    return dataclasses.replace(cfg, refine_iterations=1, planning_warmstart=False, planning_frictionloss=False)


def refined() -> PlannerConfig:
    """:func:`tuned` plus one cross-entropy iteration per replan, planned in a lighter model.

    The derivative-free refinement kept beside plain predictive sampling (the paper's method and
    the default of the comparison). After the 32 sampled candidates are scored, 31 new ones are
    drawn around the mean of the best 4 with half the spread, and the better winner is kept: 64
    rollouts a replan instead of 32. The planning model leaves out the joints' dry friction
    (``planning_frictionloss=False``) and starts its constraint solver cold
    (``planning_warmstart=False``); the simulation keeps both. It catches pushes that
    :func:`tuned` does not, at about two thirds of its real-time speed. Measurements and the
    variants tried: ``data/ablations/planner.csv``.
    """
    return with_refinement(tuned())


def fast() -> PlannerConfig:
    """:func:`tuned` with 8 candidates over 0.2 s, for fast mode: about real time on 2 cores instead
    of about 0.3x. It walks worse; fast-mode numbers check the pipeline, not the paper."""
    return dataclasses.replace(tuned(), n_samples=8, horizon_s=0.2)


def study() -> PlannerConfig:
    """The study's MPC, used by every comparison notebook: :func:`tuned` with ``foot_placement``
    (weight 20, free within 6 cm of the home offset: a trot's stride) in its cost, which keeps the
    feet under the hips; the falls of :func:`tuned` came with trailing hind legs and legs striking
    each other. Plain predictive sampling, one round per replan; chosen in
    ``notebooks/06_mpc_reliability.py`` from ``data/ablations/mpc_compute.csv``."""
    return dataclasses.replace(tuned(), cost=costlib.walking().with_weight("foot_placement", 20.0))


PRESETS = {"paper": paper, "tuned": tuned, "refined": refined, "fast": fast, "study": study}


# --------------------------------------------------------------------------------------
# The planner
# --------------------------------------------------------------------------------------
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
        self.model = go1.make_model(scene, self.model_cfg)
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
        candidates rolled out, replans that ran the refinement."""
        self.stats = {"replans": 0, "plan_wall_s": 0.0, "rollout_wall_s": 0.0, "rollouts": 0, "refined_replans": 0,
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
        for _ in range(self.config.iterations - 1):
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
        iterations = self.config.refine_iterations if self._wants_refinement(t, best_cost) else 0
        self.stats["refined_replans"] += iterations > 0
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

    def _wants_refinement(self, t: float, first_round_cost: float) -> bool:
        cfg = self.config
        if cfg.refine_iterations == 0 or cfg.refine_cost_ratio == 0.0:
            return cfg.refine_iterations > 0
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


class PlanRecorder:
    """What the planner saw and predicted at each replan, for the fall analysis (``go1study.falls``).

    Per replan: the time, the winning plan's total cost, the trunk pose (qpos[:7]) it predicts
    over the horizon, the action applied from then, and the true state and sensors of the
    simulation it planned from.
    """

    def __init__(self):
        self.time, self.best_cost, self.predicted, self.ctrl = [], [], [], []
        self.qpos, self.qvel, self.sensordata = [], [], []

    def record(self, t: float, best_cost: float, predicted_qpos: np.ndarray, ctrl: np.ndarray,
               data: mujoco.MjData) -> None:
        self.time.append(t)
        self.best_cost.append(best_cost)
        self.predicted.append(predicted_qpos)
        self.ctrl.append(np.array(ctrl, dtype=float))
        self.qpos.append(data.qpos.copy())
        self.qvel.append(data.qvel.copy())
        self.sensordata.append(data.sensordata.copy())

    def arrays(self) -> dict[str, np.ndarray]:
        """The records stacked: ``time`` (R,), ``best_cost`` (R,), ``predicted`` (R, H, 7),
        ``ctrl`` (R, nu) the action applied from then, ``qpos`` (R, nq), ``qvel`` (R, nv),
        ``sensordata`` (R, nsensordata)."""
        return {"time": np.array(self.time), "best_cost": np.array(self.best_cost),
                "predicted": np.array(self.predicted), "ctrl": np.array(self.ctrl), "qpos": np.array(self.qpos),
                "qvel": np.array(self.qvel), "sensordata": np.array(self.sensordata)}


class MPCController:
    """Predictive-sampling MPC for :func:`go1study.runner.run`.

    Args:
        config: the :class:`PlannerConfig` (default :func:`tuned`).
        record: keep a :class:`PlanRecorder` of every replan (``controller.recorder``), for the
            fall analysis; it does not change what the planner does.
    """

    name = "mpc"

    def __init__(self, config: PlannerConfig | None = None, *, record: bool = False):
        self.config = tuned() if config is None else config
        if not isinstance(self.config, PlannerConfig):
            raise TypeError(f"config must be a PlannerConfig, got {self.config!r}")
        self.control_dt_s = self.config.control_dt_s
        self.planner: PredictiveSampler | None = None
        self._planner_key = None
        self._next_plan_t = 0.0
        self.record = bool(record)
        self.recorder: PlanRecorder | None = None

    def reset(self, *, model, data, scenario) -> None:
        key = (scenario.scene, scenario.model)
        if self.planner is None or self._planner_key != key:
            if self.planner is not None:
                self.planner.close()
            self.planner = PredictiveSampler(self.config, scenario.scene, model_cfg=scenario.model,
                                             seed=scenario.seed)
            self._planner_key = key
        self.planner.reset(seed=scenario.seed, t0=float(data.time))
        self.planner.reset_stats()
        self.recorder = PlanRecorder() if self.record else None
        self.planner.recorder = self.recorder
        self.planner.set_goal(scenario.command_vx_mps)
        self._next_plan_t = float(data.time)

    def act(self, *, model, data) -> np.ndarray:
        t = float(data.time)
        if t >= self._next_plan_t - 1e-9:
            self.planner.plan(data)
            self._next_plan_t = t + self.config.replan_period_s
        return self.planner.action(t)

    def describe(self) -> dict:
        from go1study.io import config_to_dict

        out = {"controller": self.name, "control_dt_s": self.control_dt_s, "planner": config_to_dict(self.config)}
        if self.planner is not None:
            s = self.planner.stats
            n = max(1, s["replans"])
            out.update(replans=s["replans"], plan_ms_mean=1e3 * s["plan_wall_s"] / n,
                       plan_ms_max=1e3 * s["plan_wall_max_s"],
                       rollout_fraction=s["rollout_wall_s"] / max(1e-12, s["plan_wall_s"]),
                       refined_fraction=s["refined_replans"] / n)
        return out

    def close(self) -> None:
        if self.planner is not None:
            self.planner.close()
            self.planner = None
