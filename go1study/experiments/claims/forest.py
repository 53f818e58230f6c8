"""The forest plot of the claims table: every claim's difference with its 95 % interval."""

from __future__ import annotations

import numpy as np
import pandas as pd


def forest_plot(claims: pd.DataFrame, *, ax=None):
    """Each claim's difference with its 95 % interval, coloured by the paper's direction.

    Differences have different units, so each is shown relative to its
    reference side (the MPC, or the comparison's right-hand side): in % of that
    side's mean, and for counts (falls, recovery) in percentage points. Marker
    shape gives the verdict.

    Returns:
        The matplotlib figure.
    """
    import matplotlib.pyplot as plt
    from matplotlib.lines import Line2D

    rows = claims[np.isfinite(claims["diff"].astype(float))].iloc[::-1]
    if ax is None:
        fig, ax = plt.subplots(figsize=(9.0, 0.32 * max(len(rows), 4) + 1.2))
    else:
        fig = ax.figure

    colours = {"<": "tab:blue", ">": "tab:red", "none": "tab:gray"}
    markers = {"agrees": "o", "disagrees": "X", "inconclusive": "D"}
    for y, (_, r) in enumerate(rows.iterrows()):
        counts = r["test_name"] == "Fisher exact"
        ref = abs(float(r["reference_mean"])) if np.isfinite(r["reference_mean"]) else np.nan
        scale = 100.0 if counts else (100.0 / ref if ref and np.isfinite(ref) else np.nan)
        if not np.isfinite(scale):
            continue
        d, lo, hi = (float(r[k]) * scale for k in ("diff", "diff_ci_low", "diff_ci_high"))
        c = colours[r["expected"]]
        if np.isfinite(lo) and np.isfinite(hi):
            ax.plot([lo, hi], [y, y], color=c, lw=1.5)
        ax.scatter([d], [y], color=c, marker=markers.get(r["verdict"], "o"), s=36, zorder=3)
    ax.axvline(0.0, color="k", lw=0.8)
    ax.set_yticks(range(len(rows)))
    ax.set_yticklabels([f"{r['claim']}: {r['metric'][:38]}" for _, r in rows.iterrows()], fontsize=7)
    ax.set_xlabel("difference, % of the reference side's mean (counts: percentage points)")
    ax.set_title("Each claim's difference with its 95 % interval")
    says = {"<": "paper: lower (left of 0)", ">": "paper: higher (right of 0)", "none": "paper: no falls"}
    handles = [Line2D([], [], color=colours[k], lw=1.5, label=v) for k, v in says.items()]
    handles += [Line2D([], [], color="k", marker=m, ls="", label=v) for v, m in markers.items()]
    ax.legend(handles=handles, fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    fig.tight_layout()
    return fig
