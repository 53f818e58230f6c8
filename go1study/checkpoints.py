"""The checkpoint rule: which of a training run's saved policies a recipe ships.

A run of a recipe with ``PPOConfig.checkpoint_timesteps`` leaves several candidate policies
(:func:`go1study.training.checkpoint_dirs`, the final one among them). :func:`choose` runs each
through :func:`go1study.runner.run` on walks and pushes of *tuning* seeds (never the evaluation
seeds 100+), ranks them by :func:`rank`, and makes the winner the run's policy folder, with the
table of every candidate's trials as ``checkpoint_choice.csv``. The rule is fixed before a run
starts, so a shipped policy is the recipe's outcome, not a pick made on the results it reports.

``python -m go1study.checkpoints choose DIR [DIR ...]`` applies it to training folders, and ``...
transfer DIR ...`` writes ``data/ablations/ppo_checkpoints.csv``: every candidate on the evaluation
seeds too, to show how far the pick on tuning seeds carries.
"""

from __future__ import annotations

import argparse
import json
import shutil
import time
import warnings
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import pandas as pd

from go1study import reliability, rl, training
from go1study import seeds as seedlib
from go1study.io import atomic_write_csv, atomic_write_text
from go1study.paths import ABLATION_DIR, DATA_DIR

#: The file of a policy folder that records its choice, one row per candidate.
CHOICE_FILE = "checkpoint_choice.csv"
#: The behaviour files copied from the winning candidate into the policy folder.
_COPIED = ("weights", "normalization")


@dataclass(frozen=True)
class ChoiceConfig:
    """The trials that judge the candidates, all on tuning seeds."""

    push_seeds: tuple[int, ...] = seedlib.tuning_seeds(20)
    """Seeds of the 150 N pushes, four directions each (80 pushes)."""
    walk_seeds: tuple[int, ...] = seedlib.tuning_seeds(5)
    """Seeds of the flat walks."""
    trials: reliability.ReliabilityConfig = reliability.ReliabilityConfig.paper()
    """Lengths and pushes: the reliability study's, so the rule judges what the bars judge."""

    def __post_init__(self):
        for name in ("push_seeds", "walk_seeds"):
            seeds = getattr(self, name)
            if not seeds or any(seedlib.is_evaluation_seed(s) for s in seeds):
                raise ValueError(f"ChoiceConfig.{name} must be a non-empty tuple of tuning seeds (below "
                                 f"{seedlib.FIRST_EVALUATION_SEED}), got {seeds!r}: evaluation seeds judge "
                                 f"the chosen policy, so they may not choose it")

    @classmethod
    def fast(cls) -> "ChoiceConfig":
        """One seed of pushes (four) and one walk, seconds long (tests and fast mode)."""
        return cls(push_seeds=(0,), walk_seeds=(0,), trials=reliability.ReliabilityConfig.fast())


def default_config() -> ChoiceConfig:
    from go1study import fastmode

    return fastmode.pick(ChoiceConfig(), ChoiceConfig.fast())


def rank(scores: pd.DataFrame, command_vx_mps: float = 0.5, vx_tolerance_mps: float = 0.05,
         drift_limit_deg: float | None = None) -> pd.DataFrame:
    """``scores`` (one row per candidate: ``timesteps``, ``walk_falls``, ``walk_vx_min_mps``,
    ``walk_vx_max_mps``, ``heading_drift_deg``, ``push_falls``, ``push_missed``: pushes not meeting
    the bar, falls included) best first, with ``walks_ok``, ``push_penalty`` and ``rank`` columns.

    The rule: candidates whose walks meet the walk bars come first: all stand, mean vx within
    ``vx_tolerance_mps`` of the command, and mean absolute heading drift under ``drift_limit_deg``
    (the heading bar, :data:`go1study.experiments.policies.HEADING_DRIFT_BAR_DEG`); then the lower
    ``push_penalty``, the pushes that missed the push bar (a fall, or vx not back in the band in
    time) with each fall counted once more, since the bar allows half as many falls as misses; then
    fewer falls; then the later checkpoint (more training).
    """
    from go1study.experiments.policies import HEADING_DRIFT_BAR_DEG

    drift_limit_deg = HEADING_DRIFT_BAR_DEG if drift_limit_deg is None else drift_limit_deg
    s = scores.copy()
    s["walks_ok"] = (s["walk_falls"] == 0) & ((s["walk_vx_min_mps"] - command_vx_mps).abs() <= vx_tolerance_mps) \
        & ((s["walk_vx_max_mps"] - command_vx_mps).abs() <= vx_tolerance_mps) \
        & (s["heading_drift_deg"].abs() < drift_limit_deg)
    s["push_penalty"] = push_penalty(s["push_missed"], s["push_falls"])
    s = s.sort_values(["walks_ok", "push_penalty", "push_falls", "timesteps"],
                      ascending=[False, True, True, False], kind="mergesort").reset_index(drop=True)
    s["rank"] = range(1, len(s) + 1)
    return s


def push_penalty(missed, falls):
    """The rule's push score: pushes that missed the bar (falls among them), each fall counted once more."""
    return missed + falls


def score(candidates: Sequence[Path], cfg: ChoiceConfig, *, executor=None, progress: bool = True) -> pd.DataFrame:
    """Each candidate's trials, summed: one row per candidate (see :func:`rank`)."""
    return _tally(candidates, cfg.walk_seeds, cfg.push_seeds, cfg.trials, executor=executor, progress=progress)


def _tally(candidates: Sequence[Path], walk_seeds, push_seeds, trials: reliability.ReliabilityConfig, *,
           executor=None, progress: bool = True) -> pd.DataFrame:
    from go1study.experiments import policies
    from go1study.experiments.specs import ppo

    specs = [ppo(policy_dir=str(d), label=d.name) for d in candidates]
    rows = policies.run_trials(specs, ["flat_60s"], walk_seeds, trials, progress=progress,
                               executor=executor, desc="checkpoint walks")
    rows += policies.run_trials(specs, reliability.PUSH_CONDITIONS, push_seeds, trials, progress=progress,
                                executor=executor, desc="checkpoint pushes")
    table = pd.DataFrame([{"candidate": spec.label, "condition": c, **out} for spec, c, _, _, out in rows])
    out = []
    for d in candidates:
        g = table[table["candidate"] == d.name]
        walks, pushes = g[g["condition"] == "flat_60s"], g[g["condition"] != "flat_60s"]
        out.append({"candidate": d.name, "timesteps": json.loads((d / rl.POLICY_FILES["meta"]).read_text())
                    ["total_timesteps"],
                    "walks_n": len(walks), "walk_falls": int(walks["failed"].sum()),
                    "walk_vx_min_mps": float(walks["mean_vx_mps"].min()),
                    "walk_vx_max_mps": float(walks["mean_vx_mps"].max()),
                    "pushes_n": len(pushes), "push_falls": int(pushes["failed"].sum()),
                    "push_missed": int((~pushes["met_push_bar"].astype(bool)).sum()),
                    "heading_drift_deg": float(walks["heading_drift_deg"].abs().mean())})
    return pd.DataFrame(out)


def choose(run_dir: str | Path, cfg: ChoiceConfig | None = None, *, executor=None,
           progress: bool = True) -> pd.DataFrame:
    """Apply the rule to the training folder ``run_dir``: the winner's weights and observation
    statistics become the folder's, ``meta.json`` records which, ``checkpoint_choice.csv`` every
    candidate's scores. Idempotent: the final policy is kept as a candidate of its own first.

    Returns:
        the ranked table (:func:`rank`), with a ``chosen`` column.
    """
    from go1study.experiments.policies import HEADING_DRIFT_BAR_DEG

    cfg = default_config() if cfg is None else cfg
    run = Path(run_dir)
    meta_path = run / rl.POLICY_FILES["meta"]
    if not meta_path.is_file():
        raise FileNotFoundError(f"{run} is not a training folder ({meta_path.name} missing); train one with "
                                f"`python -m go1study.rl train --preset chosen --out {run}`")
    meta = json.loads(meta_path.read_text())
    final = training.checkpoint_dir(run, meta.get("trained_timesteps", meta["total_timesteps"]))
    if not (final / rl.POLICY_FILES["weights"]).is_file():  # the run's own final policy, before any choice
        final.mkdir(parents=True, exist_ok=True)
        for role in ("weights", "normalization", "config", "meta", "curve"):
            if (run / rl.POLICY_FILES[role]).is_file():
                shutil.copyfile(run / rl.POLICY_FILES[role], final / rl.POLICY_FILES[role])
    candidates = training.checkpoint_dirs(run)
    t0 = time.perf_counter()
    ranked = rank(score(candidates, cfg, executor=executor, progress=progress))
    ranked["chosen"] = ranked["rank"] == 1
    winner = run / "checkpoints" / ranked.loc[0, "candidate"]
    for role in _COPIED:
        if (winner / rl.POLICY_FILES[role]).is_file():
            shutil.copyfile(winner / rl.POLICY_FILES[role], run / rl.POLICY_FILES[role])
    meta.setdefault("trained_timesteps", meta["total_timesteps"])
    meta.update(total_timesteps=int(ranked.loc[0, "timesteps"]), chosen_checkpoint=str(ranked.loc[0, "candidate"]),
                choice_wall_s=time.perf_counter() - t0,
                choice_seeds={"push": list(cfg.push_seeds), "walk": list(cfg.walk_seeds)})
    atomic_write_text(meta_path, json.dumps(meta, indent=2))
    atomic_write_text(run / rl.POLICY_FILES["evaluation"], json.dumps({
        "deterministic": True,
        "why": "The recipe's checkpoint rule (go1study.checkpoints.rank): of the saved candidates, the one "
               "whose walks on tuning seeds stand with mean vx in 0.5 +/- 0.05 m/s and a mean heading drift under "
               f"{HEADING_DRIFT_BAR_DEG:g} deg, then the "
               "fewest 150 N pushes of tuning seeds missing the push bar (falls counted twice); the mean action."},
        indent=2))
    atomic_write_csv(run / CHOICE_FILE, ranked)
    return ranked


#: Every candidate of the shipped runs on the tuning and the evaluation seeds: does the rule transfer?
TRANSFER_TABLE = ABLATION_DIR / "ppo_checkpoints.csv"
_SCORES = ["walks_n", "walk_falls", "walk_vx_min_mps", "walk_vx_max_mps", "pushes_n", "push_falls", "push_missed",
           "heading_drift_deg"]


def transfer(runs: Sequence[str | Path], n_seeds: int | None = None, *, executor=None,
             progress: bool = True) -> pd.DataFrame:
    """Every candidate of each chosen run (``checkpoint_choice.csv``) beside its trials on the
    evaluation seeds (walks and pushes, as the bars): one row per (run, candidate), the tuning
    scores as ``tuning_*`` and the evaluation ones as ``evaluation_*``. It measures how well the
    rule's pick on tuning seeds predicts the evaluation; nothing is chosen on it."""
    from go1study.experiments.policies import recipe_of

    seeds = seedlib.evaluation_seeds(n_seeds)
    runs = [Path(r) for r in runs]
    for run in runs:  # every folder checked before the first trial runs
        if not (run / CHOICE_FILE).is_file():
            raise FileNotFoundError(f"{run / CHOICE_FILE} is missing: apply the rule first "
                                    f"(`python -m go1study.checkpoints choose {run}`)")
        recipe_of(run)
    out = []
    for run in runs:
        choice = pd.read_csv(run / CHOICE_FILE)
        dirs = [run / "checkpoints" / c for c in choice["candidate"]]
        evaluation = _tally(dirs, seeds, seeds, reliability.default_config(), executor=executor, progress=progress)
        merged = choice[["candidate", "timesteps", "rank", "chosen", *_SCORES]].rename(
            columns={c: f"tuning_{c}" for c in _SCORES}).merge(
            evaluation[["candidate", *_SCORES]].rename(columns={c: f"evaluation_{c}" for c in _SCORES}), on="candidate")
        cfg = rl.load_config(run)
        merged.insert(0, "policy", run.name)
        merged.insert(0, "policy_seed", cfg.seed)
        merged.insert(0, "recipe", recipe_of(run))
        merged["final"] = merged["timesteps"] == merged["timesteps"].max()
        out.append(merged)
    return pd.concat(out, ignore_index=True)


def penalty_rates(table: pd.DataFrame) -> pd.DataFrame:
    """:func:`transfer`'s table with each candidate's push penalty (:func:`rank`) per push, on the
    tuning and on the evaluation seeds, so that trials of different counts compare."""
    t = table.copy()
    for side in ("tuning", "evaluation"):
        t[f"{side}_penalty_per_push"] = push_penalty(t[f"{side}_push_missed"], t[f"{side}_push_falls"]) \
            / t[f"{side}_pushes_n"]
    return t


def picks(table: pd.DataFrame, **rule) -> pd.DataFrame:
    """The candidate :func:`rank` picks for each run of :func:`transfer`'s table from its tuning
    scores, with that candidate's evaluation columns: one row per (recipe, training seed).
    ``rule`` goes to :func:`rank` (``drift_limit_deg=float("inf")`` is the rule without its heading
    gate), so two rules' picks compare without rerunning a trial."""
    tuning = {f"tuning_{c}": c for c in _SCORES}
    out = []
    for _, run in table.groupby(["recipe", "policy_seed"], sort=True):
        best = rank(run.rename(columns=tuning), **rule).iloc[0]
        out.append(run[run["candidate"] == best["candidate"]].iloc[0])
    return pd.DataFrame(out).reset_index(drop=True)


#: What :func:`transfer_agreement` can compare, as the column suffix of each side of the table.
AGREEMENT_MEASURES = {"push_penalty": "penalty_per_push", "heading_drift": "heading_drift_deg"}


def transfer_agreement(table: pd.DataFrame, *, measure: str = "push_penalty", n_resamples: int = 2000,
                       seed: int = 0) -> dict:
    """How well the tuning seeds rank the candidates as the evaluation seeds do: Spearman's rank
    correlation of one ``measure`` (the penalty per push, or the walks' mean absolute heading
    drift) on the two sets of seeds over every candidate of :func:`transfer`'s table, with its
    p-value (``scipy.stats.spearmanr``) and a paired bootstrap 95 % interval
    (``scipy.stats.bootstrap``, candidates resampled). A candidate two runs share (a longer run of
    a recipe repeats a shorter one step for step) counts once."""
    from scipy import stats

    from go1study._validate import check_choice

    check_choice("measure", measure, tuple(AGREEMENT_MEASURES))
    tx, ty = (f"{side}_{AGREEMENT_MEASURES[measure]}" for side in ("tuning", "evaluation"))
    t = penalty_rates(table) if measure == "push_penalty" else table
    t = t.drop_duplicates(["policy_seed", "timesteps", tx, ty])
    x, y = t[tx].abs().to_numpy(), t[ty].abs().to_numpy()
    if len(x) < 3:
        raise ValueError(f"transfer_agreement needs at least 3 candidates, got {len(x)}")
    res = stats.spearmanr(x, y)
    with warnings.catch_warnings():  # a resample of few candidates can be constant: its rho is undefined
        warnings.simplefilter("ignore", (stats.ConstantInputWarning, stats.DegenerateDataWarning))
        ci = stats.bootstrap((x, y), lambda a, b: stats.spearmanr(a, b).statistic, paired=True, vectorized=False,
                             n_resamples=n_resamples, random_state=seed, method="percentile").confidence_interval
    return {"test": "Spearman rank correlation", "measure": measure, "n": len(x), "rho": float(res.statistic),
            "p_value": float(res.pvalue), "ci95_low": float(ci.low), "ci95_high": float(ci.high)}


def write_transfer(table: pd.DataFrame, runs: Sequence[str | Path] = (), path: Path | None = None, *,
                   merge: bool = False) -> Path:
    """Write :func:`transfer`'s table atomically, with a ``.meta.json`` record of how each of its
    ``runs`` was trained (its config and its ``meta.json``). ``merge`` keeps the rows and records
    of the other runs in the table at ``path``, so one new run is measured without the others."""
    from go1study.experiments.results import provenance
    from go1study.io import config_to_dict

    path = TRANSFER_TABLE if path is None else Path(path)
    trained = {Path(r).name: {"config": config_to_dict(rl.load_config(r)),
                              "meta": json.loads((Path(r) / rl.POLICY_FILES["meta"]).read_text())} for r in runs}
    if merge and path.is_file():
        old = pd.read_csv(path)
        table = pd.concat([old[~old["policy"].isin(table["policy"])], table], ignore_index=True)
        old_meta = path.with_suffix(".meta.json")
        if old_meta.is_file():
            trained = {**json.loads(old_meta.read_text()).get("runs", {}), **trained}
    made = provenance()  # before the table is written: the new table does not make the checkout dirty
    atomic_write_csv(path, table)
    meta = {"table": path.stem, "rows": len(table), "written_by": "python -m go1study.checkpoints transfer",
            "seeds": "tuning_*: the rule's trials on tuning seeds (ChoiceConfig); evaluation_*: the same kinds of "
                     "trials on the evaluation seeds, which chose nothing", "runs": trained, **made}
    atomic_write_text(path.with_suffix(".meta.json"), json.dumps(meta, indent=2, default=str) + "\n")
    return path


def main(argv=None) -> None:
    """``python -m go1study.checkpoints {choose,transfer} DIR [DIR ...]``: apply the checkpoint rule to
    training folders, or measure every candidate of chosen folders on the evaluation seeds."""
    p = argparse.ArgumentParser(prog="python -m go1study.checkpoints", description=main.__doc__)
    p.add_argument("what", choices=("choose", "transfer"),
                   help=f"choose: the rule, in place; transfer: -> {TRANSFER_TABLE.relative_to(DATA_DIR.parent)}")
    p.add_argument("runs", nargs="+", help="training folders written with PPOConfig.checkpoint_timesteps")
    p.add_argument("--merge", action="store_true",
                   help="transfer: keep the committed table's rows (and records) of every other run")
    args = p.parse_args(argv)
    if args.what == "transfer":
        table = transfer(args.runs)
        print(table.to_string(index=False))
        print(f"wrote {write_transfer(table, args.runs, merge=args.merge)}")
        return
    for run in args.runs:
        ranked = choose(run)
        print(run)
        print(ranked.drop(columns=["chosen"]).to_string(index=False))


if __name__ == "__main__":
    main()
