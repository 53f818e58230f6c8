"""The statistics behind the claims: against scipy.stats and against cases worked by hand."""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.stats as st

from go1study import stats

A = [1.0, 2.0, 3.0, 4.0]
B = [2.0, 3.0, 5.0, 7.0, 9.0]


def test_welch_matches_hand_worked_numbers():
    # By hand: means 2.5 and 5.2; variances 5/3 and 8.2; SE² = 5/12 + 1.64; Welch–Satterthwaite df.
    se2 = (5 / 3) / 4 + 8.2 / 5
    df = se2**2 / (((5 / 3) / 4) ** 2 / 3 + (8.2 / 5) ** 2 / 4)
    out = stats.welch(A, B)
    assert out.diff == pytest.approx(-2.7)
    assert out.statistic == pytest.approx(-2.7 / math.sqrt(se2))
    assert out.df == pytest.approx(df) and out.df == pytest.approx(5.7922, abs=1e-4)
    q = st.t.ppf(0.975, df)
    assert out.t_quantile == pytest.approx(q)
    assert (out.ci_low, out.ci_high) == pytest.approx((-2.7 - q * math.sqrt(se2), -2.7 + q * math.sqrt(se2)))
    assert out.p_value == pytest.approx(2 * st.t.sf(2.7 / math.sqrt(se2), df))
    assert out.p_value == pytest.approx(st.ttest_ind(A, B, equal_var=False).pvalue)
    assert (out.n_a, out.n_b, out.test_name) == (4, 5, "Welch t")


def test_welch_without_a_test():
    assert math.isnan(stats.welch([1.0], B).p_value)
    flat = stats.welch([1.0, 1.0], [2.0, 2.0])
    assert flat.diff == -1.0 and math.isnan(flat.p_value) and "no variance" in flat.note
    with pytest.raises(ValueError, match="infinite"):
        stats.welch([1.0, math.inf], B)
    with pytest.raises(ValueError, match="NaN"):
        stats.welch([1.0, math.nan], B)


def test_one_sample_t_against_scipy():
    out = stats.one_sample_t(A, 3.0)
    ref = st.ttest_1samp(A, 3.0)
    ci = ref.confidence_interval()
    assert out.diff == pytest.approx(-0.5) and out.p_value == pytest.approx(ref.pvalue)
    assert (out.ci_low, out.ci_high) == pytest.approx((ci.low - 3.0, ci.high - 3.0))


def test_mean_ci_is_the_t_interval():
    m, lo, hi = stats.mean_ci(B)
    ref = st.t.interval(0.95, len(B) - 1, loc=np.mean(B), scale=st.sem(B))
    assert m == pytest.approx(5.2) and (lo, hi) == pytest.approx(ref)
    assert math.isnan(stats.mean_ci([2.0])[1]) and stats.mean_ci([2.0])[0] == 2.0
    skewed = [1e-4, 2e-4, 1.5e-4, 3e-3, 1.2e-4]
    assert stats.mean_ci(skewed)[1] < 0  # the t interval of a variance can reach below zero ...
    m, lo, hi = stats.mean_ci(skewed, method="bootstrap")
    ref = st.bootstrap((np.array(skewed),), np.mean, method="percentile", rng=np.random.default_rng(0))
    assert min(skewed) <= lo < m < hi <= max(skewed)  # ... the bootstrap interval stays in the data's range
    assert (lo, hi) == pytest.approx((ref.confidence_interval.low, ref.confidence_interval.high))
    with pytest.raises(ValueError, match="method must be"):
        stats.mean_ci(B, method="z")


def test_bootstrap_diff_is_seeded_and_matches_scipy():
    rng = np.random.default_rng(3)
    a, b = rng.normal(1.0, 1.0, 30), rng.normal(0.0, 1.0, 25)
    d, lo, hi = stats.bootstrap_diff(a, b, seed=7, n_resamples=999)
    ref = st.bootstrap((a, b), lambda x, y, axis=-1: x.mean(axis) - y.mean(axis), n_resamples=999,
                       rng=np.random.default_rng(7), method="BCa")
    assert d == pytest.approx(a.mean() - b.mean())
    assert (lo, hi) == pytest.approx((ref.confidence_interval.low, ref.confidence_interval.high))
    assert stats.bootstrap_diff(a, b, seed=7, n_resamples=999) == (d, lo, hi)
    assert lo < d < hi


def test_bootstrap_diff_degenerate_cases():
    assert stats.bootstrap_diff([1.0, 1.0, 1.0], [0.5, 0.5]) == (0.5, 0.5, 0.5)
    d, lo, hi = stats.bootstrap_diff([1.0], [0.0, 2.0])
    assert d == 0.0 and math.isnan(lo) and math.isnan(hi)


def test_mann_whitney_against_scipy():
    a, b = [0.1, 0.2, 0.25, 3.0, 0.3], [0.5, 0.6, 0.7, 0.9, 4.0]
    out = stats.mann_whitney(a, b)
    ref = st.mannwhitneyu(a, b, alternative="two-sided")
    assert out.p_value == pytest.approx(ref.pvalue) and out.statistic == ref.statistic
    assert out.diff == pytest.approx(np.median(a) - np.median(b)) and out.ci_low <= out.diff <= out.ci_high


def test_logrank_matches_hand_worked_case():
    # a settles at 1 and 2 s; b at 3 s and never (censored at the 4 s window).
    # Hand: O_a = 2, E_a = 2/4 + 1/3 + 0 = 0.8333, V = 0.25 + 0.2222 + 0 = 0.4722; z = 1.1667 / sqrt(0.4722).
    z = (2 - (0.5 + 1 / 3)) / math.sqrt(0.25 + 2 / 9)
    out = stats.settling_comparison([1.0, 2.0], [3.0, math.inf], censor_at=4.0)
    assert abs(out.statistic) == pytest.approx(z) and out.p_value == pytest.approx(2 * st.norm.sf(z))
    assert out.test_name == "log-rank"
    # Restricted means: (1 + 2) / 2 against (3 + 4) / 2.
    assert out.diff == pytest.approx(1.5 - 3.5)
    assert "1 of 2" in out.note and "0 of 2" in out.note


def test_settling_comparison_censors_at_the_window():
    times = [0.4, 0.5, 0.6, math.inf, 2.5]  # 2.5 s is past a 2 s window: censored as well
    data = stats.censored(times, censor_at=2.0)
    assert data.num_censored() == 2 and len(data) == 5
    none = stats.settling_comparison([math.inf] * 3, [math.inf] * 3, censor_at=2.0)
    assert math.isnan(none.p_value) and none.diff == 0.0


def test_km_median_by_hand():
    # Survival after 1, 2, 3 s: 0.8, 0.6, 0.4, so the median is 3 s; with two of three censored it is never reached.
    assert stats.km_median([1.0, 2.0, 3.0, math.inf, math.inf], censor_at=4.0) == 3.0
    assert stats.km_median([1.0, math.inf, math.inf], censor_at=4.0) == math.inf
    assert stats.km_median([math.inf] * 2, censor_at=4.0) == math.inf


def test_fall_rate_has_garwoods_exact_interval_by_hand():
    # No fall in 2 minutes: the upper end is -ln(0.025) / 2 per minute; one fall in 1 minute: the
    # lower end is -ln(0.975) per minute.
    assert stats.fall_rate(0, 2.0) == pytest.approx((0.0, 0.0, -math.log(0.025) / 2))
    rate, low, _ = stats.fall_rate(1, 1.0)
    assert rate == 1.0 and low == pytest.approx(-math.log(0.975))
    assert all(math.isnan(x) for x in stats.fall_rate(0, 0.0))
    with pytest.raises(ValueError, match="exposure_min"):
        stats.fall_rate(1, -1.0)


def test_compare_fall_rates_is_scipys_e_test_with_an_interval_around_the_difference():
    c = stats.compare_fall_rates(8, 10.0, 1, 10.0, n_a=10, n_b=10)
    assert c.p_value == pytest.approx(st.poisson_means_test(8, 10.0, 1, 10.0).pvalue)
    assert c.p_value < 0.05 and c.diff == pytest.approx(0.7) and c.ci_low < 0.7 < c.ci_high
    assert c.ci_low > 0  # a clear difference: the interval excludes zero
    same = stats.compare_fall_rates(3, 10.0, 6, 20.0)
    assert same.diff == pytest.approx(0.0) and same.p_value > 0.9 and same.ci_low < 0 < same.ci_high
    assert (c.n_a, c.n_b) == (10, 10)
    assert math.isnan(stats.compare_fall_rates(1, 0.0, 1, 1.0).p_value)


def test_fisher_falls_matches_hand_worked_case():
    # 0 of 10 against 5 of 10: each extreme table has probability C(10,5)/C(20,5) = 252/15504.
    out = stats.fisher_falls(0, 10, 5, 10)
    assert out.p_value == pytest.approx(2 * 252 / 15504)
    assert out.diff == pytest.approx(-0.5) and out.ci_low < -0.5 < out.ci_high < 0
    assert out.note == "0 of 10 vs 5 of 10"
    assert out.p_value == pytest.approx(st.fisher_exact([[0, 10], [5, 5]]).pvalue)


def test_newcombe_interval_of_the_published_example():
    # Newcombe (1998), method 10: 56/70 against 48/80 gives 0.0524 to 0.3339.
    out = stats.fisher_falls(56, 70, 48, 80)
    assert out.diff == pytest.approx(0.2)
    assert (out.ci_low, out.ci_high) == pytest.approx((0.0524, 0.3339), abs=5e-4)


def test_wilson_interval_by_hand():
    z2 = st.norm.ppf(0.975) ** 2
    assert stats.proportion_ci(0, 10) == pytest.approx((0.0, 0.0, z2 / (10 + z2)))
    with pytest.raises(ValueError, match="k must be <= n"):
        stats.proportion_ci(3, 2)


def test_holm_by_hand():
    # Sorted 0.005, 0.01, 0.03, 0.04 -> 4·0.005, 3·0.01, 2·0.03, max(1·0.04, 0.06).
    assert stats.holm([0.01, 0.04, 0.03, 0.005]) == pytest.approx([0.03, 0.06, 0.06, 0.02])
    out = stats.holm([math.nan, 0.01, 0.04])
    assert math.isnan(out[0]) and out[1:] == pytest.approx([0.02, 0.04])
    assert stats.holm([0.6, 0.9]) == pytest.approx([1.0, 1.0])
    with pytest.raises(ValueError, match=r"\[0, 1\]"):
        stats.holm([1.5])


@pytest.mark.parametrize("expected, diff, p, verdict", [
    ("<", -1.0, 0.01, "agrees"), ("<", 1.0, 0.01, "disagrees"), (">", 1.0, 0.01, "agrees"),
    (">", -1.0, 0.2, "inconclusive"), ("<", -1.0, math.nan, "inconclusive"), ("<", 0.0, 0.0, "inconclusive"),
])
def test_direction_verdict(expected, diff, p, verdict):
    assert stats.direction_verdict(expected, diff, p) == verdict


def test_formatters():
    assert stats.fmt_k_of_n(1, 3) == "1 of 3"
    assert stats.fmt_interval(0.374, 0.335, 0.4131) == "0.374 [0.335, 0.413]"
    assert stats.fmt_interval(2.0, math.nan, math.nan) == "2"
    assert stats.fmt_mean_ci([1.0, 2.0, 3.0]).startswith("2 [")
    assert stats.fmt_mean_ci([]) == "—"
    assert stats.fmt_p(0.0004) == "< 0.001" and stats.fmt_p(0.01234) == "0.0123" and stats.fmt_p(math.nan) == "—"
    with pytest.raises(ValueError, match="k must be <= n"):
        stats.fmt_k_of_n(4, 3)
