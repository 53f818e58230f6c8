"""The final table: every claim's row, Holm's correction across the claims, a verdict and its reason.

* ``agrees``: the difference has the paper's sign and Holm's adjusted p <= 0.05;
* ``disagrees``: the opposite sign, with Holm's adjusted p <= 0.05;
* ``inconclusive``: neither (or no test could be run: the ``why`` column says which).

Claims that the paper makes about falls ("both recover") are counts, outside Holm's
family: ``agrees`` when no trial fell, ``disagrees`` when any did.
:func:`settling_sensitivity` recomputes the settling-time verdicts for several bands;
:func:`bar_problems` lists where a table falls short of the study's bars.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
import pandas as pd

from go1study import stats, survival
from go1study.experiments import summaries
from go1study.experiments.claims.catalogue import CLAIMS, Claim
from go1study.experiments.claims.evaluate import evaluate_claim
from go1study.experiments.results import load_results

#: The columns of :func:`claims_table`, in order.
COLUMNS = ("claim", "experiment", "metric", "compared", "paper_rl", "paper_mpc", "paper_says", "ours_rl", "ours_mpc",
           "n_rl", "n_mpc", "diff", "diff_ci_low", "diff_ci_high", "reference_mean", "test_name", "p_value",
           "p_holm", "verdict", "why", "expected", "rl_by_policy", "notes", "differs_from_paper", "source")
VERDICTS = ("agrees", "disagrees", "inconclusive")


def _p_text(name: str, p: float, p_holm: float) -> str:
    def one(x):
        text = stats.fmt_p(x)
        return text if text.startswith("<") else f"= {text}"

    return f"{name} p {one(p)}, Holm-adjusted p {one(p_holm)}"


# ------------------------------------------------------------------ verdicts
def _verdict(row: dict, alpha: float) -> tuple[str, str]:
    """The verdict and its one-sentence reason."""
    if "_why" in row:
        return "inconclusive", row["_why"]
    if row["expected"] == "none":
        k_a, k_b = row["_k"]
        if k_a == 0 and k_b == 0:
            return "agrees", f"No trial fell: RL {row['ours_rl']}, MPC {row['ours_mpc']}."
        p = stats.fmt_p(row["p_value"])
        return "disagrees", (f"RL: {row['ours_rl']}, MPC: {row['ours_mpc']}, where the paper reports both "
                             f"recovering (Fisher's test of RL against MPC: p {p if p.startswith('<') else '= ' + p}).")
    diff = f"{row['compared']} = {stats.fmt_interval(row['diff'], row['diff_ci_low'], row['diff_ci_high'])}"
    if not np.isfinite(row["p_value"]):
        return "inconclusive", f"{diff}; no {row['test_name']} test: {row.get('_note') or 'too few trials'}."
    verdict = stats.direction_verdict(row["expected"], row["diff"], row["p_holm"], alpha=alpha)
    p = _p_text(row["test_name"], row["p_value"], row["p_holm"])
    sign = "negative" if row["diff"] < 0 else "positive"
    if verdict == "agrees":
        why = f"{diff}: {sign}, as the paper says ({p})."
    elif verdict == "disagrees":
        why = f"{diff}: {sign}, the opposite of the paper ({p})."
    else:
        why = f"{diff}: not shown either way at these n ({p}, above {alpha:g})."
    if row.get("_paper_diff") is not None and np.isfinite(row["diff_ci_low"]) and np.isfinite(row["diff_ci_high"]):
        inside = row["diff_ci_low"] <= row["_paper_diff"] <= row["diff_ci_high"]
        where = "inside" if inside else "outside"
        why = why[:-1] + f"; the paper's {stats.fmt_num(row['_paper_diff'])} lies {where} the interval."
    if row.get("_ranking"):
        why = why[:-1] + f"; RL's joints by {row['_ranking']}."
    return verdict, why


def _family_p(row: dict) -> float:
    """The p-value a row brings to Holm's family: none for the fall counts, whose verdict is the count itself."""
    return np.nan if row["expected"] == "none" else row["p_value"]


def _finish(rows: list[dict], alpha: float) -> pd.DataFrame:
    """Holm's correction over every row with a p-value, then each row's verdict and reason."""
    rows = [dict(r) for r in rows]
    for r, ph in zip(rows, stats.holm([_family_p(r) for r in rows])):
        r["p_holm"] = ph
        r["verdict"], r["why"] = _verdict(r, alpha)
    out = pd.DataFrame(rows).reindex(columns=list(COLUMNS))
    return out.astype({"n_rl": "Int64", "n_mpc": "Int64"})


def claims_table(tables: Mapping[str, pd.DataFrame | None] | None = None, claims: Sequence[Claim] = CLAIMS, *,
                 band_mps: float | None = None, seed: int = 0, curve_resamples: int = survival.N_RESAMPLES,
                 alpha: float = stats.ALPHA) -> pd.DataFrame:
    """The final table: one row per claim, columns :data:`COLUMNS`.

    Holm's correction runs over every claim whose verdict rests on a p-value (the
    fall counts keep Fisher's p for RL against MPC, outside the family). Rows whose
    table is missing are ``inconclusive`` and say which notebook makes the table.

    Args:
        tables: results tables by name; default :func:`load_results`.
        claims: the claims.
        band_mps: the settling band of the settling-time claims (None: the tables' own column).
        seed: the bootstrap seed.
        curve_resamples: bootstrap resamples of the survival-curve claims (fewer in fast mode).
        alpha: the family-wise significance level.
    """
    tables = load_results() if tables is None else tables
    return _finish([evaluate_claim(c, tables, band_mps=band_mps, seed=seed, curve_resamples=curve_resamples)
                    for c in claims], alpha)


def settling_sensitivity(tables: Mapping[str, pd.DataFrame | None] | None = None,
                         bands: Sequence[float] = summaries.SETTLING_BANDS_MPS, claims: Sequence[Claim] = CLAIMS, *,
                         base: pd.DataFrame | None = None, seed: int = 0,
                         curve_resamples: int = survival.N_RESAMPLES, alpha: float = stats.ALPHA) -> pd.DataFrame:
    """Every settling-time verdict recomputed for each settling band, in Holm's whole family.

    The other claims keep their p-values (from ``base``, a :func:`claims_table` of the
    same tables, computed when not given); only the settling times change with the band.

    Returns:
        One row per band-dependent claim: ``claim``, ``metric``, and per band b
        ``diff@b``, ``p_holm@b``, ``verdict@b``; ``changes`` is True where the verdicts differ.
    """
    tables = load_results() if tables is None else tables
    base = claims_table(tables, claims, seed=seed, curve_resamples=curve_resamples, alpha=alpha) \
        if base is None else base
    fixed_p = {c: _family_p({"expected": e, "p_value": float(p)})
               for c, e, p in zip(base["claim"], base["expected"], base["p_value"])}
    moving = [c for c in claims if c.band_dependent]
    out = pd.DataFrame({"claim": [c.id for c in moving], "metric": [c.metric for c in moving]})
    for b in bands:
        rows = {c.id: evaluate_claim(c, tables, band_mps=b, seed=seed) for c in moving}
        p_holm = stats.holm([rows[c.id]["p_value"] if c.id in rows else fixed_p.get(c.id, np.nan) for c in claims])
        for c, ph in zip(claims, p_holm):
            if c.id in rows:
                rows[c.id]["p_holm"] = ph
                rows[c.id]["verdict"] = _verdict(rows[c.id], alpha)[0]
        for key in ("diff", "p_holm", "verdict"):
            out[f"{key}@{b:g}"] = [rows[c.id][key] for c in moving]
    out["changes"] = out[[f"verdict@{b:g}" for b in bands]].nunique(axis=1) > 1
    return out


def bar_problems(claims: pd.DataFrame, *, min_trials: int = 10) -> pd.DataFrame:
    """Where a claims table falls short of the study's bars: one row per (claim, problem); empty when none.

    The bars: every column of :data:`COLUMNS`; a verdict from :data:`VERDICTS`; at least
    ``min_trials`` trials a side (the MPC side only where the claim compares with the MPC); a
    p-value wherever both sides have numbers.
    """
    rows = [{"claim": "—", "problem": f"missing column {c!r}"} for c in COLUMNS if c not in claims.columns]
    if rows:
        return pd.DataFrame(rows, columns=["claim", "problem"])
    for _, r in claims.iterrows():
        if r["verdict"] not in VERDICTS:
            rows.append({"claim": r["claim"], "problem": f"verdict {r['verdict']!r} is not one of {VERDICTS}"})
        for side, needed in (("n_rl", True), ("n_mpc", "MPC" in str(r["compared"]))):
            if needed and (pd.isna(r[side]) or r[side] < min_trials):
                rows.append({"claim": r["claim"], "problem": f"{side} = {r[side]} < {min_trials}"})
        if r["ours_rl"] != "—" and r["ours_mpc"] != "—" and pd.isna(r["p_value"]):
            rows.append({"claim": r["claim"], "problem": "no p-value although both sides have numbers"})
    return pd.DataFrame(rows, columns=["claim", "problem"])
