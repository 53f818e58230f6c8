"""Survival against force: Firth's logistic fit, the 50 % and 90 % forces and their cluster-bootstrap intervals."""

from __future__ import annotations

import math
import warnings
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pandas as pd
import scipy.stats as st
from scipy.special import expit, log_expit

from go1study import stats as statslib
from go1study._validate import check_int, check_real
from go1study.survival.outcomes import valid_trials

#: Resamples of each curve's cluster bootstrap.
N_RESAMPLES = 1999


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


def fmt_force(force_n: float, low: float, high: float, *, tried: tuple[float, float]) -> str:
    """A force with its interval, ``"m [lo, hi] N"``, or where it lies beyond the forces ``tried`` (min, max)."""
    lo_f, hi_f = tried
    if force_n < lo_f:
        return f"below the forces tried (< {lo_f:g} N)"
    if force_n > hi_f:
        return f"above the forces tried (> {hi_f:g} N)"
    return f"{statslib.fmt_interval(force_n, low, high)} N"
