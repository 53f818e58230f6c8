"""Splines of joint targets: the plans of :mod:`go1study.planner` are a few knots over the horizon."""

from __future__ import annotations

import numpy as np

from go1study._validate import check_choice

INTERPOLATIONS = ("zero", "linear", "cubic")


def interpolate(knot_times: np.ndarray, knot_values: np.ndarray, query_times: np.ndarray, kind: str) -> np.ndarray:
    """Evaluate a spline through ``(knot_times, knot_values)`` at ``query_times``.

    Args:
        knot_times: (K,) increasing knot times.
        knot_values: (K, ...) values at the knots.
        query_times: (Q,) times; outside the knots the end values are held.
        kind: ``zero`` (hold the previous knot), ``linear`` or ``cubic``
            (Hermite with finite-difference slopes, as MJPC's cubic spline).

    Returns:
        (Q, ...) values. The map is linear in ``knot_values``.
    """
    check_choice("kind", kind, INTERPOLATIONS)
    tk = np.asarray(knot_times, dtype=float)
    vk = np.asarray(knot_values, dtype=float)
    q = np.clip(np.asarray(query_times, dtype=float), tk[0], tk[-1])
    K = len(tk)
    if K == 1:
        return np.repeat(vk[:1], len(q), axis=0)
    seg = np.clip(np.searchsorted(tk, q, side="right") - 1, 0, K - 2)
    t0, t1 = tk[seg], tk[seg + 1]
    u = (q - t0) / (t1 - t0)
    shape = (len(q),) + (1,) * (vk.ndim - 1)
    u = u.reshape(shape)
    p0, p1 = vk[seg], vk[seg + 1]
    if kind == "zero":
        return np.where(u >= 1.0, p1, p0)
    if kind == "linear":
        return p0 + u * (p1 - p0)
    # Finite-difference slopes: central inside, one-sided at the ends.
    slopes = np.empty_like(vk)
    slopes[1:-1] = (vk[2:] - vk[:-2]) / (tk[2:] - tk[:-2]).reshape((-1,) + (1,) * (vk.ndim - 1))
    slopes[0] = (vk[1] - vk[0]) / (tk[1] - tk[0])
    slopes[-1] = (vk[-1] - vk[-2]) / (tk[-1] - tk[-2])
    dt = (t1 - t0).reshape(shape)
    u2, u3 = u * u, u * u * u
    h00, h10, h01, h11 = 2 * u3 - 3 * u2 + 1, u3 - 2 * u2 + u, -2 * u3 + 3 * u2, u3 - u2
    return h00 * p0 + h10 * dt * slopes[seg] + h01 * p1 + h11 * dt * slopes[seg + 1]


def interpolation_matrix(knot_times: np.ndarray, query_times: np.ndarray, kind: str) -> np.ndarray:
    """(Q, K) matrix W with ``interpolate(knot_times, V, query_times, kind) == W @ V``."""
    return interpolate(knot_times, np.eye(len(knot_times)), query_times, kind)
