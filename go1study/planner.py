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
    refine_iterations: int = 0
    """Extra cross-entropy iterations per replan (0: plain predictive sampling)."""
    keep_elites: int = 0
    """Refinement: candidates 1..k are the previous replan's runners-up, resampled at the
    current time, instead of fresh noise (0: plain predictive sampling)."""
    antithetic: bool = False
    """Refinement: draw the noise in mirrored pairs (+e, -e) around the nominal plan.
    (With ``keep_elites=8`` at exploration 0.1 it fell in 5 of 5 20 s walks: off by default.)"""
    perturb_first_knot: bool = True
    """Add noise to the knot at the current time too (MJPC). False keeps every candidate's
    immediate action on the nominal plan, so the executed targets do not jump by the noise at
    every replan; later knots still explore and reach the present through the next replans.
    Measured with ``tuned()``: False falls within 3 s in 5 of 5 seeds (the planner loses its
    feedback), so it stays True."""
    wide_exploration: float = 0.0
    """Refinement: the second half of the noisy candidates explore with this std (fraction of half
    the control range) instead of ``exploration``, so each replan tries both small corrections and
    large ones (0: every candidate uses ``exploration``). Tried on the 9 push trials that
    ``tuned()`` misses and 3 walks of 20 s: 0.3 beside exploration 0.15 fell in 3 of the 9 and in
    2 of the 3 walks; beside exploration 0.1, in 4 of the 9 (walks fine). Off in ``tuned()``."""
    n_elite: int = 4
    """Cross-entropy: candidates averaged into the next mean."""
    refine_samples: int | None = None
    """Refinement: candidates per cross-entropy iteration, the previous winner included (None:
    ``n_samples``). Tried at 16 in :func:`refined` (48 rollouts a replan, not 64): on the 150 N
    pushes of notebooks 05-06, 1 of 20 fell (-y, seed 1, at 5.8 s) and 18 of 20 met the push bar
    (:func:`refined`: 0 and 20), and 1 of 5 plain 20 s walks fell (seed 4, at 13.8 s); its
    real-time factor was 0.47-0.58 where :func:`tuned` reached 0.62-0.66 and the refinement with
    warm start and joint friction on 0.30-0.33 in the same run. With the joint friction kept, 1 of
    the 9 push trials :func:`tuned` misses fell (real-time factor 0.43-0.57 in the same runs)."""
    refine_cost_ratio: float = 0.0
    """Refinement on demand: run the cross-entropy iterations only while the first round's best
    cost is above this multiple of its running baseline (a stumble or a push), and for
    ``refine_hold_s`` after (0: refine at every replan). The baseline is an exponential average,
    over ``refine_baseline_s`` of simulated time, of the best costs of the replans that did not
    refine. Along a push trial of :func:`tuned` the best cost sat at 6-17, rose to 25-30 at a
    small stumble, to 260-600 at a bad one it survived, and to about 100 under the 150 N push.
    Tried with :func:`refined`'s refinement at ratio 2 and a 0.5 s hold (warm start off, joint
    friction kept): it refined in 6-21 % of the replans of 5 walks of 20 s, and 1 of them fell
    (seed 1, at 9.2 s), which neither :func:`tuned` nor :func:`refined` does; of the 20 push
    trials, 2 fell (-y seed 3, -x seed 0) and 14 met the push bar (refining at every replan with
    warm start and friction on: 1 and 19; :func:`tuned`: 3 and 11). Off in every preset."""
    refine_hold_s: float = 0.5
    """Refinement on demand: keep refining this long after the cost last crossed the ratio (s)."""
    refine_baseline_s: float = 1.0
    """Refinement on demand: time constant of the cost baseline (s)."""
    planning_warmstart: bool = True
    """Start the planning model's constraint solver from the last step's accelerations (MuJoCo's
    default). False starts it from the unconstrained ones instead: the same solution to the
    solver's tolerance (after 30 steps, positions agree to about 1e-5 and velocities to about 1e-3)
    in fewer Newton iterations along a walk (2.8
    instead of 3.9 per step), so a batch of 32 rollouts of 30 steps took 10.0 instead of 10.8-11.8
    ms on 2 threads and 16.9-17.9 instead of 20.8-21.1 ms on one. Off in :func:`refined`; on in
    :func:`paper` and :func:`tuned`, whose numbers were measured with it."""
    planning_frictionloss: bool = True
    """Keep the joints' dry friction (0.2 N·m per joint in the shipped MJCF) in the planning model.
    False drops it there only: 12 fewer constraint rows per step (6.2 instead of 18.2 in the
    rollouts of a walk), a batch of 32 rollouts in 9.3 instead of 11.8 ms on 2 threads, and a slightly
    different model (joints up to 0.09 rad and the trunk 9 mm apart after the 0.3 s horizon).
    Off in :func:`refined` (its docstring has what that measured) and with ``refine_samples``;
    on in :func:`paper` and :func:`tuned`."""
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


def paper() -> PlannerConfig:
    """The authors' MJPC settings: 10 candidates, 0.35 s, 0.01 s, 3 cubic knots, exploration 0.1, their cost."""
    return PlannerConfig(n_samples=10, horizon_s=0.35, planning_timestep_s=0.01, n_knots=3,
                         interpolation="cubic", exploration=0.1, cost=costlib.paper_task())


def tuned() -> PlannerConfig:
    """What walks here: 32 candidates, 0.3 s, 4 cubic knots, exploration 0.15, the walking cost.

    Candidates, horizon and knots come from the sweep in notebooks/03_mpc_tuning.py. Its 5 s
    walks cannot see the falls that came 7-15 s into a 20 s walk, so exploration and the
    planning model's friction cone were then chosen on 5 seeds x 20 s: exploration 0.1 fell in
    3 of 5, 0.05 in 5 of 5, 0.15 in none, 0.2 in 1 of 5. The larger noise gives the planner
    more authority over the immediate action, which is how it catches a stumble. The
    pyramidal cone makes each planning step about 1.45x cheaper than the simulation's
    elliptic one, with no more falls (at exploration 0.1: 4 of 5 elliptic, 3 of 5 pyramidal).

    Tried against the 150 N pushes, on the 9 of 20 push trials (notebooks 05 and 06) where this
    preset fails or is slow to get back to 0.5 m/s (3 of them fall): velocity weight 3 fell in 3,
    balance weight 2 in 3 (all in seed 2's walk, before its push), 48 candidates in 3, a 0.4 s
    horizon with 5 knots in 1 (but it fell in 2 of 3 plain 20 s walks, at about 16 s), 0.4 s with
    velocity weight 3 in 6. None was kept: each moves the failures around rather than removing them.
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

    The derivative-free refinement the study keeps beside plain predictive sampling (the paper's
    method and the default of the comparison). After the 32 sampled candidates are scored, 31 new
    ones are drawn around the mean of the best 4 with half the spread, and the better winner is
    kept: 64 rollouts a replan instead of 32. The planning model leaves out the joints' dry
    friction (``planning_frictionloss=False``) and starts its constraint solver from the
    unconstrained accelerations (``planning_warmstart=False``); the simulation keeps both.

    Measured through the runner on the 150 N x 0.2 s pushes of notebooks 05-06 (5 seeds x 4
    directions, 10 s trials): none fell and all 20 met the push bar, where :func:`tuned` fails 3
    and meets 11. On the same trials for seeds 5-9, 2 of 20 fell (-y seeds 8 and 9, at 9.6 and
    7.6 s, after getting back to 0.5 m/s) and 18 met the bar. In 10 walks of 20 s (seeds 0-9) none
    fell: vx 0.484-0.499 m/s, vy variance 0.0026-0.0043 m²/s², ``metrics.gait_pattern`` schedule
    agreement 0.61-0.67 (:func:`tuned`: 0.56-0.58).

    Speed: ``benchmarks/bench_mpc_rtf.py`` on 2 cores measured a real-time factor of 0.57-0.60 on
    its 4 s walk and 0.54-0.61 on its push trial in two runs (16.0-17.8 ms per replan, the
    longest 29.8 ms), where :func:`tuned` ran at 0.89-0.90 in the same runs: about two thirds of
    :func:`tuned`'s speed for twice its rollouts. The lighter model is what pays for it: the same
    refinement with warm start and joint friction on ran at 0.42 (23.5 ms per replan) beside it.
    This machine kind's speed drifts; on the day :func:`tuned` ran at 0.73-0.78, two thirds of
    that is 0.49-0.52, so this preset sits near the 0.5 bar, above it on every run measured.

    Before this preset had the lighter planning model (the same refinement, warm start and joint
    friction on) it fell in 1 of the 20 pushes (+y, seed 4, at 7.7 s), met the bar in 19, walked
    5 of 5 (vx 0.484-0.501 m/s) and ran at 0.41-0.42 of real time in ``benchmarks/bench_mpc_rtf.py``
    (0.73-0.78 for :func:`tuned` in the same run). The variants of it that were measured on the way
    are in the docstrings of ``PlannerConfig.refine_samples``, ``refine_cost_ratio``,
    ``planning_warmstart`` and ``planning_frictionloss``.

    The gain is not just the doubled compute. On the 9 push trials :func:`tuned` misses (3 falls),
    64 plain candidates fell in 6 (three of them are seed 2's walk, which falls at 2.5 s, before
    its push), where the refinement (warm start and friction on) fell in 1. 16 candidates + 1
    iteration (32 rollouts, :func:`tuned`'s compute) fell in 3, all of them seed 1's walk at 3.5 s.
    Replanning every 0.02 s instead of 0.01 s (back to :func:`tuned`'s compute per simulated
    second) fell in 4 of the 9 and in 3 of 3 plain 20 s walks: replanning often matters more than
    sampling more. A 0.015 s planning step (20 steps a rollout) fell in 1 and missed the bar in 2
    of the 9, and 0.02 s fell in a plain walk at 2.4 s.
    """
    return with_refinement(tuned())


PRESETS = {"paper": paper, "tuned": tuned, "refined": refined}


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
        nominal = knots[0].copy()
        fresh = self.N - 1 - kept
        if self.config.antithetic:
            half = self.rng.standard_normal(((fresh + 1) // 2, self.K, self.model.nu))
            noise = np.concatenate([half, -half])[:fresh]
        else:
            noise = self.rng.standard_normal((fresh, self.K, self.model.nu))
        noise[: fresh // 2] *= self.sigma
        noise[fresh // 2:] *= self.sigma_wide
        np.clip(nominal + noise, self.lo, self.hi, out=knots[1 + kept:])
        costs = self._rollout(knots)
        best = int(np.argmin(costs))
        best_knots, best_cost = knots[best].copy(), costs[best]
        if self.config.keep_elites:
            order = [i for i in np.argsort(costs) if i != best and np.isfinite(costs[i])]
            self.runners_up = knots[order[: self.config.keep_elites]].copy()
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
        self.plan_knots, self.plan_t0, self.best_cost = best_knots, t, float(best_cost)
        self.last_costs = costs.copy()
        self.stats["replans"] += 1
        wall = _time.perf_counter() - wall0
        self.stats["plan_wall_s"] += wall
        self.stats["plan_wall_max_s"] = max(self.stats["plan_wall_max_s"], wall)
        return self.best_cost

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


class MPCController:
    """Predictive-sampling MPC for :func:`go1study.runner.run`.

    Args:
        config: the :class:`PlannerConfig` (default :func:`tuned`).
    """

    name = "mpc"

    def __init__(self, config: PlannerConfig | None = None):
        self.config = tuned() if config is None else config
        if not isinstance(self.config, PlannerConfig):
            raise TypeError(f"config must be a PlannerConfig, got {self.config!r}")
        self.control_dt_s = self.config.control_dt_s
        self.planner: PredictiveSampler | None = None
        self._planner_key = None
        self._next_plan_t = 0.0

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
