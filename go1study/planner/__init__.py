"""Predictive sampling, as in MuJoCo MPC, in Python over ``mujoco.rollout``.

Every ``replan_period_s`` of *simulated* time the planner:

1. reads the true state of the simulation;
2. makes N candidate plans, each a spline of K knots over the horizon:
   candidate 0 is the previous best plan resampled at the current time (so
   the plan never gets worse), the others add Gaussian noise of
   ``std = exploration × half the control range`` at every knot, clamped to
   the range;
3. rolls all candidates out on a planning model (the same robot and terrain
   without what no cost reads, optionally with feet-only collisions and fewer
   solver iterations: :func:`~go1study.planner.sampler.planning_model`) with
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

from go1study.planner.config import (PRESETS, PlannerConfig, fast, oneround, paper, refined, study, tuned,
                                     with_refinement)
from go1study.planner.controller import MPCController, PlanRecorder
from go1study.planner.sampler import PredictiveSampler
from go1study.planner.splines import INTERPOLATIONS, interpolate, interpolation_matrix

__all__ = ["INTERPOLATIONS", "MPCController", "PRESETS", "PlanRecorder", "PlannerConfig", "PredictiveSampler",
           "fast", "interpolate", "interpolation_matrix", "oneround", "paper", "refined", "study", "tuned", "with_refinement"]
