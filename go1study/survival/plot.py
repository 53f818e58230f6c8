"""The survival curves drawn: fraction survived per force, the fits and the paper's largest pushes."""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
import pandas as pd
from scipy.special import expit

from go1study.survival.fit import survival_curves
from go1study.survival.outcomes import empirical_survival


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
