"""One claim put to its test: both sides, the difference with its interval, and the p-value.

:func:`evaluate_claim` selects each side's trials from the claim's results table (response
metrics only from trials that did not fall), runs the claim's test (:mod:`go1study.stats`, or
the survival curves of :mod:`go1study.survival` for the largest push) and gives the claim's row
before Holm's correction (:mod:`~go1study.experiments.claims.table` applies it).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping

import numpy as np
import pandas as pd

from go1study import stats, survival
from go1study.experiments import summaries
from go1study.experiments.claims.catalogue import DIFFERENCES, Claim
from go1study.experiments.results import RESULT_TABLES


# ------------------------------------------------------------------ selecting trials
def _select(frame: pd.DataFrame, filters) -> pd.DataFrame:
    mask = pd.Series(True, index=frame.index)
    for col, value in filters:
        if col not in frame.columns:
            return frame.iloc[0:0]
        s = frame[col]
        mask &= s.astype(str).str.lower() == str(value).lower() if isinstance(value, bool) else s == value
    return frame[mask]


def _table(tables: Mapping[str, pd.DataFrame | None], name: str) -> pd.DataFrame | None:
    table = tables.get(name)
    if table is None and name in ("push_x", "push_y"):
        table = tables.get("pushes")  # the four directions in one table
    return table


def _sides(claim: Claim) -> tuple[tuple, tuple | float]:
    lhs = claim.lhs if claim.lhs is not None else tuple(claim.where) + (("controller", "RL"),)
    rhs = claim.rhs if claim.rhs is not None else tuple(claim.where) + (("controller", "MPC"),)
    return lhs, rhs


def _label(filters) -> str:
    if not isinstance(filters, tuple):
        return f"{filters:g}"
    shown = [str(v) for c, v in filters if c in ("controller", "scene")]
    return " ".join(shown) or "all"


def _trials(table: pd.DataFrame, filters, claim: Claim) -> pd.DataFrame:
    rows = _select(table, filters)
    if claim.responses_only and "failed" in rows.columns:
        rows = rows[~rows["failed"].astype(str).str.lower().eq("true")]
    return rows


def _values(rows: pd.DataFrame, claim: Claim, column: str) -> np.ndarray:
    v = rows[column].astype(float)
    if claim.minus is not None:
        v = v - rows[claim.minus].astype(float)
    return v.dropna().to_numpy()


def _bools(rows: pd.DataFrame, column: str) -> np.ndarray:
    return rows[column].astype(str).str.lower().eq("true").to_numpy()


def band_column(column: str, band_mps: float | None) -> str:
    """The push table's column of ``column`` (a settling time) for settling band ``band_mps`` (None: the default)."""
    return column if band_mps is None else summaries.settling_band_column(column, band_mps)


def _censor_window(rows: pd.DataFrame) -> float:
    if "settling_window_s" in rows.columns and rows["settling_window_s"].notna().any():
        return float(rows["settling_window_s"].min())
    return float(summaries.PUSH_RESPONSE["window_s"])


# ------------------------------------------------------------------ one claim
def _fmt_side(values: np.ndarray, claim: Claim, *, window_s: float | None = None) -> str:
    if len(values) == 0:
        return "—"
    if claim.test == "settling":
        capped = np.minimum(values, window_s)
        never = int((values >= window_s).sum())
        text = stats.fmt_mean_ci(capped)
        return text + (f" ({never} of {len(values)} never settled, counted as {window_s:g} s)" if never else "")
    # A skewed metric (a variance) gets a bootstrap interval, which stays inside the data's range.
    return stats.fmt_mean_ci(values, method="bootstrap" if claim.test == "mann_whitney" else "t")


def _by_policy(rows: pd.DataFrame, claim: Claim, column: str) -> str:
    if "policy_seed" not in rows.columns or rows["policy_seed"].isna().all():
        return "—"
    parts = []
    for ps, g in rows.groupby("policy_seed", sort=True):
        if claim.test in ("falls", "proportion"):
            b = _bools(g, column)
            text = stats.fmt_k_of_n(int(b.sum()), len(b))
        elif claim.test == "curve":
            try:
                f50 = survival.fit_logistic(g["force_n"], _bools(g, "survived")).force_at(0.5)
                text = f"{stats.fmt_num(f50)} N"
            except ValueError:
                text = "—"
        else:
            v = _values(g, claim, column)
            text = f"{_fmt_side(v, claim, window_s=_censor_window(g))} (n={len(v)})"
        parts.append(f"policy {int(ps)}: {text}")
    return "; ".join(parts)


def _joint_ranking(rows: pd.DataFrame, what: str) -> str:
    prefix, unit = {"motion": ("motion_std", "rad"), "torque": ("rms_torque", "nm")}[what]
    kinds = {"abduction": "abduction", "hip": "hip flexion", "knee": "knee"}
    means = {label: float(rows[f"{prefix}_{k}_{unit}"].mean()) for k, label in kinds.items()
             if f"{prefix}_{k}_{unit}" in rows.columns}
    if not means or not np.isfinite(list(means.values())).all():
        return ""
    order = sorted(means, key=means.get, reverse=True)
    return " > ".join(f"{k} {means[k]:.3g}" for k in order) + (" rad" if unit == "rad" else " N·m")


#: What a test's difference is a difference of, where it is not of means.
_WHAT_DIFFERS = {"mann_whitney": " (medians)", "settling": " (means, never-settled counted as the window)",
                 "falls": " (fractions)", "proportion": " (fractions)", "curve": " (50 % forces)"}
_JOINTS = {"abduction": "abduction", "hip": "hip flexion", "knee": "knee"}


def _column_label(column: str) -> str:
    """``motion_std_hip_rad`` -> ``hip flexion``; other columns as they are."""
    parts = column.split("_")
    return _JOINTS.get(parts[-2], column) if len(parts) >= 3 and parts[-2] in _JOINTS else column


def _row_base(claim: Claim, lhs, rhs) -> dict:
    compared = f"{_label(lhs)} − {_label(rhs)}" + _WHAT_DIFFERS.get(claim.test, "")
    if claim.minus is not None:
        compared = f"{_label(lhs)}: {_column_label(claim.column)} − {_column_label(claim.minus)}"
    return {"claim": claim.id, "experiment": claim.experiment, "metric": claim.metric, "compared": compared,
            "paper_rl": claim.paper_rl, "paper_mpc": claim.paper_mpc, "paper_says": claim.paper_says,
            "expected": claim.expected, "differs_from_paper": "; ".join(DIFFERENCES[k] for k in claim.differs),
            "source": f"{claim.table}.csv", "rl_by_policy": "—", "notes": "", "_paper_diff": claim.paper_diff}


def _not_run(row: dict, why: str) -> dict:
    return row | {"ours_rl": "—", "ours_mpc": "—", "n_rl": np.nan, "n_mpc": np.nan, "diff": np.nan,
                  "diff_ci_low": np.nan, "diff_ci_high": np.nan, "reference_mean": np.nan, "test_name": "—",
                  "p_value": np.nan, "_why": why}


def _count_row(row: dict, claim: Claim, a_rows, b_rows, column: str) -> stats.Comparison:
    a, b = _bools(a_rows, column), _bools(b_rows, column)
    word = "fell" if claim.test == "falls" else "walked again"
    row.update(ours_rl=f"{stats.fmt_k_of_n(int(a.sum()), len(a))} {word}",
               ours_mpc=f"{stats.fmt_k_of_n(int(b.sum()), len(b))} {word}",
               reference_mean=float(b.mean()) if len(b) else np.nan, _k=(int(a.sum()), int(b.sum())))
    return stats.fisher_falls(int(a.sum()), len(a), int(b.sum()), len(b))


def _curve_row(row: dict, a_rows, b_rows, *, seed: int, curve_resamples: int) -> stats.Comparison | None:
    a_rows, b_rows = survival.valid_trials(a_rows), survival.valid_trials(b_rows)
    if a_rows["force_n"].nunique() < 2 or b_rows["force_n"].nunique() < 2:
        return None
    cmp, side_a, side_b = survival.force_comparison(a_rows, b_rows, seed=seed, n_resamples=curve_resamples)
    both = pd.concat([a_rows.assign(_side="a"), b_rows.assign(_side="b")])
    shown = {}
    for side, (est, lo, hi), rows in (("a", side_a, a_rows), ("b", side_b, b_rows)):
        shown[side] = survival.fmt_force(est, lo, hi, tried=(rows["force_n"].min(), rows["force_n"].max()))
    per_seed = survival.paper_procedure(both, by=("_side", "policy_seed", "seed"))
    paper_way = per_seed.groupby("_side")["max_before_fall_n"].median()
    skids = {side: int(_bools(r, "skidded").sum()) if "skidded" in r else 0
             for side, r in (("a", a_rows), ("b", b_rows))}
    row.update(ours_rl=shown["a"], ours_mpc=shown["b"], reference_mean=float(side_b[0]),
               notes="the paper's procedure (raise the force until the robot falls), median over seeds: "
                     f"RL {stats.fmt_num(paper_way.get('a', np.nan))} N, "
                     f"MPC {stats.fmt_num(paper_way.get('b', np.nan))} N; skidded (on its feet, not walking "
                     f"again): RL {skids['a']}, MPC {skids['b']} trials")
    return cmp


def _sample_row(row: dict, claim: Claim, table, lhs, rhs, a_rows, b_rows, column: str, *, single: bool,
                seed: int) -> stats.Comparison:
    a = _values(a_rows, claim, column)
    window = None
    if claim.test == "paired" or not isinstance(rhs, tuple):
        cmp = stats.one_sample_t(a, float(rhs))
        if claim.test == "paired":
            cmp = _rename(cmp, "paired t")
        b = np.array([])
        # A paired difference is shown relative to the subtracted column's mean (the forest plot's scale).
        ref = float(a_rows[claim.minus].astype(float).mean()) if claim.test == "paired" else float(rhs)
    else:
        b = _values(b_rows, claim, column)
        if claim.test == "settling":
            window = min(_censor_window(a_rows), _censor_window(b_rows))
            cmp = stats.settling_comparison(a, b, censor_at=window, seed=seed)
            ref = float(np.minimum(b, window).mean()) if len(b) else np.nan
        elif claim.test == "mann_whitney":
            cmp = stats.mann_whitney(a, b, seed=seed)
            ref = float(np.median(b)) if len(b) else np.nan
        else:
            cmp = stats.welch(a, b)
            ref = float(b.mean()) if len(b) else np.nan
    if claim.test == "paired":
        row.update(ours_rl=f"difference {stats.fmt_mean_ci(a)}", ours_mpc="—")
    elif single:
        ref_text = f"{_label(rhs)}: {_fmt_side(b, claim, window_s=window)}" if len(b) else f"against {_label(rhs)}"
        row.update(ours_rl=f"{_label(lhs)}: {_fmt_side(a, claim, window_s=window)}; {ref_text}",
                   ours_mpc="not tested by the paper")
    else:
        row.update(ours_rl=_fmt_side(a, claim, window_s=window), ours_mpc=_fmt_side(b, claim, window_s=window))
    if claim.test == "settling" and cmp.note:
        row["notes"] = cmp.note
    row["reference_mean"] = ref
    return cmp


def evaluate_claim(claim: Claim, tables: Mapping[str, pd.DataFrame | None], *, band_mps: float | None = None,
                   seed: int = 0, curve_resamples: int = survival.N_RESAMPLES) -> dict:
    """One claim's row before Holm's correction: both sides, the difference, its interval and the p-value.

    Args:
        claim: the claim.
        tables: results tables by name (:func:`load_results`).
        band_mps: the settling band of settling-time claims (None: the tables' default column).
        seed: the bootstrap seed.
        curve_resamples: bootstrap resamples of the survival-curve claims.
    """
    lhs, rhs = _sides(claim)
    row = _row_base(claim, lhs, rhs)
    column = band_column(claim.column, band_mps) if claim.band_dependent else claim.column
    table = _table(tables, claim.table)
    if table is None or column not in table.columns:
        nb = RESULT_TABLES.get(claim.table, "its notebook")
        return _not_run(row, f"No {claim.table} table with a {column} column yet ({nb} makes it).")
    a_rows = _trials(table, lhs, claim)
    b_rows = _trials(table, rhs, claim) if isinstance(rhs, tuple) else None
    single = not (isinstance(rhs, tuple) and dict(rhs).get("controller") == "MPC")
    empty = [f for f, r in ((lhs, a_rows), (rhs, b_rows)) if r is not None and r.empty]
    if empty:
        shown = " or ".join(", ".join(f"{c}={v}" for c, v in f) for f in empty)
        return _not_run(row, f"No trials in {claim.table} with {shown}.")
    row["rl_by_policy"] = _by_policy(a_rows, claim, column)
    if claim.test in ("falls", "proportion"):
        cmp = _count_row(row, claim, a_rows, b_rows, column)
    elif claim.test == "curve":
        cmp = _curve_row(row, a_rows, b_rows, seed=seed, curve_resamples=curve_resamples)
        if cmp is None:
            return _not_run(row, "Fewer than two forces on a side: no survival curve.")
    else:
        cmp = _sample_row(row, claim, table, lhs, rhs, a_rows, b_rows, column, single=single, seed=seed)
    if claim.ranking:
        ranks = {c: _joint_ranking(_select(table, tuple(claim.where) + (("controller", c),)), claim.ranking)
                 for c in ("RL", "MPC")}
        row["notes"] = f"{claim.ranking} by joint (mean over trials): RL {ranks['RL']}; MPC {ranks['MPC']}"
        row["_ranking"] = f"{claim.ranking}: {ranks['RL']}"
    n_b = np.nan if single else cmp.n_b
    n_a = cmp.n_a + (cmp.n_b if single and claim.test not in ("paired", "one_sample") else 0)
    return row | {"n_rl": n_a, "n_mpc": n_b, "diff": cmp.diff, "diff_ci_low": cmp.ci_low,
                  "diff_ci_high": cmp.ci_high, "test_name": cmp.test_name, "p_value": cmp.p_value,
                  "_note": cmp.note}



def _rename(cmp: stats.Comparison, name: str) -> stats.Comparison:
    return dataclasses.replace(cmp, test_name=name)
