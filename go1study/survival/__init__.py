"""The largest push as a survival curve: the probability of surviving a push against its force.

Bisection on the force assumes that a robot which survives a force survives
every smaller one, and it does not hold: a walking robot's fate depends on
where in its stride the push lands. So the study pushes every controller and
direction with a grid of forces over the evaluation seeds and fits survival
probability against force:

* :mod:`~go1study.survival.design`: :func:`force_grid` and :func:`curve_design`, the
  trials to run, one row per (controller, policy seed, direction, force, seed);
  :func:`coverage` says whether a table holds enough forces and seeds;
* :mod:`~go1study.survival.outcomes`: :func:`classify_push` and :func:`classify_trial`:
  each trial is ``survived`` (no non-foot contact after the push, and vx back within
  ``band_mps`` of the command within ``within_s`` after it), ``fell`` (a non-foot contact
  after the push) or ``skidded`` (on its feet but not walking again: pushed away,
  sliding); :func:`paper_procedure` is the paper's own estimate from the same trials
  (raise the force until the robot falls), kept as a second, documented number;
* :mod:`~go1study.survival.fit`: :func:`fit_logistic`, a logistic model of survival in
  force fitted by Firth's penalized maximum likelihood, finite even when survivals and
  falls are completely separated by force; :func:`survival_curves` adds the forces at
  50 % and 90 % survival with cluster-bootstrap 95 % intervals (resampling seeds);
  :func:`force_difference` (and :func:`force_comparison`): one controller's 50 % force
  minus another's, with its bootstrap interval and p-value;
* :mod:`~go1study.survival.plot`: :func:`plot_survival_curves`, the curves with the
  paper's values marked.
"""

from go1study.survival.design import DESIGN_COLUMNS, MIN_FORCES, coverage, curve_design, force_grid, grid_around
from go1study.survival.fit import (
    N_RESAMPLES,
    LogisticFit,
    fit_logistic,
    fmt_force,
    force_comparison,
    force_difference,
    is_separated,
    survival_curves,
)
from go1study.survival.outcomes import (
    OUTCOME_COLUMNS,
    SurvivalRule,
    classify_push,
    classify_trial,
    empirical_survival,
    paper_procedure,
    valid_trials,
)
from go1study.survival.plot import plot_survival_curves

__all__ = ["DESIGN_COLUMNS", "MIN_FORCES", "N_RESAMPLES", "OUTCOME_COLUMNS", "LogisticFit", "SurvivalRule",
           "classify_push", "classify_trial", "coverage", "curve_design", "empirical_survival", "fit_logistic",
           "fmt_force", "force_comparison", "force_difference", "force_grid", "grid_around", "is_separated",
           "paper_procedure", "plot_survival_curves", "survival_curves", "valid_trials"]
