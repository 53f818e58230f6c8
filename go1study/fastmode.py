"""The single fast-mode switch: ``GO1STUDY_FAST=1``.

Fast mode runs the same code as the full study on smaller settings (shorter
runs, fewer seeds and samples, smaller videos) so that every notebook executes
in seconds under nbmake.
"""

from __future__ import annotations

import os
from typing import TypeVar

T = TypeVar("T")


def is_fast() -> bool:
    """True when ``GO1STUDY_FAST`` is set to a truthy value (1, true, yes)."""
    return os.environ.get("GO1STUDY_FAST", "").strip().lower() in {"1", "true", "yes", "on"}


def pick(full: T, fast: T) -> T:
    """Return ``fast`` in fast mode and ``full`` otherwise."""
    return fast if is_fast() else full
