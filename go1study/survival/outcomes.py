"""How a push trial ended (survived, fell or skidded) and the tallies read straight from the outcomes."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pandas as pd

from go1study import metrics
from go1study import stats as statslib
from go1study._validate import check_positive, check_real

#: The outcome columns :func:`classify_push` adds (exactly one of the three is True per valid trial).
OUTCOME_COLUMNS = ("survived", "fell", "skidded")


@dataclass(frozen=True)
class SurvivalRule:
    """When a pushed robot counts as having survived: on its feet and walking again."""

    band_mps: float = 0.2
    """vx must come back within this much of the command (m/s) ..."""
    within_s: float = 2.5
    """... within this long after the push ends (s), and stay there until then."""
    smooth_s: float = 0.2
    """Trailing mean applied to vx first (s): a trot makes the CoM velocity oscillate within each stride."""

    def __post_init__(self):
        check_positive("SurvivalRule.band_mps", self.band_mps)
        check_positive("SurvivalRule.within_s", self.within_s)
        check_real("SurvivalRule.smooth_s", self.smooth_s, min_value=0.0)


def classify_push(t, vx, nonfoot_contact, *, push_start_s: float, push_end_s: float, command_vx_mps: float,
                  rule: SurvivalRule = SurvivalRule()) -> dict:
    """Survived, fell or skidded: the outcome of one push trial.

    * **fell**: a non-foot geom touches the ground at or after the push start;
    * **survived**: did not fall, and the smoothed vx enters the band
      ``|vx − command| <= rule.band_mps`` within ``rule.within_s`` after the push
      ends and stays there to that time (``metrics.push_response`` with the
      command as reference);
    * **skidded**: did not fall, and is not back to the command in time.

    A trial that failed before its push has no outcome: all three are False and
    ``failed_before_push`` is True.

    Returns:
        ``survived``, ``fell``, ``skidded``, ``failed_before_push``, ``fall_time_s``
        (NaN without a fall) and ``back_to_command_s`` (time after the push end; inf if not back).
    """
    t = np.asarray(t, dtype=float)
    contact = np.asarray(nonfoot_contact, dtype=bool)
    if len(contact) != len(t):
        raise ValueError(f"nonfoot_contact has {len(contact)} samples but t has {len(t)}")
    push_end_s = check_real("push_end_s", push_end_s, min_value=check_real("push_start_s", push_start_s))
    if t[-1] < push_end_s + rule.within_s - 1e-9:
        raise ValueError(f"the trial ends at {t[-1]:g} s, before the push end + within_s = "
                         f"{push_end_s + rule.within_s:g} s; run it longer (after_push_s >= {rule.within_s:g})")
    before = contact[t < push_start_s].any()
    after = np.flatnonzero(contact & (t >= push_start_s))
    fell = bool(len(after)) and not before
    back = metrics.push_response(t, vx, push_start_s=push_start_s, push_end_s=push_end_s, reference=command_vx_mps,
                                 band=rule.band_mps, window_s=rule.within_s,
                                 smooth_s=rule.smooth_s)["settling_time_s"]
    ok = not before and not fell
    return {"survived": bool(ok and np.isfinite(back)), "fell": fell, "skidded": bool(ok and not np.isfinite(back)),
            "failed_before_push": bool(before), "fall_time_s": float(t[after[0]]) if fell else np.nan,
            "back_to_command_s": back}


def classify_trial(traj, rule: SurvivalRule = SurvivalRule()) -> dict:
    """:func:`classify_push` of a runner ``Trajectory`` with one push (its push and command read from its
    metadata). A trial whose simulation diverged ended early (the runner stops it, failed): it fell at
    the runner's failure time, or failed before its push when that time comes first."""
    scenario = traj.meta["scenario"]
    if not scenario["pushes"]:
        raise ValueError("the trial has no push; build it with experiments.push_scenario(...)")
    push = scenario["pushes"][0]
    f = traj.frame
    if str(traj.meta.get("failure_reason") or "").startswith("diverged"):
        t_fail = float(traj.meta["failure_time_s"])
        before = t_fail < push["start_s"]
        return {"force_n": float(np.linalg.norm(push["force_n"])), "survived": False, "fell": not before,
                "skidded": False, "failed_before_push": before, "fall_time_s": np.nan if before else t_fail,
                "back_to_command_s": np.inf}
    return {"force_n": float(np.linalg.norm(push["force_n"])),
            **classify_push(f["t"], f["vx"], f["nonfoot_contact"], push_start_s=push["start_s"],
                            push_end_s=push["start_s"] + push["duration_s"],
                            command_vx_mps=float(scenario["command_vx_mps"]), rule=rule)}


def valid_trials(trials: pd.DataFrame) -> pd.DataFrame:
    """The trials that have an outcome: those that did not fail before their push (``failed_before_push``)."""
    missing = [c for c in ("force_n", "survived") if c not in trials.columns]
    if missing:
        raise ValueError(f"trials lacks columns {missing}; has {list(trials.columns)}")
    if "failed_before_push" in trials.columns:
        trials = trials[~trials["failed_before_push"].astype(bool)]
    return trials


def empirical_survival(trials: pd.DataFrame, *, by: Sequence[str] = ("controller", "direction")) -> pd.DataFrame:
    """Per group and force: ``k`` survived of ``n``, the fraction and its Wilson interval, and the skids and falls."""
    trials = valid_trials(trials)
    rows = []
    for key, g in trials.groupby([*by, "force_n"], sort=True):
        k, n = int(g["survived"].sum()), len(g)
        frac, lo, hi = statslib.proportion_ci(k, n)
        rows.append({**dict(zip([*by, "force_n"], key)), "survived": k, "n": n, "fraction": frac, "low": lo,
                     "high": hi, "fell": int(g["fell"].sum()) if "fell" in g else np.nan,
                     "skidded": int(g["skidded"].sum()) if "skidded" in g else np.nan})
    return pd.DataFrame(rows)


def paper_procedure(trials: pd.DataFrame, *, by: Sequence[str] = ("controller", "policy_seed", "direction", "seed")
                    ) -> pd.DataFrame:
    """The paper's estimate from the grid: raise the force until the robot fails, per seed.

    Returns:
        Per ``by`` group: ``max_before_fall_n`` (the largest force below the first
        fall, raising the force through the grid: the paper's rule, where a skid
        is no failure), ``max_before_failure_n`` (the same where a skid also ends
        the search: this study's survival rule) and ``non_monotone`` (a larger force
        was survived after the first failure). NaN where the smallest force already
        fails; the largest force where none does.
    """
    trials = valid_trials(trials)
    rows = []
    for key, g in trials.groupby(list(by), dropna=False, sort=True):
        g = g.sort_values("force_n")
        f, ok = g["force_n"].to_numpy(float), g["survived"].to_numpy(bool)
        fell = g["fell"].to_numpy(bool) if "fell" in g else ~ok

        def before_first(bad):
            i = np.flatnonzero(bad)
            if not len(i):
                return float(f[-1])
            return float(f[i[0] - 1]) if i[0] > 0 else np.nan

        first_bad = np.flatnonzero(~ok)
        rows.append({**dict(zip(by, key)), "max_before_fall_n": before_first(fell),
                     "max_before_failure_n": before_first(~ok),
                     "non_monotone": bool(len(first_bad) and ok[first_bad[0]:].any())})
    return pd.DataFrame(rows)
