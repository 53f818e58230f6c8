"""Ablation tables: the variants measured behind each preset, one row per variant.

``python -m go1study.ablations write`` writes ``data/ablations/<name>.csv`` and ``<name>.meta.json``
for every table from :mod:`go1study.ablation_records`; :func:`read` loads one for a notebook.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import pandas as pd

from go1study import ablation_records as records
from go1study.io import atomic_write_csv, atomic_write_text
from go1study.paths import ABLATION_DIR

#: The command that writes them.
WRITE_COMMAND = "python -m go1study.ablations write"

_PROVENANCE = (
    "Transcribed, not recomputed: every row was measured by an earlier version of the code and its "
    "result recorded then; this file copies those recorded numbers. `commit` is the commit where the "
    "row's result was first recorded (found with `git log -S`); `source` says how it was measured. "
    "Check out that commit to rerun a row; the code of today may give other numbers.")

_COMMON = {
    "variant": "what was tried, in words",
    "changed_fields": "the config fields changed from the base preset, `field=value; ...` (empty: the preset)",
    "walks_n": "walks of 20 s run (count)",
    "walk_falls": "of those, walks that fell (count)",
    "push_n": "150 N x 0.2 s push trials run (count)",
    "push_falls": "of those, trials that failed (count)",
    "push_met_bar": "of those, trials that met the push bar: no failure, vx back within the band of the command "
                    "in the window (count)",
    "chosen": "True for the variant the preset uses",
    "notes": "what the numbers do not say",
    "source": "how the row was measured",
    "commit": "the git commit where the row's result was first recorded",
}
_PPO = {
    "total_timesteps": "training steps", "seed": "training seed",
    "action": "`mean`: the policy's mean action; `sample`: actions drawn from its Gaussian",
    "walk_vx_min_mps": "lowest mean forward velocity of the walks (m/s)",
    "walk_vx_max_mps": "highest mean forward velocity of the walks (m/s)",
    "diag_pairs_fl_rr": "fraction of time FL and RR are both down or both up, mean of the walks (a trot's signature)",
    "diag_pairs_fr_rl": "the same for FR and RL",
    "heldout_walks_n": "walks of the held-out seeds 5-14 (count)",
    "heldout_walk_falls": "of those, walks that fell (count)",
    "heldout_push_n": "push trials of the held-out seeds 5-14 (count)",
    "heldout_push_falls": "of those, trials that failed (count)",
    "heldout_push_met_bar": "of those, trials that met the push bar (count)",
}
_PLANNER = {
    "base": "the preset the variant changes: planner.tuned() or planner.refined()",
    "vx_min_mps": "lowest mean forward velocity of the walks (m/s)",
    "vx_max_mps": "highest mean forward velocity of the walks (m/s)",
    "realtime_factor_min": "lowest real-time factor measured (simulated / wall seconds, 2 cores)",
    "realtime_factor_max": "highest real-time factor measured",
    "plan_ms_min": "lowest mean wall time per replan across runs (ms)",
    "plan_ms_max": "highest mean wall time per replan across runs (ms)",
    "rollout_batch_ms": "wall time of one batch of 32 planning rollouts of 30 steps (ms, 2 threads)",
    "base_rollout_batch_ms": "the same for the base preset's planning model (ms)",
}
_COSTS = {
    "planner": "the planner preset the cost was run with",
    "fall_times_s": "when the walks that fell fell (s)",
    "schedule_agreement_min": "lowest metrics.gait_pattern schedule agreement of the walks",
    "schedule_agreement_max": "highest schedule agreement of the walks",
    "diag_pairs_min": "lowest fraction of time the diagonal pairs are together (a trot's signature)",
    "diag_pairs_max": "highest such fraction",
    "vx_min_mps": "lowest mean forward velocity of the walks (m/s)",
    "vx_max_mps": "highest mean forward velocity of the walks (m/s)",
}
_COUNTS = ("walks_n", "walk_falls", "push_n", "push_falls", "push_met_bar", "heldout_walks_n", "heldout_walk_falls",
           "heldout_push_n", "heldout_push_falls", "heldout_push_met_bar", "total_timesteps", "seed")
_TEXT = ("variant", "changed_fields", "base", "planner", "action", "fall_times_s", "notes", "source", "commit")


@dataclass(frozen=True)
class Table:
    """One ablation table: its rows and what its columns mean."""

    name: str
    """File stem under :data:`ABLATION_DIR`."""
    description: str
    """What the table is, for its meta.json."""
    base: str
    """What ``changed_fields`` is relative to."""
    rows: tuple
    """The records, one dict per variant."""
    columns: dict
    """Column name -> meaning, in file order."""


def _columns(specific: dict) -> dict:
    """Names first, then what the variant is, the counts, the other measures and the provenance."""
    ids = ("variant", "changed_fields", "base", "planner", "total_timesteps", "seed", "action")
    counts = ("walks_n", "walk_falls", "push_n", "push_falls", "push_met_bar")
    every = {**_COMMON, **specific}
    order = [k for k in ids if k in every] + list(counts)
    order += [k for k in specific if k not in order] + [k for k in _COMMON if k not in order]
    return {k: every[k] for k in order}


TABLES = {t.name: t for t in (
    Table("ppo_recipe", "Reward, training-push, length and seed variants of the PPO recipe go1study.rl.tuned().",
          "go1study.rl.tuned()", tuple(records.PPO_RECIPE), _columns(_PPO)),
    Table("planner", "Sampling, model and refinement variants of go1study.planner.tuned() and refined().",
          "the preset in `base`", tuple(records.PLANNER), _columns(_PLANNER)),
    Table("costs", "Weights of the contact_schedule term added to go1study.costs.walking().",
          "the preset in `planner` with costs.walking()", tuple(records.COSTS), _columns(_COSTS)),
)}


def _table(name: str) -> Table:
    if name not in TABLES:
        raise ValueError(f"name must be one of {sorted(TABLES)}, got {name!r}")
    return TABLES[name]


def frame(name: str) -> pd.DataFrame:
    """The table ``name`` built from the records (what :func:`write` writes)."""
    t = _table(name)
    for i, row in enumerate(t.rows):
        unknown = set(row) - set(t.columns)
        if unknown:
            raise ValueError(f"{name} row {i} ({row.get('variant')!r}) has columns {sorted(unknown)} "
                             f"not among {list(t.columns)}")
        missing = {"variant", "changed_fields", "source", "commit"} - set(row)
        if missing:
            raise ValueError(f"{name} row {i} ({row.get('variant')!r}) lacks {sorted(missing)}")
    return _typed(pd.DataFrame(list(t.rows), columns=list(t.columns)))


def _typed(df: pd.DataFrame) -> pd.DataFrame:
    df = df.copy()
    for c in df.columns:
        if c in _COUNTS:
            df[c] = pd.array(df[c], dtype="Int64")
        elif c == "chosen":
            df[c] = df[c].fillna(False).astype(bool)
        elif c in _TEXT:
            df[c] = df[c].fillna("").astype(str)
        else:
            df[c] = df[c].astype(float)
    return df


def meta(name: str) -> dict:
    """The meta.json of table ``name``: what it is, how it was made, what each column means."""
    import go1study

    t = _table(name)
    return {"name": t.name, "description": t.description, "changed_fields_relative_to": t.base,
            "rows": len(t.rows), "provenance": _PROVENANCE, "written_by": WRITE_COMMAND,
            "records": "go1study/ablation_records.py", "package_version": go1study.__version__,
            "columns": t.columns}


def write(root: str | Path | None = None) -> list[Path]:
    """Write every table as ``<name>.csv`` and ``<name>.meta.json`` under ``root`` (atomically).

    Args:
        root: the folder (default :data:`ABLATION_DIR`).

    Returns:
        The paths written.
    """
    root = ABLATION_DIR if root is None else Path(root)
    out = []
    for name in TABLES:
        out.append(atomic_write_csv(root / f"{name}.csv", frame(name)))
        out.append(atomic_write_text(root / f"{name}.meta.json", json.dumps(meta(name), indent=2) + "\n"))
    return out


def read(name: str, root: str | Path | None = None) -> pd.DataFrame:
    """The committed table ``name`` (``ppo_recipe``, ``planner`` or ``costs``) as a DataFrame."""
    _table(name)
    path = (ABLATION_DIR if root is None else Path(root)) / f"{name}.csv"
    if not path.is_file():
        raise FileNotFoundError(f"no ablation table at {path}; write it with `{WRITE_COMMAND}`")
    return _typed(pd.read_csv(path, dtype={c: str for c in _TEXT}))


def main(argv=None) -> None:
    """``python -m go1study.ablations write [--root DIR]``: write the ablation tables."""
    import argparse

    p = argparse.ArgumentParser(prog="python -m go1study.ablations", description=main.__doc__)
    sub = p.add_subparsers(dest="cmd", required=True)
    w = sub.add_parser("write", help="write data/ablations/*.csv and *.meta.json")
    w.add_argument("--root", default=None)
    args = p.parse_args(argv)
    for path in write(args.root):
        print(f"wrote {path}")


if __name__ == "__main__":
    main()
