"""The paper's numbers and claims, and the final table that puts ours beside them."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pandas as pd

from go1study.experiments.results import RESULT_TABLES, load_results
from go1study.experiments.tables import fmt_mean_std

#: The paper's numbers (PAPER_FACTS.md), for reference lines and the final table.
PAPER = {
    "vy_variance": {"RL": 0.0012, "MPC": 0.056},
    "command_vx_mps": 0.5,
    "push_force_n": 150.0,
    "push_duration_s": 0.2,
    "push_+x_deviation": {"RL": 0.4, "MPC": 0.65},
    "push_+x_settling_advantage_rl_s": 0.25,
    "push_-x_settling_disadvantage_rl_s": 0.3,
    "push_y_settling_advantage_rl_s": 0.33,
    "max_push_n": {"RL": {"+x": 520.0, "-x": 950.0, "+y": 210.0, "-y": 250.0},
                   "MPC": {"+x": 260.0, "-x": 330.0, "+y": 290.0, "-y": 340.0}},
    "cot": {"RL": 1.768, "MPC": 2.993},
    "cot_duration_s": 50.0,
}


@dataclass(frozen=True)
class Claim:
    """One checkable statement of the paper: ``mean(lhs) <op> mean(rhs)`` over a results table."""

    id: str
    """Row id: the PAPER_FACTS.md claim number, with a letter where a claim has several parts."""
    experiment: str
    """What was run."""
    metric: str
    """The quantity compared, with units."""
    table: str
    """The results table (a :data:`RESULT_TABLES` name)."""
    column: str
    """The table's column holding the metric."""
    where: tuple = ()
    """``(column, value)`` filters that pick the rows shown as "ours" (then split by controller)."""
    op: str = "<"
    """``<`` or ``>``: the paper's ordering, ``mean(lhs) op mean(rhs)``."""
    lhs: tuple | None = None
    """Filters of the comparison's left side; None: ``where`` and controller RL."""
    rhs: tuple | float | None = None
    """Filters of the right side, or a constant; None: ``where`` and controller MPC."""
    paper_rl: str = "—"
    """The paper's RL number or statement."""
    paper_mpc: str = "—"
    """The paper's MPC number or statement."""


def _claims() -> tuple[Claim, ...]:
    mp = PAPER["max_push_n"]
    rl_slip = (("controller", "RL"), ("scene", "slippery"))
    rl_flat = (("controller", "RL"), ("scene", "flat"))
    rows = [
        Claim("1", "standardized task: +x at 0.5 m/s, flat", "vy variance (m²/s²)", "standardized_task",
              "vy_variance", paper_rl="0.0012", paper_mpc="0.056"),
        Claim("2a", "+x push, 150 N × 0.2 s", "x deviation from the pre-push trend (m)", "push_x",
              "position_deviation_m", where=(("direction", "+x"),), paper_rl="0.4", paper_mpc="0.65"),
        Claim("2b", "+x push, 150 N × 0.2 s", "vx settling time (s)", "push_x", "settling_time_s",
              where=(("direction", "+x"),), paper_rl="~0.25 s faster than MPC", paper_mpc="—"),
        Claim("3a", "−x push, 150 N × 0.2 s", "x deviation from the pre-push trend (m)", "push_x",
              "position_deviation_m", where=(("direction", "-x"),), op=">",
              paper_rl="slightly larger than MPC", paper_mpc="—"),
        Claim("3b", "−x push, 150 N × 0.2 s", "vx settling time (s)", "push_x", "settling_time_s",
              where=(("direction", "-x"),), op=">", paper_rl="0.3 s longer than MPC", paper_mpc="—"),
        Claim("4a", "−y push, 150 N × 0.2 s", "vy settling time (s)", "push_y", "settling_time_s",
              where=(("direction", "-y"),), paper_rl="0.33 s shorter than MPC", paper_mpc="—"),
        Claim("4b", "−y push, 150 N × 0.2 s", "vy overshoot (m/s)", "push_y", "velocity_overshoot_mps",
              where=(("direction", "-y"),), op=">", paper_rl="—", paper_mpc="smaller than RL"),
        Claim("4c", "+y push, 150 N × 0.2 s", "vy settling time (s)", "push_y", "settling_time_s",
              where=(("direction", "+y"),), paper_rl="shorter (\"very similar\" to −y)", paper_mpc="—"),
        Claim("4d", "+y push, 150 N × 0.2 s", "vy overshoot (m/s)", "push_y", "velocity_overshoot_mps",
              where=(("direction", "+y"),), op=">", paper_rl="—", paper_mpc="smaller (\"very similar\" to −y)"),
    ]
    for letter, d in zip("abcd", ("+x", "-x", "+y", "-y")):
        op = ">" if mp["RL"][d] > mp["MPC"][d] else "<"
        rows.append(Claim(f"5{letter}", f"max allowable push along {d.replace('-', '−')}, 0.2 s",
                          "largest force survived (N)", "max_push", "max_force_n", where=(("direction", d),), op=op,
                          paper_rl=f"{mp['RL'][d]:.0f}", paper_mpc=f"{mp['MPC'][d]:.0f}"))
    rows += [
        Claim("6", "50 s walk, flat", "cost of transport, paper's formula (m = 12.0 kg, positive power)",
              "cost_of_transport", "cot_paper", paper_rl="1.768", paper_mpc="2.993"),
        Claim("7a", "slippery floor (RL trained on the standard floor)", "distance travelled (m)", "terrain",
              "distance_m", where=(("scene", "slippery"),), lhs=rl_slip, op="<", rhs=rl_flat,
              paper_rl="shorter than on flat", paper_mpc="not tested"),
        Claim("7b", "slippery floor", "mean vx after the start-up (m/s)", "terrain", "mean_vx_mps",
              where=(("scene", "slippery"),), lhs=rl_slip, op="<", rhs=PAPER["command_vx_mps"],
              paper_rl="does not reach 0.5 m/s", paper_mpc="not tested"),
        Claim("8a", "uneven terrain", "distance travelled (m)", "terrain", "distance_m",
              where=(("scene", "uneven"),), lhs=(("controller", "RL"), ("scene", "uneven")), op="<",
              rhs=rl_slip, paper_rl="even shorter than on slippery", paper_mpc="not tested"),
        Claim("8b", "uneven terrain", "vy variance (m²/s²)", "terrain", "vy_variance",
              where=(("scene", "uneven"),), lhs=(("controller", "RL"), ("scene", "uneven")), op=">",
              rhs=rl_flat, paper_rl="x/y fluctuation (more than on flat)",
              paper_mpc="not tested"),
        Claim("9", "failure (trunk touches the ground) and recovery", "fraction of falls after which it walks again",
              "failure_recovery", "resumed_walking", where=(("fell", True),),
              paper_rl="does not recover (0)", paper_mpc="recovers, resumes walking (1)"),
        Claim("10a", "joint usage, standardized walk", "knee share of RMS torque (1/3 = balanced)", "joint_usage",
              "knee_torque_share", where=(("condition", "walk"),), op=">", paper_rl="knee-dominant",
              paper_mpc="balanced"),
        Claim("10b", "joint usage, standardized walk", "knee share of joint motion (1/3 = balanced)", "joint_usage",
              "knee_motion_share", where=(("condition", "walk"),), op=">", paper_rl="knee-dominant",
              paper_mpc="balanced"),
    ]
    return tuple(rows)


CLAIMS = _claims()


def _select(frame: pd.DataFrame, filters) -> pd.DataFrame:
    mask = pd.Series(True, index=frame.index)
    for col, value in filters:
        if col not in frame.columns:
            return frame.iloc[0:0]
        s = frame[col]
        mask &= s.astype(str).str.lower() == str(value).lower() if isinstance(value, bool) else s == value
    return frame[mask]


def _describe_side(filters) -> str:
    if not isinstance(filters, tuple):
        return f"{filters:g}"
    return " ".join(str(v) for _, v in filters)


def evaluate_claim(claim: Claim, tables: dict[str, pd.DataFrame | None]) -> dict:
    """One row of the final table: the paper's values, ours (mean ± std, n), and a verdict.

    Verdict: ``agrees`` when the paper's ordering holds between the means,
    ``disagrees`` when it is reversed; ``(within noise)`` is added when, with at
    least two trials a side, the difference is under twice its standard error;
    ``not run`` when the table or the rows are missing.
    """
    table = tables.get(claim.table)
    row = {"claim": claim.id, "experiment": claim.experiment, "metric": claim.metric,
           "paper RL": claim.paper_rl, "paper MPC": claim.paper_mpc}
    lhs_d = claim.lhs if claim.lhs is not None else (("controller", "RL"),)
    rhs_d = claim.rhs if claim.rhs is not None else (("controller", "MPC"),)
    test = f"{_describe_side(lhs_d)} {claim.op} {_describe_side(rhs_d)}"
    if table is None or claim.column not in table.columns:
        return row | {"ours RL": "—", "ours MPC": "—", "ours RL mean": np.nan, "ours MPC mean": np.nan,
                      "test": test, "verdict": "not run",
                      "source": f"{claim.table}.csv ({RESULT_TABLES.get(claim.table)})"}
    shown = _select(table, claim.where)
    for ctrl in ("RL", "MPC"):
        values = _select(shown, (("controller", ctrl),))[claim.column].astype(float)
        row[f"ours {ctrl}"] = fmt_mean_std(values)
        finite = values[np.isfinite(values)]
        row[f"ours {ctrl} mean"] = float(finite.mean()) if len(finite) else np.nan
    lhs = claim.lhs if claim.lhs is not None else tuple(claim.where) + (("controller", "RL"),)
    rhs = claim.rhs if claim.rhs is not None else tuple(claim.where) + (("controller", "MPC"),)
    a = _select(table, lhs)[claim.column].astype(float).dropna()
    if isinstance(rhs, tuple):
        b = _select(table, rhs)[claim.column].astype(float).dropna()
    else:
        b = pd.Series([float(rhs)] * max(1, len(a)))
    if len(a) == 0 or len(b) == 0:
        return row | {"test": test, "verdict": "not run", "source": f"{claim.table}.csv"}
    ma, mb = float(a.mean()), float(b.mean())
    holds = ma < mb if claim.op == "<" else ma > mb
    verdict = "agrees" if holds else "disagrees"
    if ma == mb:
        verdict = "tie"
    finite = np.isfinite(a).all() and np.isfinite(b).all()
    if isinstance(rhs, tuple) and len(a) >= 2 and len(b) >= 2 and finite:
        se = math.sqrt(a.var(ddof=1) / len(a) + b.var(ddof=1) / len(b))
        if abs(ma - mb) < 2 * se:
            verdict += " (within noise)"
    elif not finite:
        verdict += " (some trials did not settle: mean is ∞)"
    elif min(len(a), len(b)) < 2:
        verdict += " (1 trial, no error bar)"
    test_values = f"{test}: {ma:.3g} {claim.op} {mb:.3g}"
    return row | {"test": test_values, "verdict": verdict, "source": f"{claim.table}.csv"}


def claims_table(tables: dict[str, pd.DataFrame | None] | None = None,
                 claims: Sequence[Claim] = CLAIMS) -> pd.DataFrame:
    """The final table: one row per claim (see :func:`evaluate_claim`); tables default to :func:`load_results`."""
    tables = load_results() if tables is None else tables
    return pd.DataFrame([evaluate_claim(c, tables) for c in claims])

