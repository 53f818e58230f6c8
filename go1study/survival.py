"""The largest push as a survival curve: the probability of surviving a push against its force.

Bisection on the force assumes that a robot which survives a force survives
every smaller one, and it does not hold: a walking robot's fate depends on
where in its stride the push lands. So the study pushes every controller and
direction with a grid of forces over the evaluation seeds and fits survival
probability against force:

* :func:`force_grid` and :func:`curve_design`: the trials to run, one row per
  (controller, policy seed, direction, force, seed);
* :func:`classify_push` and :func:`classify_trial`: each trial is ``survived``
  (no non-foot contact after the push, and vx back within ``band_mps`` of the
  command within ``within_s`` after it), ``fell`` (a non-foot contact after the
  push) or ``skidded`` (on its feet but not walking again: pushed away, sliding);
* :func:`fit_logistic`: a logistic model of survival in force, fitted by
  Firth's penalized maximum likelihood, which is finite even when survivals and
  falls are completely separated by force (the plain maximum-likelihood slope is
  then infinite); :func:`survival_curves` adds the forces at 50 % and 90 %
  survival with cluster-bootstrap 95 % intervals (resampling seeds);
* :func:`force_difference` (and :func:`force_comparison`): one controller's 50 % force
  minus another's, with its bootstrap interval and p-value;
* :func:`paper_procedure`: the paper's own estimate from the same trials (raise
  the force until the robot falls), kept as a second, documented number;
* :func:`plot_survival_curves`: the curves with the paper's values marked.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
import pandas as pd
import scipy.stats as st
from scipy.special import expit, log_expit

from go1study import metrics, seeds
from go1study import stats as statslib
from go1study._validate import check_int, check_positive, check_real

#: The columns of a ``max_push_curve`` table that identify a trial.
DESIGN_COLUMNS = ("controller", "policy_seed", "direction", "force_n", "seed")
#: The outcome columns :func:`classify_push` adds (exactly one of the three is True per valid trial).
OUTCOME_COLUMNS = ("survived", "fell", "skidded")
#: The fewest distinct forces per controller and direction.
MIN_FORCES = 5
#: Resamples of each curve's cluster bootstrap.
N_RESAMPLES = 1999


@dataclass(frozen=True)
class SurvivalRule:
    """When a pushed robot counts as having survived: on its feet and walking again."""

    band_mps: float = 0.2
    """vx must come back within this much of the command (m/s) ..."""
    within_s: float = 2.5
    """... within this long after the push ends (s), and stay there until then."""
    smooth_s: float = 0.2
    """Trailing mean applied to vx first (s): a trot makes the CoM velocity oscillate within each stride."""

    def __post_init__(self):
        check_positive("SurvivalRule.band_mps", self.band_mps)
        check_positive("SurvivalRule.within_s", self.within_s)
        check_real("SurvivalRule.smooth_s", self.smooth_s, min_value=0.0)


# ------------------------------------------------------------------ design
def force_grid(lo_n: float, hi_n: float, n: int = 7, *, step_n: float = 10.0) -> tuple[float, ...]:
    """``n`` evenly spaced forces from ``lo_n`` to ``hi_n`` (N), rounded to ``step_n``; at least :data:`MIN_FORCES`."""
    lo_n = check_real("lo_n", lo_n, min_value=0.0)
    hi_n = check_real("hi_n", hi_n, min_value=lo_n, strict_min=True)
    check_int("n", n, min_value=MIN_FORCES)
    step_n = check_positive("step_n", step_n)
    forces = tuple(dict.fromkeys(float(step_n * round(f / step_n)) for f in np.linspace(lo_n, hi_n, n)))
    if len(forces) < MIN_FORCES:
        raise ValueError(f"the grid {lo_n:g}-{hi_n:g} N rounded to {step_n:g} N has only {len(forces)} distinct "
                         f"forces; need {MIN_FORCES}: widen it or use a smaller step_n")
    return forces


def grid_around(estimate_n: float, n: int = 7, *, low: float = 0.5, high: float = 1.6,
                step_n: float = 10.0) -> tuple[float, ...]:
    """A :func:`force_grid` from ``low`` to ``high`` times a prior estimate of the largest push (N)."""
    check_positive("estimate_n", estimate_n)
    check_real("low", low, min_value=0.0)
    check_real("high", high, min_value=low, strict_min=True)
    return force_grid(low * estimate_n, high * estimate_n, n, step_n=step_n)


def curve_design(grids: Mapping[tuple[str, str], Sequence[float]], seeds_: Sequence[int],
                 policy_seeds: Mapping[str, Sequence[int]] | None = None) -> pd.DataFrame:
    """Every trial of the curves: one row per controller, policy seed, direction, force and seed.

    Args:
        grids: ``(controller, direction) -> forces (N)``, each with at least :data:`MIN_FORCES`
            distinct forces.
        seeds_: evaluation seeds (checked with :func:`go1study.seeds.check_evaluation_seeds`).
        policy_seeds: ``controller -> training seeds`` of the controllers that have several
            trained policies (the RL); the others get ``policy_seed`` NaN.

    Returns:
        Columns :data:`DESIGN_COLUMNS`, sorted.
    """
    seeds.check_evaluation_seeds(list(seeds_), name="curve_design seeds_")
    if not seeds_:
        raise ValueError("seeds_ must hold at least one evaluation seed")
    policy_seeds = dict(policy_seeds or {})
    rows = []
    for (ctrl, direction), forces in grids.items():
        distinct = sorted({float(check_real(f"grids[{ctrl!r}, {direction!r}][]", f, min_value=0.0)) for f in forces})
        if len(distinct) < MIN_FORCES:
            raise ValueError(f"grids[{ctrl!r}, {direction!r}] has {len(distinct)} distinct forces {distinct}; "
                             f"a curve needs at least {MIN_FORCES}")
        for ps in policy_seeds.get(ctrl, [np.nan]):
            rows += [{"controller": ctrl, "policy_seed": ps, "direction": direction, "force_n": f, "seed": int(s)}
                     for f in distinct for s in seeds_]
    return pd.DataFrame(rows, columns=list(DESIGN_COLUMNS))


# ------------------------------------------------------------------ one trial
def classify_push(t, vx, nonfoot_contact, *, push_start_s: float, push_end_s: float, command_vx_mps: float,
                  rule: SurvivalRule = SurvivalRule()) -> dict:
    """Survived, fell or skidded: the outcome of one push trial.

    * **fell**: a non-foot geom touches the ground at or after the push start;
    * **survived**: did not fall, and the smoothed vx enters the band
      ``|vx − command| <= rule.band_mps`` within ``rule.within_s`` after the push
      ends and stays there to that time (``metrics.push_response`` with the
      command as reference);
    * **skidded**: did not fall, and is not back to the command in time.

    A trial that failed before its push has no outcome: all three are False and
    ``failed_before_push`` is True.

    Returns:
        ``survived``, ``fell``, ``skidded``, ``failed_before_push``, ``fall_time_s``
        (NaN without a fall) and ``back_to_command_s`` (time after the push end; inf if not back).
    """
    t = np.asarray(t, dtype=float)
    contact = np.asarray(nonfoot_contact, dtype=bool)
    if len(contact) != len(t):
        raise ValueError(f"nonfoot_contact has {len(contact)} samples but t has {len(t)}")
    push_end_s = check_real("push_end_s", push_end_s, min_value=check_real("push_start_s", push_start_s))
    if t[-1] < push_end_s + rule.within_s - 1e-9:
        raise ValueError(f"the trial ends at {t[-1]:g} s, before the push end + within_s = "
                         f"{push_end_s + rule.within_s:g} s; run it longer (after_push_s >= {rule.within_s:g})")
    before = contact[t < push_start_s].any()
    after = np.flatnonzero(contact & (t >= push_start_s))
    fell = bool(len(after)) and not before
    back = metrics.push_response(t, vx, push_start_s=push_start_s, push_end_s=push_end_s, reference=command_vx_mps,
                                 band=rule.band_mps, window_s=rule.within_s,
                                 smooth_s=rule.smooth_s)["settling_time_s"]
    ok = not before and not fell
    return {"survived": bool(ok and np.isfinite(back)), "fell": fell, "skidded": bool(ok and not np.isfinite(back)),
            "failed_before_push": bool(before), "fall_time_s": float(t[after[0]]) if fell else np.nan,
            "back_to_command_s": back}


def classify_trial(traj, rule: SurvivalRule = SurvivalRule()) -> dict:
    """:func:`classify_push` of a runner ``Trajectory`` with one push (its push and command read from its metadata)."""
    scenario = traj.meta["scenario"]
    if not scenario["pushes"]:
        raise ValueError("the trial has no push; build it with experiments.push_scenario(...)")
    push = scenario["pushes"][0]
    f = traj.frame
    return {"force_n": float(np.linalg.norm(push["force_n"])),
            **classify_push(f["t"], f["vx"], f["nonfoot_contact"], push_start_s=push["start_s"],
                            push_end_s=push["start_s"] + push["duration_s"],
                            command_vx_mps=float(scenario["command_vx_mps"]), rule=rule)}


# ------------------------------------------------------------------ the logistic fit
@dataclass(frozen=True)
class LogisticFit:
    """P(survive | force F) = 1 / (1 + exp(−(intercept + slope·F)))."""

    intercept: float
    """Log-odds of surviving at zero force."""
    slope: float
    """Change of the log-odds per newton (negative when larger pushes are survived less often)."""
    n_trials: int
    """Trials fitted."""
    separated: bool
    """True when force separates survivals from non-survivals completely (or all trials agree):
    the plain maximum-likelihood fit does not exist, Firth's penalized fit still does."""

    def probability(self, force_n) -> np.ndarray:
        """Fitted survival probability at ``force_n``."""
        return expit(self.intercept + self.slope * np.asarray(force_n, dtype=float))

    def force_at(self, probability: float) -> float:
        """The force (N) at which the fitted survival probability falls to ``probability``.

        0 when survival is below ``probability`` even without a push (forces are not
        negative); ``inf`` when it never falls that low (survival does not fall with force).
        """
        check_real("probability", probability, min_value=0.0, max_value=1.0, strict_min=True)
        if probability >= 1.0:
            raise ValueError("probability must be < 1")
        logit = math.log(probability / (1 - probability))
        if self.intercept <= logit:
            return 0.0
        if not self.slope < 0:
            return math.inf
        return float((logit - self.intercept) / self.slope)


def _aggregate(force_n, survived) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    f = np.asarray(force_n, dtype=float)
    y = np.asarray(survived, dtype=float)
    if f.shape != y.shape or f.ndim != 1:
        raise ValueError(f"force_n and survived must be 1-D of one length, got {f.shape} and {y.shape}")
    levels, inverse = np.unique(f, return_inverse=True)
    return levels, np.bincount(inverse, weights=y), np.bincount(inverse).astype(float)


def _firth(z, k, n, *, iterations: int = 100, penalize: bool = True) -> np.ndarray:
    """Newton steps (halved while the penalized likelihood does not increase) on grouped binomial data.

    The model has two parameters, so the Fisher information is a 2×2 matrix, inverted in closed form.
    """
    def info(beta):
        p = expit(beta[0] + beta[1] * z)
        w = n * p * (1 - p)
        a, b, c = w.sum(), (w * z).sum(), (w * z * z).sum()
        return p, w, a, b, c, a * c - b * b

    def objective(beta):
        eta = beta[0] + beta[1] * z
        ll = float(np.sum(k * log_expit(eta) + (n - k) * log_expit(-eta)))
        if penalize:
            det = info(beta)[-1]
            ll += 0.5 * math.log(det) if det > 0 else -math.inf
        return ll

    beta = np.zeros(2)
    current = objective(beta)
    for _ in range(iterations):
        p, w, a, b, c, det = info(beta)
        if not det > 0:
            break
        resid = k - n * p
        if penalize:
            resid = resid + w * (c - 2 * b * z + a * z * z) / det * (0.5 - p)  # hat-matrix diagonal × (1/2 − p)
        u0, u1 = resid.sum(), (resid * z).sum()
        step = np.array([c * u0 - b * u1, a * u1 - b * u0]) / det
        for _ in range(30):
            value = objective(beta + step)
            if value >= current - 1e-12:
                break
            step = step / 2
        else:
            break  # no step improves the (penalized) likelihood: at its maximum
        beta, previous, current = beta + step, current, value
        if np.max(np.abs(step)) < 1e-8 or abs(current - previous) < 1e-12:
            break
    return beta


def is_separated(force_n, survived) -> bool:
    """Whether force separates survivals from non-survivals (completely or at one shared force), or all agree."""
    f, y = np.asarray(force_n, dtype=float), np.asarray(survived, dtype=bool)
    if y.all() or not y.any():
        return True
    return bool(f[y].max() <= f[~y].min() or f[y].min() >= f[~y].max())


def fit_logistic(force_n, survived) -> LogisticFit:
    """Survival probability against force by Firth's penalized maximum likelihood.

    Firth's penalty (half the log-determinant of the Fisher information, a
    Jeffreys prior) shrinks the fit a little toward a flat curve: where the
    data overlap it is the maximum-likelihood fit with its small-sample bias
    removed; where force separates survivals from falls completely it stays
    finite, with a steep slope whose 50 % force lies inside the gap, where
    the plain fit would run off to an infinite slope.

    Args:
        force_n: each trial's force (N).
        survived: each trial's outcome (True: survived).
    """
    levels, k, n = _aggregate(force_n, survived)
    if len(n) == 0:
        raise ValueError("no trials to fit")
    if len(levels) < 2:
        raise ValueError(f"need trials at two forces at least to fit a curve, got only {levels.tolist()} N")
    centre, scale = float(np.average(levels, weights=n)), float(np.ptp(levels))
    b0, b1 = _firth((levels - centre) / scale, k, n)
    return LogisticFit(intercept=float(b0 - b1 * centre / scale), slope=float(b1 / scale), n_trials=int(n.sum()),
                       separated=is_separated(force_n, survived))


def valid_trials(trials: pd.DataFrame) -> pd.DataFrame:
    """The trials that have an outcome: those that did not fail before their push (``failed_before_push``)."""
    missing = [c for c in ("force_n", "survived") if c not in trials.columns]
    if missing:
        raise ValueError(f"trials lacks columns {missing}; has {list(trials.columns)}")
    if "failed_before_push" in trials.columns:
        trials = trials[~trials["failed_before_push"].astype(bool)]
    return trials


def _clusters(trials: pd.DataFrame, cluster: Sequence[str]) -> list[pd.DataFrame]:
    cols = [c for c in cluster if c in trials.columns]
    if not cols:
        raise ValueError(f"trials has none of the cluster columns {list(cluster)}")
    return [g for _, g in trials.groupby(cols, dropna=False, sort=True)]


def _resampled_forces(groups: list[pd.DataFrame], probabilities: Sequence[float]):
    f = [g["force_n"].to_numpy(float) for g in groups]
    y = [g["survived"].to_numpy(bool) for g in groups]

    def statistic(idx):
        idx = np.asarray(idx, dtype=int)
        ff, yy = np.concatenate([f[i] for i in idx]), np.concatenate([y[i] for i in idx])
        if len(np.unique(ff)) < 2:
            return np.full(len(probabilities), np.nan)
        fit = fit_logistic(ff, yy)
        return np.array([fit.force_at(p) for p in probabilities])

    return statistic


def survival_curves(trials: pd.DataFrame, *, by: Sequence[str] = ("controller", "direction"),
                    cluster: Sequence[str] = ("policy_seed", "seed"), probabilities: Sequence[float] = (0.5, 0.9),
                    seed: int = 0, n_resamples: int = N_RESAMPLES,
                    confidence: float = statslib.CONFIDENCE) -> pd.DataFrame:
    """One fitted curve per ``by`` group, with the force at each survival probability and its interval.

    The intervals come from a cluster bootstrap (``scipy.stats.bootstrap``,
    percentile method, seeded): whole clusters (by default each policy and
    trial seed, with all its forces) are resampled, so the interval carries the
    seed-to-seed variation, not only the trial-to-trial one. A resample whose
    survival does not fall with force gives an infinite force, which can make an
    interval's upper end infinite.

    Returns:
        Per group: ``n_trials``, ``n_seeds``, ``n_forces``, ``n_survived``, ``n_fell``,
        ``n_skidded``, ``intercept``, ``slope_per_n``, ``separated``, ``min_force_n``,
        ``max_force_n`` and, for each probability q (in %), ``f<q>_n``, ``f<q>_low``, ``f<q>_high``
        and ``f<q>_in_grid`` (the estimate lies inside the tested forces, not extrapolated).
    """
    trials = valid_trials(trials)
    check_int("seed", seed, min_value=0)
    rows = []
    for key, g in trials.groupby(list(by), sort=False):
        key = key if isinstance(key, tuple) else (key,)
        fit = fit_logistic(g["force_n"], g["survived"].astype(bool))
        groups = _clusters(g, cluster)
        row = dict(zip(by, key))
        row.update(n_trials=len(g), n_seeds=len(groups), n_forces=g["force_n"].nunique(),
                   n_survived=int(g["survived"].sum()),
                   n_fell=int(g["fell"].sum()) if "fell" in g else np.nan,
                   n_skidded=int(g["skidded"].sum()) if "skidded" in g else np.nan,
                   intercept=fit.intercept, slope_per_n=fit.slope, separated=fit.separated,
                   min_force_n=float(g["force_n"].min()), max_force_n=float(g["force_n"].max()))
        lows = highs = [np.nan] * len(probabilities)
        if len(groups) >= 2:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                res = st.bootstrap((np.arange(len(groups)),), _resampled_forces(groups, probabilities),
                                   vectorized=False, n_resamples=n_resamples, method="percentile",
                                   confidence_level=confidence, rng=np.random.default_rng(seed))
            lows, highs = np.atleast_1d(res.confidence_interval.low), np.atleast_1d(res.confidence_interval.high)
        for p, lo, hi in zip(probabilities, lows, highs):
            q = f"f{round(100 * p)}"
            est = fit.force_at(p)
            row.update({f"{q}_n": est, f"{q}_low": float(lo), f"{q}_high": float(hi),
                        f"{q}_in_grid": bool(row["min_force_n"] <= est <= row["max_force_n"])})
        rows.append(row)
    return pd.DataFrame(rows)


def force_difference(a: pd.DataFrame, b: pd.DataFrame, *, probability: float = 0.5,
                     cluster: Sequence[str] = ("policy_seed", "seed"), seed: int = 0,
                     n_resamples: int = N_RESAMPLES, confidence: float = statslib.CONFIDENCE) -> statslib.Comparison:
    """The force at ``probability`` survival of trials ``a`` minus that of ``b``, by cluster bootstrap.

    Both sides are resampled by cluster, each on its own (``scipy.stats.bootstrap``
    with two samples, percentile interval, seeded). The p-value inverts the
    interval: twice the smaller share of resampled differences on either side
    of zero (so p < 0.05 exactly when the 95 % interval excludes zero), no smaller
    than ``1 / (n_resamples + 1)``. :func:`force_comparison` also gives each side's interval.
    """
    return force_comparison(a, b, probability=probability, cluster=cluster, seed=seed, n_resamples=n_resamples,
                            confidence=confidence)[0]


def force_comparison(a: pd.DataFrame, b: pd.DataFrame, *, probability: float = 0.5,
                     cluster: Sequence[str] = ("policy_seed", "seed"), seed: int = 0,
                     n_resamples: int = N_RESAMPLES, confidence: float = statslib.CONFIDENCE):
    """:func:`force_difference` and, from the same resamples, each side's force with its interval.

    Returns:
        ``(comparison, (force_a, low_a, high_a), (force_b, low_b, high_b))``.
    """
    a, b = valid_trials(a), valid_trials(b)
    fa = fit_logistic(a["force_n"], a["survived"].astype(bool))
    fb = fit_logistic(b["force_n"], b["survived"].astype(bool))
    ea, eb = fa.force_at(probability), fb.force_at(probability)
    ga, gb = _clusters(a, cluster), _clusters(b, cluster)
    base = dict(test_name=f"cluster bootstrap of the {round(100 * probability)} % force", diff=float(ea - eb),
                n_a=len(ga), n_b=len(gb))
    if len(ga) < 2 or len(gb) < 2:
        return (statslib.Comparison(ci_low=np.nan, ci_high=np.nan, p_value=np.nan,
                                    note="fewer than two seeds on a side: no interval", **base),
                (ea, np.nan, np.nan), (eb, np.nan, np.nan))
    sa, sb = _resampled_forces(ga, [probability]), _resampled_forces(gb, [probability])

    def statistic(ia, ib):
        x, y = float(sa(ia)[0]), float(sb(ib)[0])
        return np.array([x, y, x - y])

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = st.bootstrap((np.arange(len(ga)), np.arange(len(gb))), statistic, vectorized=False,
                           n_resamples=n_resamples, method="percentile", confidence_level=confidence,
                           rng=np.random.default_rng(seed))
    lo, hi = res.confidence_interval.low, res.confidence_interval.high
    dist = res.bootstrap_distribution[2]
    dist = dist[~np.isnan(dist)]
    p = min(1.0, 2 * min(np.mean(dist <= 0), np.mean(dist >= 0))) if len(dist) else np.nan
    p = max(p, 1.0 / (len(dist) + 1)) if len(dist) else p
    notes = [f"{side} fit separated (Firth)" for side, fit in (("a", fa), ("b", fb)) if fit.separated]
    cmp = statslib.Comparison(ci_low=float(lo[2]), ci_high=float(hi[2]), p_value=float(p), note="; ".join(notes),
                              **base)
    return cmp, (ea, float(lo[0]), float(hi[0])), (eb, float(lo[1]), float(hi[1]))


def coverage(trials: pd.DataFrame, *, min_forces: int = MIN_FORCES, min_seeds: int = 10) -> pd.DataFrame:
    """Per controller and direction: distinct forces, seeds, policy seeds and trials, and whether
    the curve has at least ``min_forces`` forces and ``min_seeds`` seeds (``ok``)."""
    check_int("min_forces", min_forces, min_value=2)
    check_int("min_seeds", min_seeds, min_value=1)
    g = valid_trials(trials).groupby(["controller", "direction"], sort=False)
    out = pd.DataFrame({"n_forces": g["force_n"].nunique(), "n_seeds": g["seed"].nunique(),
                        "n_policy_seeds": g["policy_seed"].nunique() if "policy_seed" in trials else 0,
                        "n_trials": g.size()}).reset_index()
    out["ok"] = (out["n_forces"] >= min_forces) & (out["n_seeds"] >= min_seeds)
    return out


def fmt_force(force_n: float, low: float, high: float, *, tried: tuple[float, float]) -> str:
    """A force with its interval, ``"m [lo, hi] N"``, or where it lies beyond the forces ``tried`` (min, max)."""
    lo_f, hi_f = tried
    if force_n < lo_f:
        return f"below the forces tried (< {lo_f:g} N)"
    if force_n > hi_f:
        return f"above the forces tried (> {hi_f:g} N)"
    return f"{statslib.fmt_interval(force_n, low, high)} N"


def empirical_survival(trials: pd.DataFrame, *, by: Sequence[str] = ("controller", "direction")) -> pd.DataFrame:
    """Per group and force: ``k`` survived of ``n``, the fraction and its Wilson interval, and the skids and falls."""
    trials = valid_trials(trials)
    rows = []
    for key, g in trials.groupby([*by, "force_n"], sort=True):
        k, n = int(g["survived"].sum()), len(g)
        frac, lo, hi = statslib.proportion_ci(k, n)
        rows.append({**dict(zip([*by, "force_n"], key)), "survived": k, "n": n, "fraction": frac, "low": lo,
                     "high": hi, "fell": int(g["fell"].sum()) if "fell" in g else np.nan,
                     "skidded": int(g["skidded"].sum()) if "skidded" in g else np.nan})
    return pd.DataFrame(rows)


def paper_procedure(trials: pd.DataFrame, *, by: Sequence[str] = ("controller", "policy_seed", "direction", "seed")
                    ) -> pd.DataFrame:
    """The paper's estimate from the grid: raise the force until the robot fails, per seed.

    Returns:
        Per ``by`` group: ``max_before_fall_n`` (the largest force below the first
        fall, raising the force through the grid: the paper's rule, where a skid
        is no failure), ``max_before_failure_n`` (the same where a skid also ends
        the search: this study's survival rule) and ``non_monotone`` (a larger force
        was survived after the first failure). NaN where the smallest force already
        fails; the largest force where none does.
    """
    trials = valid_trials(trials)
    rows = []
    for key, g in trials.groupby(list(by), dropna=False, sort=True):
        g = g.sort_values("force_n")
        f, ok = g["force_n"].to_numpy(float), g["survived"].to_numpy(bool)
        fell = g["fell"].to_numpy(bool) if "fell" in g else ~ok

        def before_first(bad):
            i = np.flatnonzero(bad)
            if not len(i):
                return float(f[-1])
            return float(f[i[0] - 1]) if i[0] > 0 else np.nan

        first_bad = np.flatnonzero(~ok)
        rows.append({**dict(zip(by, key)), "max_before_fall_n": before_first(fell),
                     "max_before_failure_n": before_first(~ok),
                     "non_monotone": bool(len(first_bad) and ok[first_bad[0]:].any())})
    return pd.DataFrame(rows)


# ------------------------------------------------------------------ the plot
def plot_survival_curves(trials: pd.DataFrame, curves: pd.DataFrame | None = None, *,
                         paper: Mapping[str, Mapping[str, float]] | None = None,
                         palette: Mapping[str, str] | None = None,
                         directions: Sequence[str] = ("+x", "-x", "+y", "-y")):
    """Survival probability against push force, one panel per direction.

    Points: the fraction survived at each force with its Wilson interval;
    lines: the logistic fits; a bar at 50 %: the 50 % force and its bootstrap
    interval; dashed verticals: the paper's largest push (``paper[controller][direction]``).

    Returns:
        The matplotlib figure.
    """
    import matplotlib.pyplot as plt

    curves = survival_curves(trials, n_resamples=199) if curves is None else curves
    emp = empirical_survival(trials)
    labels = list(dict.fromkeys(trials["controller"]))
    colours = dict(palette or {})
    cycle = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for i, c in enumerate(labels):
        colours.setdefault(c, cycle[i % len(cycle)])
    directions = [d for d in directions if d in set(trials["direction"])]
    fig, axes = plt.subplots(1, len(directions), figsize=(3.8 * len(directions), 4.2), sharey=True, squeeze=False)
    for ax, d in zip(axes[0], directions):
        for c in labels:
            colour = colours[c]
            e = emp[(emp["controller"] == c) & (emp["direction"] == d)]
            if e.empty:
                continue
            ax.errorbar(e["force_n"], e["fraction"], yerr=[e["fraction"] - e["low"], e["high"] - e["fraction"]],
                        fmt="o", color=colour, ms=4, capsize=2, label=f"{c} (fraction survived)")
            row = curves[(curves["controller"] == c) & (curves["direction"] == d)]
            marks = [paper[x][d] for x in labels if paper and d in paper.get(x, {})]
            hi = max([float(e["force_n"].max()), *marks])
            if not row.empty:
                r = row.iloc[0]
                grid = np.linspace(0.0, 1.1 * hi, 200)
                ax.plot(grid, expit(r["intercept"] + r["slope_per_n"] * grid), color=colour, lw=1.5)
                if r["min_force_n"] <= r["f50_n"] <= r["max_force_n"]:  # not drawn where extrapolated
                    lo, up = r["f50_low"], r["f50_high"]
                    xerr = [[r["f50_n"] - lo], [up - r["f50_n"]]] if np.isfinite(lo) and np.isfinite(up) else None
                    ax.errorbar([r["f50_n"]], [0.5], xerr=xerr, fmt="s", color=colour, ms=5, capsize=3)
            if paper and c in paper and d in paper[c]:
                ax.axvline(paper[c][d], color=colour, ls="--", lw=1, label=f"paper {c}: {paper[c][d]:g} N")
        ax.set_title(f"push along {d.replace('-', '−')}")
        ax.set_xlabel("push force (N), 0.2 s")
        ax.set_ylim(-0.05, 1.05)
        ax.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.22), ncol=2)
    axes[0][0].set_ylabel("P(survive)")
    fig.suptitle("Survival probability against push force (squares: 50 % force, 95 % interval)")
    fig.tight_layout()
    return fig
