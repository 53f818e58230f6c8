"""Filesystem locations, resolved from the package rather than the working directory.

nbmake runs each notebook with the notebook's folder as working directory, so
nothing in the study may depend on ``os.getcwd()``.
"""

from __future__ import annotations

import os
from pathlib import Path

#: The repository root (the folder that holds ``go1study/``).
REPO_ROOT = Path(__file__).resolve().parent.parent
#: Small artifacts that are committed: the trained policy and result tables.
DATA_DIR = REPO_ROOT / "data"
POLICY_DIR = DATA_DIR / "policies"
RESULTS_DIR = DATA_DIR / "results"
ABLATION_DIR = DATA_DIR / "ablations"
NOTEBOOK_DIR = REPO_ROOT / "notebooks"


def cache_dir() -> Path:
    """Where regenerable results are cached (ignored by git).

    ``GO1STUDY_CACHE`` overrides the default ``<repo>/.cache``; fast mode uses a
    separate sub-folder so that small runs never mix with full ones.
    """
    root = Path(os.environ.get("GO1STUDY_CACHE", REPO_ROOT / ".cache"))
    from go1study.fastmode import is_fast

    return root / ("fast" if is_fast() else "full")


def output_dir() -> Path:
    """Where videos, checkpoints and other large outputs go (ignored by git)."""
    return Path(os.environ.get("GO1STUDY_OUTPUT", REPO_ROOT / "outputs"))
