"""The trot schedule shared by the PPO reward and the MPC walking cost.

A trot moves the diagonal leg pairs (FL, RR) and (FR, RL) half a cycle apart.
Each foot's reference clearance is ``swing_height * max(0, sin(2π(phase + offset)))``:
in the air for half of the cycle, on the ground for the other half. A duty factor above 0.5 (the
share of the cycle a foot stands) shortens the swing to ``1 − duty`` of the cycle, a half-sine
arc, so that all four feet stand for a moment between the two diagonals' swings.
"""

from __future__ import annotations

import numpy as np

#: Phase offsets in leg order FL, FR, RL, RR (cycles).
TROT_OFFSETS = np.array([0.0, 0.5, 0.5, 0.0])


def phase_at(time_s, cadence_hz: float):
    """Gait phase in cycles, in [0, 1), at ``time_s``."""
    return np.mod(np.asarray(time_s) * cadence_hz, 1.0)


def trot_reference_heights(phase, swing_height_m: float, duty_factor: float = 0.5) -> np.ndarray:
    """Reference foot clearance (m) of the four feet: shape ``phase.shape + (4,)``."""
    if duty_factor == 0.5:
        s = np.sin(2 * np.pi * (np.asarray(phase)[..., None] + TROT_OFFSETS))
        return swing_height_m * np.maximum(s, 0.0)
    if not 0.0 < duty_factor < 1.0:
        raise ValueError(f"duty_factor must be in (0, 1), the share of the cycle a foot stands, got {duty_factor!r}")
    swing = 1.0 - duty_factor
    u = np.mod(np.asarray(phase)[..., None] + TROT_OFFSETS, 1.0)
    return swing_height_m * np.where(u < swing, np.sin(np.pi * u / swing), 0.0)


def in_stance(phase, duty_factor: float = 0.5) -> np.ndarray:
    """Whether each foot (FL, FR, RL, RR) is in the schedule's stance part: shape ``phase.shape + (4,)``."""
    return trot_reference_heights(phase, 1.0, duty_factor) <= 0
