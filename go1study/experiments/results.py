"""Results tables: full runs write ``data/results/<name>.csv`` (committed) with a ``.meta.json``
record; fast runs write under the fast cache, so they never overwrite shipped results."""

from __future__ import annotations

import dataclasses
import datetime
import json
import platform
import re
import subprocess
import warnings
from collections.abc import Iterable, Sequence
from pathlib import Path

import mujoco
import pandas as pd

import go1study
from go1study import fastmode, seeds
from go1study.io import atomic_write_csv, atomic_write_text, config_to_dict
from go1study.paths import REPO_ROOT, RESULTS_DIR, cache_dir
from go1study.runner import git_commit

#: Each results table and the notebook that writes it.
RESULT_TABLES = {
    "standardized_task": "07_standardized_task",
    "push_x": "08_pushes",
    "push_y": "08_pushes",
    "max_push": "09_max_push",
    "max_push_probes": "09_max_push",
    "max_push_curve": "09_max_push",
    "cost_of_transport": "10_cost_of_transport",
    "terrain": "11_terrain",
    "failure_recovery": "12_failure_recovery",
    "joint_usage": "12_failure_recovery",
    "claims": "13_results",
    "rl_policies": "03_ppo_evaluation",
}
#: Results tables written by a command rather than a notebook, and that command.
RESULT_COMMANDS = {
    "mpc_reliability": "python -m go1study.reliability bars",
    "rl_policies": "python -m go1study.experiments.policies",
}
_NAME = re.compile(r"^[a-z0-9][a-z0-9_]*$")


def results_dir() -> Path:
    """Where results tables go: ``data/results`` in full mode (committed), ``<fast cache>/results`` in fast mode."""
    return cache_dir() / "results" if fastmode.is_fast() else RESULTS_DIR


def results_path(name: str) -> Path:
    """The CSV path of results table ``name`` (see :func:`results_dir`)."""
    if not isinstance(name, str) or not _NAME.match(name):
        raise ValueError(f"results table name must be lower-case letters, digits and '_', got {name!r}")
    return results_dir() / f"{name}.csv"


def git_state() -> dict:
    """The checkout's commit and whether tracked files differ from it (``dirty``; None outside git)."""
    try:
        out = subprocess.run(["git", "-C", str(REPO_ROOT), "status", "--porcelain", "--untracked-files=no"],
                             capture_output=True, text=True, timeout=10)
        dirty = bool(out.stdout.strip()) if out.returncode == 0 else None
    except (OSError, subprocess.SubprocessError):
        dirty = None
    return {"git_commit": git_commit(), "git_dirty": dirty}


def provenance() -> dict:
    """How a result was made: package, Python and MuJoCo versions, git commit and dirtiness, the time (UTC)."""
    return {"package_version": go1study.__version__, "python_version": platform.python_version(),
            "mujoco_version": mujoco.__version__, **git_state(),
            "written_at": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds")}


def _portable(controller: dict) -> dict:
    """A controller's record with its ``policy_dir`` relative to the checkout when it lies inside it,
    so that a record reads the same whichever clone or copy wrote it."""
    d, root = controller.get("policy_dir"), REPO_ROOT.resolve()
    if d and Path(d).resolve().is_relative_to(root):
        controller = {**controller, "policy_dir": Path(d).resolve().relative_to(root).as_posix()}
    return controller


def write_results(name: str, frame: pd.DataFrame, *, config=None, controllers: Sequence = (),
                  extra: dict | None = None, evaluation_seeds: bool = True) -> Path:
    """Write a tidy per-trial table atomically, with a ``<name>.meta.json`` record beside it.

    Args:
        name: the table (lower-case letters, digits and ``_``).
        frame: one row per trial.
        config: the experiment's config (a dataclass of :mod:`~go1study.experiments.configs`, or a dict).
        controllers: the :class:`~go1study.experiments.specs.ControllerSpec` s that ran.
        extra: further settings to record.
        evaluation_seeds: a ``seed`` column must hold evaluation seeds only
            (:func:`go1study.seeds.check_evaluation_seeds`): a full-mode table that does not
            raises ``ValueError``; in fast mode, a smoke run, it warns. False for tuning tables.

    The record holds the config (and its class), the controllers, fast mode, the row count and
    :func:`provenance` (versions, git commit, whether the working tree was dirty, the time).
    """
    if not isinstance(frame, pd.DataFrame):
        raise TypeError(f"frame must be a pandas DataFrame, got {type(frame).__name__}")
    path = results_path(name)
    if evaluation_seeds and "seed" in frame.columns:
        try:
            seeds.check_evaluation_seeds(frame, name=f"results table {name!r}")
        except ValueError as err:
            if not fastmode.is_fast():
                raise
            warnings.warn(str(err), stacklevel=2)
    meta = {"table": name, "notebook": RESULT_TABLES.get(name), "rows": len(frame), "columns": list(frame.columns),
            "fast_mode": fastmode.is_fast(), **provenance(),
            "config_class": type(config).__name__ if dataclasses.is_dataclass(config) else None,
            "config": config_to_dict(config or {}), "controllers": [_portable(config_to_dict(c)) for c in controllers],
            **({"extra": config_to_dict(extra)} if extra else {})}
    atomic_write_csv(path, frame)
    atomic_write_text(path.with_suffix(".meta.json"), json.dumps(meta, indent=2, default=str) + "\n")
    return path


def read_results(name: str) -> pd.DataFrame:
    """Read results table ``name``; a missing one says which notebook makes it."""
    path = results_path(name)
    if not path.is_file() and name in RESULT_COMMANDS:
        mode = "GO1STUDY_FAST=1 " if fastmode.is_fast() else ""
        raise FileNotFoundError(f"no results table {name!r} at {path}; write it with `{mode}{RESULT_COMMANDS[name]}`")
    if not path.is_file():
        nb = RESULT_TABLES.get(name, "the notebook that writes it")
        mode = "GO1STUDY_FAST=1 " if fastmode.is_fast() else ""
        raise FileNotFoundError(f"no results table {name!r} at {path}; run notebooks/{nb}.py first "
                                f"({mode}jupyter-execute, or `make study{' FAST=1' if mode else ''}`)")
    return pd.read_csv(path)


def read_results_record(name: str) -> dict | None:
    """The ``<name>.meta.json`` record written beside a results table (None when there is none)."""
    path = results_path(name).with_suffix(".meta.json")
    return json.loads(path.read_text()) if path.is_file() else None


def load_results(names: Iterable[str] | None = None) -> dict[str, pd.DataFrame | None]:
    """Every results table that exists (None for those not made yet)."""
    out = {}
    for name in names or [n for n in RESULT_TABLES if n != "claims"]:
        try:
            out[name] = read_results(name)
        except FileNotFoundError:
            out[name] = None
    return out


