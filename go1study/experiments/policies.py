"""Every trained policy on the bars' trials: one row per (recipe, training seed, condition, seed).

A trained policy is one draw of its recipe, so the study evaluates every policy folder it ships
(``data/policies/ppo_<recipe>`` or ``ppo_<recipe>_s<training seed>``) on the same trials as the
MPC's reliability study (:func:`go1study.reliability.scenario`: 60 s flat walks, the 150 N
pushes, 20 s on slippery and uneven ground), through the cached :func:`~go1study.experiments.trials.run_many`. Table:
``data/results/rl_policies.csv``, written by ``python -m go1study.experiments.policies``.
"""

from __future__ import annotations

import argparse
import re
from collections.abc import Iterable, Sequence
from pathlib import Path

import numpy as np
import pandas as pd

from go1study import metrics, reliability, rl
from go1study import seeds as seedlib
from go1study._validate import check_choice
from go1study.experiments.results import read_results, read_results_record, results_path, write_results
from go1study.experiments.specs import ControllerSpec, ppo
from go1study.experiments.trials import run_many, trial_row
from go1study.io import config_to_dict
from go1study.paths import POLICY_DIR
from go1study.runner import Trajectory, git_commit

#: The trials every policy runs: the MPC reliability study's, walks, pushes and the two grounds
#: (20 s on the slippery floor and on a heightfield of the trial's own seed).
CONDITIONS = reliability.CONDITIONS
_FOLDER = re.compile(r"^ppo_(?P<recipe>[a-z0-9]+?)(?:_s(?P<seed>\d+))?$")
#: The table's columns, in order.
COLUMNS = ["recipe", "policy_seed", "policy", "condition", "seed", "failed", "failure_time_s", "failure_reason",
           "mean_vx_mps", "vx_rms_error_mps", "vy_variance", "distance_m", "heading_drift_deg", "lateral_drift_m",
           "push_start_s",
           "settling_time_s", "met_push_bar", "realtime_factor", "trial_key"]
#: The heading bar: the mean absolute heading change of a policy's 60 s walks stays under this (degrees).
HEADING_DRIFT_BAR_DEG = 3.0


def recipe_of(policy_dir: str | Path) -> str:
    """The recipe a policy folder was trained with, from its name (``ppo_tuned_s1`` -> ``tuned``)."""
    name = Path(policy_dir).name
    m = _FOLDER.match(name)
    if not m:
        raise ValueError(f"policy folder {name!r} is not named ppo_<recipe> or ppo_<recipe>_s<training seed>")
    return m["recipe"]


def shipped_policies(root: Path | None = None) -> list[Path]:
    """Every policy folder with weights under ``data/policies``, sorted by recipe and training seed."""
    root = POLICY_DIR if root is None else Path(root)
    dirs = [d for d in root.iterdir() if d.is_dir() and (d / rl.POLICY_FILES["weights"]).is_file()
            and _FOLDER.match(d.name)]
    return sorted(dirs, key=lambda d: (recipe_of(d), ppo(policy_dir=str(d)).policy_seed or 0, d.name))


def outcome(traj: Trajectory, condition: str, cfg: reliability.ReliabilityConfig) -> dict:
    """The columns of one trial that the bars read: :func:`go1study.reliability.trial_outcome`,
    the MPC's own definition, so that both controllers are held to the same rule."""
    row = reliability.trial_outcome(traj, condition, cfg)
    f = traj.frame  # and the net distance the CoM covered, as the terrain experiment reports it
    row["distance_m"] = metrics.distance_travelled(f["x"], f["y"]) if len(f) else np.nan
    return {k: row[k] for k in COLUMNS if k in row}


def evaluate(policy_dirs: Sequence[str | Path] | None = None, conditions: Iterable[str] = CONDITIONS,
             seeds: Iterable[int] | None = None, *, cfg: reliability.ReliabilityConfig | None = None,
             progress: bool = True, executor=None) -> pd.DataFrame:
    """Run every policy on every (condition, seed) and return the table (see :data:`COLUMNS`).

    Args:
        policy_dirs: policy folders (default :func:`shipped_policies`).
        conditions: of :data:`CONDITIONS`.
        seeds: trial seeds (default the evaluation seeds).
        cfg: the trials (default :func:`go1study.reliability.default_config`).
        progress: a tqdm bar over trials.
        executor: where the trials run (see :mod:`go1study.executor`).
    """
    cfg = reliability.default_config() if cfg is None else cfg
    dirs = [Path(d) for d in (shipped_policies() if policy_dirs is None else policy_dirs)]
    if not dirs:
        raise ValueError(f"no policy folders to evaluate (none with {rl.POLICY_FILES['weights']} under {POLICY_DIR})")
    specs: list[ControllerSpec] = [ppo(policy_dir=str(d), label=d.name) for d in dirs]
    rows = [{"recipe": recipe_of(spec.policy_dir), "policy_seed": base["policy_seed"], "policy": spec.label,
             "condition": c, "seed": s, "realtime_factor": base["realtime_factor"], "trial_key": base["trial_key"],
             **out}
            for spec, c, s, base, out in run_trials(specs, conditions, seeds, cfg, progress=progress,
                                                    executor=executor, desc="policy trials")]
    return pd.DataFrame(rows, columns=COLUMNS)


def run_trials(specs: Sequence[ControllerSpec], conditions: Iterable[str], seeds: Iterable[int] | None,
               cfg: reliability.ReliabilityConfig, *, progress: bool = True, executor=None,
               desc: str = "trials") -> list[tuple]:
    """Every controller on every (condition, seed) of the reliability study, through the cached
    :func:`run_many`: one ``(spec, condition, seed, trial_row, outcome)`` per trial, in that order."""
    conditions = list(conditions)
    for c in conditions:
        check_choice("conditions", c, CONDITIONS)
    seeds = seedlib.evaluation_seeds() if seeds is None else tuple(seeds)
    jobs = [(spec, c, s) for spec in specs for c in conditions for s in seeds]
    pairs = [(spec, reliability.scenario(c, s, cfg)) for spec, c, s in jobs]
    trajs = run_many(pairs, executor=executor, progress=progress, desc=desc)
    return [(spec, c, s, trial_row(spec, sc, traj), outcome(traj, c, cfg))
            for (spec, c, s), (_, sc), traj in zip(jobs, pairs, trajs)]


def bars(table: pd.DataFrame) -> pd.DataFrame:
    """Each policy against the RL bars: walks without a fall and with mean vx in 0.5 ± 0.05 m/s;
    at most 1 push fall and all but 2 pushes back in the band within 2 s (1 and 38 of the 40);
    the mean absolute heading drift of the walks (bar: under :data:`HEADING_DRIFT_BAR_DEG`)."""
    out = []
    for (recipe, pseed, policy), g in table.groupby(["recipe", "policy_seed", "policy"], dropna=False):
        walks, pushes = g[g["condition"] == "flat_60s"], g[g["condition"].str.startswith("push_")]
        drift = float(walks["heading_drift_deg"].abs().mean()) if len(walks) else np.nan
        out.append({
            "recipe": recipe, "policy_seed": pseed, "policy": policy,
            "walks": f"{int(walks['failed'].sum())} of {len(walks)} fell",
            "walk_vx_mps": f"{walks['mean_vx_mps'].min():.3f}–{walks['mean_vx_mps'].max():.3f}" if len(walks) else "",
            "walk_bar": bool(len(walks) and not walks["failed"].any()
                             and walks["mean_vx_mps"].sub(0.5).abs().le(0.05).all()),
            "push_falls": f"{int(pushes['failed'].sum())} of {len(pushes)}",
            "push_back_in_band": f"{int(pushes['met_push_bar'].astype(bool).sum())} of {len(pushes)}",
            "push_bar": bool(len(pushes) and pushes["failed"].sum() <= 1
                             and pushes["met_push_bar"].astype(bool).sum() >= len(pushes) - 2),
            "heading_drift_deg": drift,
            "heading_bar": bool(drift < HEADING_DRIFT_BAR_DEG),
        })
    return pd.DataFrame(out)


def merged(old: pd.DataFrame, new: pd.DataFrame) -> pd.DataFrame:
    """``new``'s rows with those of ``old`` for every other policy, sorted by recipe, training seed,
    condition and seed: a newly trained policy joins the table without rerunning the others."""
    missing = [c for c in COLUMNS if c not in old.columns]
    if missing:
        raise ValueError(f"the table to merge into lacks columns {missing}; rerun it without --merge")
    keep = old[~old["policy"].isin(set(new["policy"]))]
    out = pd.concat([keep[COLUMNS], new[COLUMNS]], ignore_index=True)
    return out.sort_values(["recipe", "policy_seed", "policy", "condition", "seed"], kind="mergesort",
                           ignore_index=True)


def main(argv=None) -> None:
    """``python -m go1study.experiments.policies``: every shipped policy on the bars' trials."""
    p = argparse.ArgumentParser(prog="python -m go1study.experiments.policies", description=main.__doc__)
    p.add_argument("--policies", default=None, help="comma-separated policy folders (default: every shipped one)")
    p.add_argument("--seeds", type=int, default=None, help="how many evaluation seeds (default: the study's)")
    p.add_argument("--merge", action="store_true",
                   help="keep the table's rows of every policy not in --policies (their trials are not rerun)")
    args = p.parse_args(argv)
    dirs = [Path(d) for d in args.policies.split(",")] if args.policies else None
    cfg = reliability.default_config()
    table = evaluate(dirs, seeds=seedlib.evaluation_seeds(args.seeds), cfg=cfg)
    extra = {"policies": sorted(set(table["policy"]))}
    if args.merge and results_path("rl_policies").is_file():
        old_record = read_results_record("rl_policies") or {}
        if old_record.get("config") != config_to_dict(cfg):
            p.error(f"--merge: {results_path('rl_policies')} was measured on other trials than "
                    "reliability.default_config()'s; rerun every policy without --merge")
        table = merged(read_results("rl_policies"), table)
        # Each policy's rows keep the commit that ran them.
        commits = dict(old_record.get("extra", {}).get("policy_commits", {})
                       or dict.fromkeys(old_record.get("extra", {}).get("policies", []), old_record.get("git_commit")))
        commits.update(dict.fromkeys(extra["policies"], git_commit()))
        extra = {"policies": sorted(set(table["policy"])), "policy_commits": commits}
    path = write_results("rl_policies", seedlib.check_evaluation_seeds(table), config=cfg, extra=extra)
    print(bars(table).to_string(index=False))
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
