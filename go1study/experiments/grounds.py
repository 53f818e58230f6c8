"""Does domain randomization close RL's gap on new ground? The randomized recipe beside the
study's RL and MPC on the slippery floor and on heightfields it never trained on.

The trials are the reliability study's ``slippery_20s`` and ``uneven_20s`` (a heightfield of the
trial's own seed, so every evaluation seed walks a field of its own) on the evaluation seeds, run
for every controller through :func:`go1study.experiments.policies.run_trials` (cached, and scored
by the same rule as every policy's trials). :func:`comparison` puts each pair to a named test:
Fisher's exact test on the falls, Welch's t on the walks that did not fall.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence

import numpy as np
import pandas as pd

from go1study import reliability, stats
from go1study.experiments.policies import run_trials
from go1study.experiments.specs import ControllerSpec

#: The two grounds of the comparison, as conditions of :mod:`go1study.reliability`.
GROUND_CONDITIONS = ("slippery_20s", "uneven_20s")
#: What is compared on the walks that did not fall.
METRICS = ("distance_m", "mean_vx_mps", "vy_variance")


def evaluate(specs: Sequence[ControllerSpec], conditions: Iterable[str] = GROUND_CONDITIONS,
             seeds: Iterable[int] | None = None, *, cfg: reliability.ReliabilityConfig | None = None,
             progress: bool = True, executor=None) -> pd.DataFrame:
    """Every controller on every (ground, seed): one row per trial, labelled by ``spec.label``."""
    cfg = reliability.default_config() if cfg is None else cfg
    return pd.DataFrame([{"controller": spec.label, "policy_seed": base["policy_seed"], "condition": c, "seed": s,
                          **out, "trial_key": base["trial_key"]}
                         for spec, c, s, base, out in run_trials(specs, conditions, seeds, cfg, progress=progress,
                                                                 executor=executor, desc="ground trials")])


def summary(table: pd.DataFrame) -> pd.DataFrame:
    """Per ground and controller: falls as k of n, and each metric's mean with its 95 % t interval
    over the walks that did not fall."""
    out = []
    for (cond, ctl), g in table.groupby(["condition", "controller"], sort=False):
        up = g[~g["failed"].astype(bool)]
        row = {"condition": cond, "controller": ctl, "falls": stats.fmt_k_of_n(int(g["failed"].sum()), len(g))}
        for m in METRICS:
            row[m] = stats.fmt_mean_ci(up[m].dropna()) if len(up) else "no walk stayed up"
        out.append(row)
    return pd.DataFrame(out)


def comparison(table: pd.DataFrame, pairs: Sequence[tuple[str, str]]) -> pd.DataFrame:
    """Each ``(a, b)`` pair of controller labels on each ground: the difference ``a − b`` of the
    fall rate (Fisher's exact test) and of every metric over the walks that stayed up (Welch's t),
    each with its 95 % interval, p and the trials on each side."""
    out = []
    for cond, g in table.groupby("condition", sort=False):
        for a, b in pairs:
            ga, gb = g[g["controller"] == a], g[g["controller"] == b]
            if ga.empty or gb.empty:
                continue
            fa, fb = ga["failed"].astype(bool), gb["failed"].astype(bool)
            tests = {"fall rate": stats.fisher_falls(int(fa.sum()), len(ga), int(fb.sum()), len(gb))}
            for m in METRICS:
                tests[m] = stats.welch(ga.loc[~fa, m].dropna(), gb.loc[~fb, m].dropna())
            for metric, c in tests.items():
                out.append({"condition": cond, "a": a, "b": b, "metric": metric, "test_name": c.test_name,
                            "diff": c.diff, "ci_low": c.ci_low, "ci_high": c.ci_high, "p_value": c.p_value,
                            "n_a": c.n_a, "n_b": c.n_b, "note": c.note})
    return pd.DataFrame(out)


def gap_closed(comp: pd.DataFrame, *, randomized: str, baseline: str, mpc: str, alpha: float = stats.ALPHA) -> pd.DataFrame:
    """Per ground, in words: did the randomized policy fall less or travel further than the
    baseline policy (a difference with p < ``alpha``), and is it still behind the MPC?"""
    out = []
    for cond, g in comp.groupby("condition", sort=False):
        def row(a, b, metric):
            r = g[(g["a"] == a) & (g["b"] == b) & (g["metric"] == metric)]
            return r.iloc[0] if len(r) else None

        def says(r, better_sign):
            if r is None or not np.isfinite(r["p_value"]):
                return "no test"
            if r["p_value"] >= alpha:
                return f"no difference shown (p = {stats.fmt_p(r['p_value'])})"
            better = np.sign(r["diff"]) == better_sign
            return f"{'better' if better else 'worse'} (p = {stats.fmt_p(r['p_value'])})"

        out.append({"condition": cond,
                    "randomized vs baseline, falls": says(row(randomized, baseline, "fall rate"), -1),
                    "randomized vs baseline, distance": says(row(randomized, baseline, "distance_m"), +1),
                    "randomized vs MPC, falls": says(row(randomized, mpc, "fall rate"), -1),
                    "randomized vs MPC, distance": says(row(randomized, mpc, "distance_m"), +1)})
    return pd.DataFrame(out)
