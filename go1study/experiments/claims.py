"""The paper's claims, each put to a named test on our results tables: the study's final table.

Every claim is a :class:`Claim`: which table and column, which trials on each side,
the paper's direction (``expected``) and the test (:mod:`go1study.stats`, or the
survival curves of :mod:`go1study.survival` for the largest push). :func:`claims_table`
gives one row per claim with both sides as mean [95 % interval], the difference with
its interval, the test's p-value, Holm's adjustment across all claims and a verdict:

* ``agrees``: the difference has the paper's sign and Holm's adjusted p <= 0.05;
* ``disagrees``: the opposite sign, with Holm's adjusted p <= 0.05;
* ``inconclusive``: neither (or no test could be run: the ``why`` column says which).

Claims that the paper makes about falls ("both recover") are counts, outside Holm's
family: ``agrees`` when no trial fell, ``disagrees`` when any did. Response metrics
(deviation, overshoot, settling) come only from trials that did not fall; the falls are
their own rows.
:func:`settling_sensitivity` recomputes the settling-time verdicts for several bands,
and :func:`forest_plot` draws every difference with its interval.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
import pandas as pd

from go1study import stats, survival
from go1study._validate import check_choice
from go1study.experiments import summaries
from go1study.experiments.results import RESULT_TABLES, load_results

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

#: What differs from the paper's setup, written beside every claim it bears on.
DIFFERENCES = {
    "control_rate": "RL acts at 50 Hz and the MPC replans at 100 Hz (the paper credits RL's lower cost of "
                    "transport to its higher control rate)",
    "torque_limits": "torque limits are the Go1's 23.7 N·m (abduction, hip) and 35.55 N·m (knee), against the "
                     "authors' ±33.5 N·m on every joint",
    "trot_clock": "both controllers are given a 2 Hz trot clock (the PPO observation and reward, the planner's gait "
                  "cost); the authors' MPC cost had no gait schedule",
    "training_pushes": "the PPO policy met random 100-200 N pushes during training",
    "mass": "the model weighs 12.74 kg against the paper's 12.0 kg (the paper's formula with 12.0 kg is used)",
}

#: The tests a claim can name.
TESTS = {"welch": "Welch t", "mann_whitney": "Mann-Whitney U", "settling": "log-rank",
         "one_sample": "one-sample t", "paired": "paired t", "falls": "Fisher exact",
         "proportion": "Fisher exact", "curve": "cluster bootstrap"}
#: The columns of :func:`claims_table`, in order.
COLUMNS = ("claim", "experiment", "metric", "compared", "paper_rl", "paper_mpc", "paper_says", "ours_rl", "ours_mpc",
           "n_rl", "n_mpc", "diff", "diff_ci_low", "diff_ci_high", "reference_mean", "test_name", "p_value",
           "p_holm", "verdict", "why", "expected", "rl_by_policy", "notes", "differs_from_paper", "source")
VERDICTS = ("agrees", "disagrees", "inconclusive")


@dataclass(frozen=True)
class Claim:
    """One checkable statement of the paper, as a comparison of two groups of trials (or one with a constant)."""

    id: str
    """Row id: the PAPER_FACTS.md claim number, with a letter where a claim has several parts."""
    experiment: str
    """What was run."""
    metric: str
    """The quantity compared, with units."""
    table: str
    """The results table (a :data:`RESULT_TABLES` name)."""
    column: str
    """The table's column holding the metric (for ``falls`` and ``proportion``: a boolean column)."""
    where: tuple = ()
    """``(column, value)`` filters shared by both sides."""
    expected: str = "<"
    """The paper's direction of ``lhs − rhs``: ``<`` (negative) or ``>``; ``none``: no trial falls (``falls``)."""
    test: str = "welch"
    """A :data:`TESTS` key."""
    lhs: tuple | None = None
    """Filters of the left side; None: ``where`` and controller RL."""
    rhs: tuple | float | None = None
    """Filters of the right side, a constant, or None: ``where`` and controller MPC."""
    minus: str | None = None
    """``paired`` only: the column subtracted from ``column`` within each trial."""
    responses_only: bool = False
    """Use only trials that did not fail (response metrics after a push)."""
    band_dependent: bool = False
    """A settling time: :func:`settling_sensitivity` recomputes it for other bands."""
    paper_rl: str = "—"
    """The paper's RL number or statement."""
    paper_mpc: str = "—"
    """The paper's MPC number or statement."""
    paper_says: str = ""
    """The paper's direction, in words."""
    differs: tuple[str, ...] = ()
    """Keys of :data:`DIFFERENCES` that bear on this claim."""
    ranking: str | None = None
    """``torque`` or ``motion``: also state each controller's joints in the order of that measure."""
    paper_diff: float | None = None
    """The paper's own difference ``lhs − rhs`` where it gives one (the reason says whether our interval holds it)."""

    def __post_init__(self):
        check_choice("Claim.test", self.test, TESTS)
        check_choice("Claim.expected", self.expected, ("<", ">", "none"))
        if (self.expected == "none") != (self.test == "falls"):
            raise ValueError(f"Claim {self.id}: expected='none' goes with test='falls' and only with it, "
                             f"got expected={self.expected!r}, test={self.test!r}")
        if (self.minus is None) == (self.test == "paired"):
            raise ValueError(f"Claim {self.id}: test='paired' needs minus= (and only it takes one)")
        if self.ranking is not None:
            check_choice("Claim.ranking", self.ranking, ("torque", "motion"))
        unknown = [k for k in self.differs if k not in DIFFERENCES]
        if unknown:
            raise ValueError(f"Claim {self.id}: differs holds {unknown}; allowed: {list(DIFFERENCES)}")


def _push_claims(d: str, table: str) -> list[Claim]:
    """Deviation or overshoot, settling time and falls of the 150 N push along ``d``."""
    name = d.replace("-", "−")
    axis = d[1]
    exp = f"{name} push, 150 N × 0.2 s"
    w = (("direction", d),)
    settle = dict(table=table, column="settling_time_s", where=w, test="settling", responses_only=True,
                  band_dependent=True, differs=("training_pushes",))
    falls = Claim("", exp, "falls after the push (k of n)", table, "failed_after_push", where=w, expected="none",
                  test="falls", paper_rl="recovers", paper_mpc="recovers", differs=("training_pushes",))
    if d == "+x":
        return [
            Claim("2a", exp, "x deviation from the pre-push trend (m)", table, "position_deviation_m", where=w,
                  responses_only=True, paper_rl="0.4", paper_mpc="0.65", paper_says="RL deviates less than MPC",
                  paper_diff=0.4 - 0.65,
                  differs=("training_pushes",)),
            Claim("2b", exp, "vx settling time (s)", expected="<", paper_rl="~0.25 s sooner than MPC", paper_diff=-0.25,
                  paper_says="RL settles about 0.25 s sooner than MPC", **settle),
            _replace(falls, id="2c", paper_says="both controllers return to 0.5 m/s"),
        ]
    if d == "-x":
        return [
            Claim("3a", exp, "x deviation from the pre-push trend (m)", table, "position_deviation_m", where=w,
                  expected=">", responses_only=True, paper_rl="slightly larger than MPC",
                  paper_says="RL deviates slightly more than MPC", differs=("training_pushes",)),
            Claim("3b", exp, "vx settling time (s)", expected=">", paper_rl="0.3 s longer than MPC", paper_diff=0.3,
                  paper_says="RL takes about 0.3 s longer than MPC to recover", **settle),
            _replace(falls, id="3c",
                     paper_rl="recovers (an 'almost failed state', its base 'barely touching the ground')",
                     paper_says="both controllers recover"),
        ]
    ids = {"-y": ("4a", "4b", "4c"), "+y": ("4d", "4e", "4f")}[d]
    similar = "" if d == "-y" else " (as for −y: 'similar behavior')"
    over = dict(table=table, column="velocity_overshoot_mps", where=w, responses_only=True,
                differs=("training_pushes",))
    return [
        Claim(ids[0], exp, f"v{axis} settling time (s)", expected="<", paper_rl="0.33 s shorter than MPC",
              paper_diff=-0.33 if d == "-y" else None,
              paper_says=f"RL recovers about 0.33 s sooner than MPC{similar}", **settle),
        Claim(f"{ids[1]}-i", exp, f"peak v{axis} deviation (m/s)", expected=">", paper_mpc="smaller deviation",
              paper_says=f"reading 'smaller deviation': MPC's v{axis} deviates less than RL's{similar}", **over),
        Claim(f"{ids[1]}-ii", exp, f"peak v{axis} deviation (m/s)", expected="<", paper_mpc="larger overshoot",
              paper_says=f"reading 'larger overshoot' (the +x paragraph's word for the deviation): MPC's v{axis} "
                         f"deviates more than RL's{similar}", **over),
        _replace(falls, id=ids[2], paper_says="both controllers recover"),
    ]


def _replace(claim: Claim, **changes) -> Claim:
    import dataclasses

    return dataclasses.replace(claim, **changes)


def _claims() -> tuple[Claim, ...]:
    mp = PAPER["max_push_n"]
    rl_slip = (("controller", "RL"), ("scene", "slippery"))
    rl_flat = (("controller", "RL"), ("scene", "flat"))
    rl_uneven = (("controller", "RL"), ("scene", "uneven"))
    rows = [Claim("1", "standardized task: +x at 0.5 m/s, flat", "vy variance (m²/s²)", "standardized_task",
                  "vy_variance", test="mann_whitney", paper_rl="0.0012", paper_mpc="0.056", paper_diff=0.0012 - 0.056,
                  paper_says="RL's lateral velocity varies less than MPC's", differs=("control_rate", "trot_clock"))]
    rows += _push_claims("+x", "push_x") + _push_claims("-x", "push_x")
    rows += _push_claims("-y", "push_y") + _push_claims("+y", "push_y")
    for letter, d in zip("abcd", ("+x", "-x", "+y", "-y")):
        bigger = mp["RL"][d] > mp["MPC"][d]
        rows.append(Claim(f"5{letter}", f"largest push along {d.replace('-', '−')}, 0.2 s",
                          "force at 50 % survival (N)", "max_push_curve", "survived", where=(("direction", d),),
                          expected=">" if bigger else "<", test="curve", paper_rl=f"{mp['RL'][d]:.0f}",
                          paper_mpc=f"{mp['MPC'][d]:.0f}", paper_diff=mp["RL"][d] - mp["MPC"][d],
                          paper_says=f"{'RL' if bigger else 'MPC'} withstands a larger push than "
                                     f"{'MPC' if bigger else 'RL'}",
                          differs=("torque_limits", "training_pushes")))
    rows += [
        Claim("6", "50 s walk, flat", "cost of transport, paper's formula (m = 12.0 kg, positive power)",
              "cost_of_transport", "cot_paper", paper_rl="1.768", paper_mpc="2.993", paper_diff=1.768 - 2.993,
              paper_says="RL spends less energy per distance than MPC",
              differs=("control_rate", "torque_limits", "mass")),
        Claim("7a", "slippery floor (RL trained on the standard floor)", "distance travelled (m)", "terrain",
              "distance_m", lhs=rl_slip, rhs=rl_flat, paper_rl="shorter than on flat", paper_mpc="not tested",
              paper_says="RL travels less far on the slippery floor than on the flat one",
              differs=("training_pushes",)),
        Claim("7b", "slippery floor", "mean vx after the start-up (m/s)", "terrain", "mean_vx_mps", lhs=rl_slip,
              rhs=PAPER["command_vx_mps"], test="one_sample", paper_rl="does not reach 0.5 m/s",
              paper_mpc="not tested", paper_says="RL walks slower than the 0.5 m/s command on the slippery floor"),
        Claim("8a", "uneven terrain", "distance travelled (m)", "terrain", "distance_m", lhs=rl_uneven, rhs=rl_slip,
              paper_rl="even shorter than on slippery", paper_mpc="not tested",
              paper_says="RL travels less far on uneven ground than on the slippery floor"),
        Claim("8b", "uneven terrain", "vy variance (m²/s²)", "terrain", "vy_variance", lhs=rl_uneven, rhs=rl_flat,
              expected=">", test="mann_whitney", paper_rl="x/y fluctuation (more than on flat)",
              paper_mpc="not tested", paper_says="RL's lateral velocity varies more on uneven ground than on flat"),
        Claim("9", "failure (trunk touches the ground) and recovery", "falls after which it walks again (k of n)",
              "failure_recovery", "resumed_walking", where=(("fell", True),), test="proportion",
              paper_rl="does not recover", paper_mpc="recovers, resumes walking",
              paper_says="after a fall, MPC stands up and walks on more often than RL",
              differs=("torque_limits", "trot_clock")),
        Claim("10a", "joint usage, standardized walk", "knee share of RMS torque (1/3 = balanced)", "joint_usage",
              "knee_torque_share", where=(("condition", "walk"),), expected=">", ranking="torque",
              paper_rl="knee-dominant",
              paper_mpc="balanced", paper_says="the knee carries a larger share of RL's torque than of MPC's",
              differs=("torque_limits",)),
        Claim("10b", "joint usage, standardized walk", "knee minus hip-flexion motion, std of the angle (rad)",
              "joint_usage", "motion_std_knee_rad", where=(("condition", "walk"),), minus="motion_std_hip_rad",
              lhs=(("condition", "walk"), ("controller", "RL")), rhs=0.0, expected=">", test="paired",
              ranking="motion",
              paper_rl="knee moves most", paper_mpc="balanced",
              paper_says="RL's knee moves with a larger amplitude than its hip flexion"),
        Claim("10c", "joint usage, standardized walk", "knee share of joint motion (1/3 = balanced)", "joint_usage",
              "knee_motion_share", where=(("condition", "walk"),), expected=">", ranking="motion",
              paper_rl="knee-dominant",
              paper_mpc="balanced", paper_says="the knee makes a larger share of RL's joint motion than of MPC's"),
    ]
    return tuple(rows)


CLAIMS = _claims()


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


def _p_text(name: str, p: float, p_holm: float) -> str:
    def one(x):
        text = stats.fmt_p(x)
        return text if text.startswith("<") else f"= {text}"

    return f"{name} p {one(p)}, Holm-adjusted p {one(p_holm)}"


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
    import dataclasses

    return dataclasses.replace(cmp, test_name=name)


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


# ------------------------------------------------------------------ the forest plot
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
