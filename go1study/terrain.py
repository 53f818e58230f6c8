"""The uneven scene's ground: seeded fractal heightfields, and the ground height under a point."""

from __future__ import annotations

import mujoco
import numpy as np

from go1study._validate import check_int

#: Name of the heightfield geom and asset in the compiled model.
TERRAIN_NAME = "terrain"
#: Extent of the uneven patch: x from -3 to 21 m, y from -4 to 4 m.
_TERRAIN_CENTER = (9.0, 0.0)
_TERRAIN_HALF = (12.0, 4.0)


def fractal_heightfield(*, nrow: int, ncol: int, seed: int, octaves: int = 4,
                        base_cells: int = 16) -> np.ndarray:
    """Seeded fractal (multi-octave value) noise in [0, 1] of shape ``(nrow, ncol)``.

    Each octave is a random grid, upsampled with cubic interpolation; octave
    ``o`` has twice the frequency and half the amplitude of octave ``o-1``.
    """
    from scipy.ndimage import zoom

    check_int("nrow", nrow, min_value=2)
    check_int("ncol", ncol, min_value=2)
    check_int("seed", seed, min_value=0)
    rng = np.random.default_rng(seed)
    field = np.zeros((nrow, ncol))
    for o in range(octaves):
        cells = max(2, base_cells * 2**o)
        coarse = rng.standard_normal((max(2, nrow * cells // max(nrow, ncol)) + 1, cells + 1))
        up = zoom(coarse, (nrow / coarse.shape[0], ncol / coarse.shape[1]), order=3)
        field += 0.5**o * up[:nrow, :ncol]
    field -= field.min()
    span = field.max()
    return field / span if span > 0 else field


def terrain_data(cfg, nrow: int, ncol: int) -> np.ndarray:
    """The uneven scene's heightfield of ``cfg`` (a :class:`~go1study.model.SceneConfig`), level
    around the start."""
    heights = fractal_heightfield(nrow=nrow, ncol=ncol, seed=cfg.terrain_seed)
    # Keep the spawn area level: blend to zero height within the flat radius.
    ys = np.linspace(-_TERRAIN_HALF[1], _TERRAIN_HALF[1], nrow) + _TERRAIN_CENTER[1]
    xs = np.linspace(-_TERRAIN_HALF[0], _TERRAIN_HALF[0], ncol) + _TERRAIN_CENTER[0]
    xx, yy = np.meshgrid(xs, ys)
    r = np.hypot(xx, yy)
    blend = np.clip((r - cfg.terrain_flat_radius_m) / 0.5, 0.0, 1.0)
    return heights * blend


def terrain_height(model: mujoco.MjModel, x: float, y: float) -> float:
    """Ground height (m) of the model at world ``(x, y)``: 0 outside the heightfield."""
    return float(ground_heights(model, np.asarray(x, float), np.asarray(y, float)))


def ground_heights(model: mujoco.MjModel, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Ground heights (m) at world points ``(x, y)`` (arrays of one shape): the nearest cell of
    the heightfield, 0 outside it and in scenes without one (flat, slippery)."""
    hid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_HFIELD, TERRAIN_NAME)
    if hid < 0:
        return np.zeros(np.broadcast(x, y).shape)
    nrow, ncol = model.hfield_nrow[hid], model.hfield_ncol[hid]
    sx, sy, top, _ = model.hfield_size[hid]
    adr = model.hfield_adr[hid]
    data = model.hfield_data[adr: adr + nrow * ncol].reshape(nrow, ncol)
    u = (x - _TERRAIN_CENTER[0] + sx) / (2 * sx) * (ncol - 1)
    v = (y - _TERRAIN_CENTER[1] + sy) / (2 * sy) * (nrow - 1)
    inside = (u >= 0) & (u <= ncol - 1) & (v >= 0) & (v <= nrow - 1)
    ui = np.clip(np.rint(u), 0, ncol - 1).astype(int)
    vi = np.clip(np.rint(v), 0, nrow - 1).astype(int)
    return np.where(inside, data[vi, ui] * top, 0.0)
