"""Predictive-sampling settings (:class:`PlannerConfig`) and the study's presets."""

from __future__ import annotations

import dataclasses
import os
from dataclasses import dataclass, field

from go1study import costs as costlib
from go1study import model as go1
from go1study._validate import check_choice, check_int, check_positive, check_real
from go1study.planner.splines import INTERPOLATIONS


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
    goal_ramp_s: float = 0.0
    """The velocity goal rises linearly from 0 to the command over this much simulated time from
    the trial's start (0: the command from the first replan), so the first strides start slowly."""
    velocity_integral_gain: float = 0.0
    """Integral action on the forward speed (1/s; 0: off): before each replan the velocity goal
    becomes the command plus an offset that integrates ``gain × (command − measured vx)``, so the
    walk settles on the command instead of below it (offset-free tracking: the cost's other terms
    hold the planned speed under its goal)."""
    velocity_integral_band_mps: float = 0.2
    """The offset integrates only while |command − vx| is below this (m/s): the start and a push
    are left to the planner, and do not wind the offset up."""
    velocity_integral_limit_mps: float = 0.15
    """The offset stays within ± this (m/s)."""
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
    """Compute on demand: run what a replan does after its first round (the further ``iterations``
    and the cross-entropy refinement) only while the first round's best cost is above this
    multiple of its running baseline (a stumble or a push), and for ``refine_hold_s`` after (0: at
    every replan), to spend the compute only where it is needed. The baseline is an exponential
    average, over ``refine_baseline_s`` of simulated time, of the best costs of the replans that
    ran one round. Off in every preset (variants: ``data/ablations/planner.csv`` and
    ``data/ablations/mpc_compute.csv``)."""
    refine_hold_s: float = 0.5
    """Compute on demand: keep the extra rounds on this long after the cost last crossed the ratio (s)."""
    refine_baseline_s: float = 1.0
    """Compute on demand: time constant of the cost baseline (s)."""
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
        check_real("PlannerConfig.goal_ramp_s", self.goal_ramp_s, min_value=0.0, max_value=60.0)
        check_real("PlannerConfig.velocity_integral_gain", self.velocity_integral_gain, min_value=0.0,
                   max_value=100.0)
        check_positive("PlannerConfig.velocity_integral_band_mps", self.velocity_integral_band_mps)
        check_real("PlannerConfig.velocity_integral_limit_mps", self.velocity_integral_limit_mps, min_value=0.0,
                   max_value=2.0)
        check_int("PlannerConfig.refine_iterations", self.refine_iterations, min_value=0, max_value=20)
        check_int("PlannerConfig.n_elite", self.n_elite, min_value=1)
        check_real("PlannerConfig.refine_cost_ratio", self.refine_cost_ratio, min_value=0.0)
        if 0.0 < self.refine_cost_ratio <= 1.0:
            raise ValueError(f"PlannerConfig.refine_cost_ratio must be 0 (every round at every replan) or above 1, "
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


def oneround() -> PlannerConfig:
    """The study's MPC before :func:`study`: :func:`tuned` with two cost terms more, integral action
    on the speed and a cold-started planning solver, one round of predictive sampling per replan.

    * ``foot_placement`` (weight 20, free within 6 cm of the home offset: a trot's stride) keeps
      the feet under the hips; the falls of :func:`tuned` came with trailing legs and legs
      striking each other.
    * ``calf_clearance`` (weight :data:`CALF_CLEARANCE_WEIGHT`, 3 cm) keeps the bottom of each
      lower calf off the terrain: the falls left after that were a calf laid on the ground beside
      a foot sunk centimetres deep, which the feet-only planning model cannot see.
    * ``velocity_integral_gain`` (:data:`VELOCITY_INTEGRAL_GAIN`): with the feet kept under the
      hips the walk settled below the command; the integral action raises the goal until it does not.
    * ``planning_warmstart=False``: the same physics to the solver's tolerance in fewer solver
      iterations, so each replan is cheaper.

    It walks and holds most pushes, but after a push its speed came back to the command within 2 s
    in few of them (``data/results/mpc_reliability.csv``)."""
    cost = costlib.walking().with_weight("foot_placement", 20.0).with_weight("calf_clearance", CALF_CLEARANCE_WEIGHT)
    return dataclasses.replace(tuned(), cost=cost, planning_warmstart=False,
                               velocity_integral_gain=VELOCITY_INTEGRAL_GAIN)


def study() -> PlannerConfig:
    """The study's MPC, used by every comparison notebook: :func:`oneround` with two rounds of
    predictive sampling per replan, the speed term weighed 3 times and exploration 0.1.

    At one round per replan a heavier speed term returns the walk to the command sooner after a
    push but falls more; the second round (each resampling around the first round's winner, which
    stays a candidate) pays for it with twice the rollouts. Still plain predictive sampling: the
    rounds emulate MuJoCo MPC planning several times between two physics steps. Chosen in
    ``notebooks/06_mpc_reliability.py`` from ``data/ablations/mpc_compute.csv`` (tuning seeds); its
    bars on the evaluation seeds: ``data/results/mpc_reliability.csv``."""
    base = oneround()
    return dataclasses.replace(base, exploration=0.1, iterations=2,
                               cost=base.cost.with_weight("velocity", STUDY_VELOCITY_WEIGHT))


#: Weight of the speed term in :func:`study`: three times :func:`oneround`'s.
STUDY_VELOCITY_WEIGHT = 3.0


#: Weight of ``calf_clearance`` in :func:`oneround`: three times the knee and shin clearance terms',
#: which a calf on the ground beside a sunken foot slipped past.
CALF_CLEARANCE_WEIGHT = 3000.0

#: Gain of :func:`oneround`'s integral action on the speed (1/s): the offset settles in a few seconds,
#: well below a stride's frequency.
VELOCITY_INTEGRAL_GAIN = 1.0


PRESETS = {"paper": paper, "tuned": tuned, "refined": refined, "fast": fast, "oneround": oneround,
           "study": study}
