"""The tests behind the study's claims, thin over ``scipy.stats``.

Each comparison of two samples ``a`` and ``b`` returns a :class:`Comparison`:
the estimated difference ``a − b``, its 95 % interval, the test's p-value and
the sample sizes. The tests:

* :func:`welch`: Welch's t (unequal variances), the interval from the t
  quantile with Welch–Satterthwaite degrees of freedom;
* :func:`mann_whitney`: Mann–Whitney U for skewed metrics, the difference of
  medians with a bootstrap interval;
* :func:`settling_comparison`: settling times that may never settle inside
  the observation window (right-censored there): the log-rank test, the
  difference of restricted means (a trial that never settles counts as the
  window) with a bootstrap interval, and Kaplan–Meier medians;
* :func:`fisher_falls`: falls as k of n, Fisher's exact test, the difference
  of proportions with Newcombe's score interval;
* :func:`compare_fall_rates`: falls per minute walked, for walks of unequal length (a walk ends
  at its fall): the Poisson E-test, the difference of rates with a MOVER interval;
* :func:`one_sample_t`: a sample against a constant;
* :func:`bootstrap_diff`: a seeded bootstrap interval of any statistic's difference;
* :func:`holm`: Holm's step-down correction across claims (scipy has none).

Formatters print falls as ``k of n`` and estimates as ``m [lo, hi]``.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
import scipy.stats as st

from go1study._validate import check_int, check_real

#: The confidence level of every interval the study prints.
CONFIDENCE = 0.95
#: The family-wise error rate of the claims' verdicts (after Holm's correction).
ALPHA = 0.05
#: Bootstrap resamples (each interval is seeded, so it is the same on every run).
N_RESAMPLES = 9999


@dataclass(frozen=True)
class Comparison:
    """The result of comparing sample ``a`` with sample ``b`` (or with a constant)."""

    test_name: str
    """The test, in words (e.g. ``"Welch t"``)."""
    diff: float
    """The estimated difference ``a − b`` (of means, medians, proportions, ... as the test says)."""
    ci_low: float
    """Lower end of the 95 % interval of ``diff`` (NaN when it cannot be computed)."""
    ci_high: float
    """Upper end of the 95 % interval of ``diff``."""
    p_value: float
    """Two-sided p-value (NaN when the test cannot be run, e.g. fewer than two trials a side)."""
    n_a: int
    """Trials in ``a``."""
    n_b: int
    """Trials in ``b`` (0 against a constant)."""
    statistic: float = math.nan
    """The test statistic (t, U, the log-rank z, or the odds ratio)."""
    df: float = math.nan
    """Degrees of freedom of a t test."""
    t_quantile: float = math.nan
    """The t quantile that sets the interval's half-width (``t_quantile × SE``)."""
    note: str = ""
    """What a reader needs beside the numbers (censoring, no variance, ...)."""


def _sample(name: str, values) -> np.ndarray:
    x = np.asarray(values, dtype=float).ravel()
    if np.isnan(x).any():
        raise ValueError(f"{name} holds NaN; drop missing trials before comparing (got {x.tolist()[:8]})")
    return x


def _finite(name: str, values) -> np.ndarray:
    x = _sample(name, values)
    if not np.isfinite(x).all():
        raise ValueError(f"{name} holds infinite values; use settling_comparison for times that never settle")
    return x


def _check_confidence(confidence: float) -> float:
    return check_real("confidence", confidence, min_value=0.0, max_value=1.0, strict_min=True)


def mean_ci(values, *, confidence: float = CONFIDENCE, method: str = "t",
            seed: int = 0) -> tuple[float, float, float]:
    """Mean and its interval: ``(mean, low, high)``; NaN ends for fewer than two values.

    Args:
        method: ``"t"`` (the t interval) or ``"bootstrap"`` (seeded percentile bootstrap,
            for skewed metrics such as variances: it stays inside the data's range).
    """
    x = _finite("values", values)
    _check_confidence(confidence)
    if method not in ("t", "bootstrap"):
        raise ValueError(f"method must be 't' or 'bootstrap', got {method!r}")
    if len(x) == 0:
        return math.nan, math.nan, math.nan
    m = float(x.mean())
    if len(x) < 2:
        return m, math.nan, math.nan
    if method == "bootstrap":
        if np.ptp(x) == 0:
            return m, m, m
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            res = st.bootstrap((x,), np.mean, n_resamples=N_RESAMPLES, confidence_level=confidence,
                               method="percentile", rng=np.random.default_rng(seed))
        return m, float(res.confidence_interval.low), float(res.confidence_interval.high)
    half = float(st.t.ppf(0.5 + confidence / 2, len(x) - 1) * x.std(ddof=1) / math.sqrt(len(x)))
    return m, m - half, m + half


def welch(a, b, *, confidence: float = CONFIDENCE) -> Comparison:
    """Welch's t test of ``mean(a) − mean(b)`` with its t interval.

    The interval is ``diff ± t_quantile × SE`` with Welch–Satterthwaite
    degrees of freedom (``scipy.stats.ttest_ind(equal_var=False)``). With fewer
    than two trials a side, or no variance on either side, there is no test:
    p and the interval are NaN and ``note`` says why.
    """
    a, b = _finite("a", a), _finite("b", b)
    _check_confidence(confidence)
    diff = float(a.mean() - b.mean()) if len(a) and len(b) else math.nan
    base = dict(test_name="Welch t", diff=diff, n_a=len(a), n_b=len(b))
    if len(a) < 2 or len(b) < 2:
        return Comparison(ci_low=math.nan, ci_high=math.nan, p_value=math.nan,
                          note="fewer than two trials on a side: no test", **base)
    if a.var(ddof=1) == 0 and b.var(ddof=1) == 0:
        return Comparison(ci_low=math.nan, ci_high=math.nan, p_value=math.nan,
                          note="no variance on either side: no t test", **base)
    res = st.ttest_ind(a, b, equal_var=False)
    ci = res.confidence_interval(confidence_level=confidence)
    return Comparison(ci_low=float(ci.low), ci_high=float(ci.high), p_value=float(res.pvalue),
                      statistic=float(res.statistic), df=float(res.df),
                      t_quantile=float(st.t.ppf(0.5 + confidence / 2, res.df)), **base)


def one_sample_t(a, value: float, *, confidence: float = CONFIDENCE) -> Comparison:
    """One-sample t test of ``mean(a) − value`` with its t interval."""
    a = _finite("a", a)
    value = check_real("value", value)
    _check_confidence(confidence)
    diff = float(a.mean() - value) if len(a) else math.nan
    base = dict(test_name="one-sample t", diff=diff, n_a=len(a), n_b=0)
    if len(a) < 2 or a.var(ddof=1) == 0:
        return Comparison(ci_low=math.nan, ci_high=math.nan, p_value=math.nan,
                          note="fewer than two trials or no variance: no test", **base)
    res = st.ttest_1samp(a, value)
    ci = res.confidence_interval(confidence_level=confidence)
    return Comparison(ci_low=float(ci.low) - value, ci_high=float(ci.high) - value, p_value=float(res.pvalue),
                      statistic=float(res.statistic), df=float(res.df),
                      t_quantile=float(st.t.ppf(0.5 + confidence / 2, res.df)), **base)


def bootstrap_diff(a, b, statistic: Callable = np.mean, *, seed: int = 0, n_resamples: int = N_RESAMPLES,
                   confidence: float = CONFIDENCE, method: str = "BCa") -> tuple[float, float, float]:
    """``statistic(a) − statistic(b)`` and its bootstrap interval: ``(diff, low, high)``.

    ``scipy.stats.bootstrap`` resamples each sample on its own (unpaired),
    seeded with ``seed``. Where BCa cannot be computed (a degenerate
    resample distribution) the percentile interval is used; where every
    resample gives the same difference, the interval is that point. Fewer than
    two values on a side: NaN ends.

    Args:
        statistic: a function of one 1-D array that accepts ``axis=-1``
            (``np.mean``, ``np.median``, ...).
    """
    a, b = _finite("a", a), _finite("b", b)
    check_int("seed", seed, min_value=0)
    check_int("n_resamples", n_resamples, min_value=99)
    _check_confidence(confidence)
    if len(a) == 0 or len(b) == 0:
        return math.nan, math.nan, math.nan
    diff = float(statistic(a) - statistic(b))
    if len(a) < 2 or len(b) < 2:
        return diff, math.nan, math.nan

    def stat(x, y, axis=-1):
        return statistic(x, axis=axis) - statistic(y, axis=axis)

    for how in dict.fromkeys((method, "percentile")):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            res = st.bootstrap((a, b), stat, n_resamples=n_resamples, confidence_level=confidence, method=how,
                               vectorized=True, rng=np.random.default_rng(seed))
        lo, hi = float(res.confidence_interval.low), float(res.confidence_interval.high)
        if np.isfinite(lo) and np.isfinite(hi):
            return diff, lo, hi
        dist = res.bootstrap_distribution
        if np.ptp(dist) == 0:
            return diff, float(dist[0]), float(dist[0])
    return diff, math.nan, math.nan


def mann_whitney(a, b, *, seed: int = 0, confidence: float = CONFIDENCE) -> Comparison:
    """Mann–Whitney U test (two-sided) with ``median(a) − median(b)`` and its bootstrap interval."""
    a, b = _finite("a", a), _finite("b", b)
    diff, lo, hi = bootstrap_diff(a, b, np.median, seed=seed, confidence=confidence)
    base = dict(test_name="Mann-Whitney U", diff=diff, ci_low=lo, ci_high=hi, n_a=len(a), n_b=len(b))
    if len(a) < 2 or len(b) < 2:
        return Comparison(p_value=math.nan, note="fewer than two trials on a side: no test", **base)
    res = st.mannwhitneyu(a, b, alternative="two-sided")
    return Comparison(p_value=float(res.pvalue), statistic=float(res.statistic), **base)


def censored(values, *, censor_at: float) -> st.CensoredData:
    """Times as ``scipy.stats.CensoredData``: a value ``>= censor_at`` (or ``inf``) is right-censored there."""
    x = _sample("values", values)
    censor_at = check_real("censor_at", censor_at, min_value=0.0, strict_min=True)
    return st.CensoredData(uncensored=x[x < censor_at], right=np.full(int((x >= censor_at).sum()), censor_at))


def km_median(values, *, censor_at: float) -> float:
    """Kaplan–Meier median of times censored at ``censor_at`` (``inf``: half never settle in the window)."""
    data = censored(values, censor_at=censor_at)
    if data.num_censored() == len(data):
        return math.inf
    sf = st.ecdf(data).sf
    below = np.flatnonzero(sf.probabilities <= 0.5)
    return float(sf.quantiles[below[0]]) if len(below) else math.inf


def settling_comparison(a, b, *, censor_at: float, seed: int = 0, confidence: float = CONFIDENCE) -> Comparison:
    """Settling times ``a`` against ``b`` when some never settle (``inf``) inside a window of ``censor_at`` s.

    Every time at or beyond the window is censored there. The test is the
    log-rank test (``scipy.stats.logrank`` on ``CensoredData``). The
    difference is of restricted means: each time capped at the window, so a
    trial that never settles counts as the whole window; with one common
    censoring time this is also the Kaplan–Meier restricted mean. Its interval
    is a seeded bootstrap. ``note`` gives the Kaplan–Meier medians and how many
    never settled.
    """
    a, b = _sample("a", a), _sample("b", b)
    censor_at = check_real("censor_at", censor_at, min_value=0.0, strict_min=True)
    ca, cb = np.minimum(a, censor_at), np.minimum(b, censor_at)
    diff, lo, hi = bootstrap_diff(ca, cb, np.mean, seed=seed, confidence=confidence)
    na_inf, nb_inf = int((a >= censor_at).sum()), int((b >= censor_at).sum())
    note = (f"never settled in {censor_at:g} s: {na_inf} of {len(a)} vs {nb_inf} of {len(b)}; Kaplan-Meier medians "
            f"{_fmt_time(km_median(a, censor_at=censor_at), censor_at)} vs "
            f"{_fmt_time(km_median(b, censor_at=censor_at), censor_at)}") if len(a) and len(b) else ""
    base = dict(test_name="log-rank", diff=diff, ci_low=lo, ci_high=hi, n_a=len(a), n_b=len(b), note=note)
    if len(a) < 2 or len(b) < 2:
        return Comparison(p_value=math.nan, **{**base, "note": "fewer than two trials on a side: no test"})
    if na_inf == len(a) and nb_inf == len(b):
        return Comparison(p_value=math.nan, **{**base, "note": "no trial settled on either side: no test"})
    res = st.logrank(censored(a, censor_at=censor_at), censored(b, censor_at=censor_at))
    return Comparison(p_value=float(res.pvalue), statistic=float(res.statistic), **base)


def _fmt_time(t: float, censor_at: float) -> str:
    return f"> {censor_at:g} s" if not np.isfinite(t) else f"{t:.3g} s"


def proportion_ci(k: int, n: int, *, confidence: float = CONFIDENCE) -> tuple[float, float, float]:
    """``(k/n, low, high)`` with the Wilson score interval (``scipy.stats.binomtest``)."""
    k, n = check_int("k", k, min_value=0), check_int("n", n, min_value=0)
    if k > n:
        raise ValueError(f"k must be <= n, got k={k}, n={n}")
    if n == 0:
        return math.nan, math.nan, math.nan
    ci = st.binomtest(k, n).proportion_ci(confidence_level=confidence, method="wilson")
    return k / n, float(ci.low), float(ci.high)


def _mover(a: tuple[float, float, float], b: tuple[float, float, float]) -> tuple[float, float, float]:
    """``(a − b, low, high)`` from two ``(estimate, low, high)`` intervals: the MOVER (Newcombe's
    hybrid) interval of a difference, which keeps each side's own asymmetric interval."""
    (ea, la, ua), (eb, lb, ub) = a, b
    d = ea - eb
    return d, d - math.sqrt((ea - la) ** 2 + (ub - eb) ** 2), d + math.sqrt((ua - ea) ** 2 + (eb - lb) ** 2)


def _difference(test_name: str, a: tuple, b: tuple, *, n_a: int, n_b: int, missing: str, test: Callable,
                note: str) -> Comparison:
    """The :class:`Comparison` of two estimates with their intervals: the MOVER interval of the
    difference and ``test()``'s p-value and statistic (NaN, with ``missing`` as the note, when a
    side has no data)."""
    if missing:
        return Comparison(test_name=test_name, diff=math.nan, ci_low=math.nan, ci_high=math.nan, p_value=math.nan,
                          n_a=n_a, n_b=n_b, note=missing)
    d, lo, hi = _mover(a, b)
    res = test()
    return Comparison(test_name=test_name, diff=d, ci_low=lo, ci_high=hi, p_value=float(res.pvalue),
                      statistic=float(res.statistic), n_a=n_a, n_b=n_b, note=note)


def fisher_falls(k_a: int, n_a: int, k_b: int, n_b: int, *, confidence: float = CONFIDENCE) -> Comparison:
    """Falls ``k_a`` of ``n_a`` against ``k_b`` of ``n_b``: Fisher's exact test (two-sided).

    The difference is of proportions, ``k_a/n_a − k_b/n_b``, with Newcombe's
    hybrid score interval built from the two Wilson intervals (finite even at
    0 of n, where a Wald or bootstrap interval collapses).
    """
    pa, la, ua = proportion_ci(k_a, n_a, confidence=confidence)
    pb, lb, ub = proportion_ci(k_b, n_b, confidence=confidence)
    return _difference("Fisher exact", (pa, la, ua), (pb, lb, ub), n_a=n_a, n_b=n_b,
                       missing="no trials on a side" if n_a == 0 or n_b == 0 else "",
                       test=lambda: st.fisher_exact([[k_a, n_a - k_a], [k_b, n_b - k_b]]),
                       note=f"{fmt_k_of_n(k_a, n_a)} vs {fmt_k_of_n(k_b, n_b)}")


def fall_rate(k: int, exposure_min: float, *, confidence: float = CONFIDENCE) -> tuple[float, float, float]:
    """``(k / exposure, low, high)``: falls per minute walked, with Garwood's exact Poisson interval."""
    k = check_int("k", k, min_value=0)
    check_real("exposure_min", exposure_min, min_value=0.0)
    if exposure_min == 0:
        return math.nan, math.nan, math.nan
    alpha = 1.0 - _check_confidence(confidence)
    low = 0.0 if k == 0 else st.chi2.ppf(alpha / 2, 2 * k) / 2
    high = st.chi2.ppf(1 - alpha / 2, 2 * k + 2) / 2
    return k / exposure_min, float(low / exposure_min), float(high / exposure_min)


def compare_fall_rates(k_a: int, minutes_a: float, k_b: int, minutes_b: float, *, n_a: int = 0, n_b: int = 0,
                       confidence: float = CONFIDENCE) -> Comparison:
    """Falls ``k_a`` in ``minutes_a`` of walking against ``k_b`` in ``minutes_b``: the rate of falls
    per minute, for trials that end at their fall (so their lengths differ).

    The test is the Poisson E-test (``scipy.stats.poisson_means_test``, two-sided); the difference
    of rates has the MOVER interval built from the two Garwood intervals (as :func:`fisher_falls`
    builds Newcombe's from two Wilson intervals). ``n_a`` and ``n_b`` are the walks on each side,
    kept for the record.
    """
    ra, la, ua = fall_rate(k_a, minutes_a, confidence=confidence)
    rb, lb, ub = fall_rate(k_b, minutes_b, confidence=confidence)
    return _difference("Poisson E-test", (ra, la, ua), (rb, lb, ub), n_a=n_a, n_b=n_b,
                       missing="no walking on a side" if minutes_a == 0 or minutes_b == 0 else "",
                       test=lambda: st.poisson_means_test(k_a, minutes_a, k_b, minutes_b),
                       note=f"{k_a} falls in {minutes_a:.1f} min vs {k_b} in {minutes_b:.1f} min")


def holm(p_values: Sequence[float]) -> np.ndarray:
    """Holm's step-down adjusted p-values, in the input order; NaN entries stay NaN and are not counted.

    With the m finite p-values sorted, p(1) <= ... <= p(m), the adjusted value
    of the i-th is max over j <= i of min(1, (m − j + 1) · p(j)). Rejecting
    where the adjusted value is <= alpha controls the family-wise error rate
    at alpha.
    """
    p = np.asarray(p_values, dtype=float).ravel()
    ok = ~np.isnan(p)
    if ((p[ok] < 0) | (p[ok] > 1)).any():
        raise ValueError(f"p_values must lie in [0, 1], got {p[ok].tolist()}")
    out = np.full(p.shape, np.nan)
    idx = np.flatnonzero(ok)
    order = idx[np.argsort(p[idx], kind="stable")]
    m = len(order)
    running = 0.0
    for rank, i in enumerate(order):
        running = max(running, min(1.0, (m - rank) * p[i]))
        out[i] = running
    return out


def direction_verdict(expected: str, diff: float, p: float, *, alpha: float = ALPHA) -> str:
    """``agrees``, ``disagrees`` or ``inconclusive``: does ``diff`` (a − b) have the expected sign, significantly?

    Args:
        expected: ``"<"`` (the paper says a < b, so ``diff < 0``) or ``">"``.
        diff: the estimated difference.
        p: its (Holm-adjusted) p-value; NaN gives ``inconclusive``.
        alpha: the significance level.
    """
    if expected not in ("<", ">"):
        raise ValueError(f"expected must be '<' or '>', got {expected!r}")
    if not (np.isfinite(p) and np.isfinite(diff)) or p > alpha or diff == 0:
        return "inconclusive"
    return "agrees" if (diff < 0) == (expected == "<") else "disagrees"


# ------------------------------------------------------------------ formatting
def fmt_k_of_n(k: int, n: int) -> str:
    """Falls (or any count) as ``"k of n"``."""
    k, n = check_int("k", k, min_value=0), check_int("n", n, min_value=0)
    if k > n:
        raise ValueError(f"k must be <= n, got k={k}, n={n}")
    return f"{k} of {n}"


def fmt_num(x: float, digits: int = 3) -> str:
    """A number with ``digits`` significant digits; ``—`` for NaN, ``∞`` for infinity."""
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return "—"
    if math.isinf(x):
        return "∞" if x > 0 else "−∞"
    return f"{x:.{digits}g}"


def fmt_interval(estimate: float, low: float, high: float, digits: int = 3) -> str:
    """``"m [lo, hi]"``; without an interval (NaN ends) just ``"m"``."""
    if not (np.isfinite(low) and np.isfinite(high)):
        return fmt_num(estimate, digits)
    return f"{fmt_num(estimate, digits)} [{fmt_num(low, digits)}, {fmt_num(high, digits)}]"


def fmt_mean_ci(values, digits: int = 3, *, confidence: float = CONFIDENCE, method: str = "t") -> str:
    """The mean of ``values`` with its interval (:func:`mean_ci`), ``"m [lo, hi]"`` (NaN dropped; ``—`` when empty)."""
    x = np.asarray(values, dtype=float)
    x = x[~np.isnan(x)]
    if len(x) == 0:
        return "—"
    return fmt_interval(*mean_ci(x, confidence=confidence, method=method), digits=digits)


def fmt_p(p: float) -> str:
    """A p-value: three significant digits, ``< 0.001`` below that, ``—`` when there is none."""
    if p is None or not np.isfinite(p):
        return "—"
    return "< 0.001" if p < 0.001 else f"{p:.3g}"
