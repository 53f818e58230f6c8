"""Input checks shared by the public API.

Every message names the field, the value received and what is allowed, so that
a reader can fix the call without opening the source.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from numbers import Real

import numpy as np


def check_real(field: str, value, *, min_value: float | None = None, max_value: float | None = None,
               strict_min: bool = False, allow_none: bool = False) -> float | None:
    """Check that ``value`` is a finite real number within bounds and return it as float."""
    if value is None and allow_none:
        return None
    if isinstance(value, bool) or not isinstance(value, (Real, np.floating, np.integer)):
        raise TypeError(f"{field} must be a real number, got {value!r} of type {type(value).__name__}")
    value = float(value)
    if not math.isfinite(value):
        raise ValueError(f"{field} must be finite, got {value!r}")
    if min_value is not None:
        if strict_min and value <= min_value:
            raise ValueError(f"{field} must be > {min_value}, got {value!r}")
        if not strict_min and value < min_value:
            raise ValueError(f"{field} must be >= {min_value}, got {value!r}")
    if max_value is not None and value > max_value:
        raise ValueError(f"{field} must be <= {max_value}, got {value!r}")
    return value


def check_positive(field: str, value) -> float:
    """A finite number strictly greater than zero."""
    return check_real(field, value, min_value=0.0, strict_min=True)


def check_int(field: str, value, *, min_value: int | None = None, max_value: int | None = None) -> int:
    """Check that ``value`` is an integer (not a bool) within bounds."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise TypeError(f"{field} must be an integer, got {value!r} of type {type(value).__name__}")
    value = int(value)
    if min_value is not None and value < min_value:
        raise ValueError(f"{field} must be >= {min_value}, got {value!r}")
    if max_value is not None and value > max_value:
        raise ValueError(f"{field} must be <= {max_value}, got {value!r}")
    return value


def check_choice(field: str, value, allowed: Iterable[str]) -> str:
    """Check that ``value`` is one of the ``allowed`` strings."""
    allowed = tuple(allowed)
    if not isinstance(value, str) or value not in allowed:
        raise ValueError(f"{field} must be one of {list(allowed)}, got {value!r}")
    return value


def check_vector(field: str, value, length: int) -> np.ndarray:
    """Check that ``value`` is a finite real vector of the given length."""
    if isinstance(value, (str, bytes)) or not isinstance(value, (Sequence, np.ndarray)):
        raise TypeError(f"{field} must be a sequence of {length} numbers, got {value!r}")
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise TypeError(f"{field} must be a sequence of {length} numbers, got {value!r}") from None
    if arr.shape != (length,):
        raise ValueError(f"{field} must have shape ({length},), got shape {arr.shape} from {value!r}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{field} must be finite, got {value!r}")
    return arr


def check_array(field: str, value, *, ndim: int | None = None, finite: bool = True) -> np.ndarray:
    """Check that ``value`` converts to a float array (optionally of ``ndim`` dims, finite)."""
    if isinstance(value, (str, bytes)):
        raise TypeError(f"{field} must be an array of numbers, got {_short(value)} of type {type(value).__name__}")
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise TypeError(f"{field} must be an array of numbers, got {_short(value)} of type "
                        f"{type(value).__name__}") from None
    if ndim is not None and arr.ndim != ndim:
        raise ValueError(f"{field} must be {ndim}-dimensional, got shape {arr.shape}")
    if finite and not np.all(np.isfinite(arr)):
        bad = np.argwhere(~np.isfinite(arr))[0]
        where = tuple(int(i) for i in bad) if arr.ndim > 1 else int(bad[0]) if arr.ndim else ()
        raise ValueError(f"{field} must contain only finite values, got {float(arr[tuple(bad)])!r} at index {where}")
    return arr


def check_bool(field: str, value) -> bool:
    """Check that ``value`` is a bool (``numpy.bool_`` too)."""
    if not isinstance(value, (bool, np.bool_)):
        raise TypeError(f"{field} must be a bool, got {value!r} of type {type(value).__name__}")
    return bool(value)


def _short(value, limit: int = 60) -> str:
    text = repr(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."
