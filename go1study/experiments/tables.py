"""Per-group statistics of per-trial tables, formatted for the notebooks (mean ± std, n)."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pandas as pd

def mean_std(frame: pd.DataFrame, by: str | list[str], columns: Sequence[str]) -> pd.DataFrame:
    """Mean, std and count of ``columns`` per group: columns ``<col>_mean``, ``<col>_std``, ``n``."""
    g = frame.groupby(by, sort=False)
    parts = []
    for c in columns:
        parts.append(g[c].mean().rename(f"{c}_mean"))
        parts.append(g[c].std().rename(f"{c}_std"))
    parts.append(g.size().rename("n"))
    return pd.concat(parts, axis=1).reset_index()


def summary_table(trials: pd.DataFrame, columns: Sequence[str], *, by: Sequence[str] = ("controller",),
                  order: dict[str, Sequence] | None = None) -> pd.DataFrame:
    """Mean ± std (n) of ``columns`` per group, formatted (:func:`fmt_mean_std`), in a given order.

    Args:
        trials: a per-trial table.
        columns: the numeric columns to summarize.
        by: the grouping columns.
        order: for some of ``by``, the order of their values (e.g. ``{"direction": ["+x", "-x"]}``);
            other groups keep their order of appearance.
    """
    by = list(by)
    missing = [c for c in [*by, *columns] if c not in trials.columns]
    if missing:
        raise ValueError(f"trials lacks columns {missing}; has {list(trials.columns)}")
    out = trials.groupby(by, sort=False)[list(columns)].agg(fmt_mean_std)
    out["n"] = trials.groupby(by, sort=False).size()
    if order:
        keys = []
        for level in by:
            seen = list(dict.fromkeys(trials[level]))
            wanted = [v for v in dict.fromkeys(order.get(level, seen)) if v in seen]
            keys.append(wanted + [v for v in seen if v not in wanted])
        idx = pd.MultiIndex.from_product(keys, names=by) if len(by) > 1 else pd.Index(keys[0], name=by[0])
        out = out.reindex([i for i in idx if i in out.index])
    return out


def per_policy_table(trials: pd.DataFrame, columns: Sequence[str], *, by: Sequence[str] = (),
                     sums: dict[str, str] | None = None) -> pd.DataFrame:
    """:func:`summary_table` of the trials of trained policies, per ``by`` group, controller and
    ``policy_seed``: the policy-to-policy spread behind a pooled RL row. ``sums`` adds counts:
    ``{"falls": "failed"}`` is the number of failed trials per group."""
    if "policy_seed" not in trials.columns:
        raise ValueError(f"trials lacks the column 'policy_seed'; has {list(trials.columns)}")
    rows = trials[trials["policy_seed"].notna()].astype({"policy_seed": int})
    if rows.empty:
        raise ValueError("no trial in the table comes from a trained policy (policy_seed is empty everywhere)")
    keys = [*by, "controller", "policy_seed"]
    out = summary_table(rows, columns, by=keys)
    for name, column in (sums or {}).items():
        out[name] = rows.groupby(keys)[column].sum()
    return out


def rl_minus_mpc(trials: pd.DataFrame, column: str, *, by: str = "direction", rl: str = "RL",
                 mpc: str = "MPC") -> pd.Series:
    """Mean ``column`` of RL minus that of MPC per ``by`` group, over finite values (a paper-style difference)."""
    finite = trials[np.isfinite(trials[column].astype(float))]
    means = finite.groupby([by, "controller"])[column].mean().unstack()
    groups = list(dict.fromkeys(trials[by]))
    means = means.reindex(index=groups, columns=[rl, mpc])
    return (means[rl] - means[mpc]).rename(f"{column}: {rl} − {mpc}")


def fmt_mean_std(values, digits: int = 3) -> str:
    """``mean ± std (n=…)`` of a sample, NaN dropped; a single value has no ``±``.

    Infinite values (a settling time outside the window) are left out of the
    mean and counted: ``0.41 ± 0.05 (n=4; 1 ∞)``.
    """
    v = pd.Series(values, dtype=float).dropna().to_numpy()
    if len(v) == 0:
        return "—"
    n_inf = int(np.isinf(v).sum())
    f = v[np.isfinite(v)]
    note = f"; {n_inf} ∞" if n_inf else ""
    if len(f) == 0:
        return f"∞ (n={len(v)})"
    if len(f) == 1:
        return f"{f[0]:.{digits}g} (n={len(v)}{note})"
    return f"{f.mean():.{digits}g} ± {f.std(ddof=1):.{digits}g} (n={len(v)}{note})"


