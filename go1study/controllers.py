"""The controller interface of the closed-loop runner, and a standing controller.

A controller is any object with:

* ``control_dt_s``: how often the runner asks it for an action (s), a multiple
  of the physics step;
* ``reset(*, model, data, scenario)``: called once before a trial, with the
  real simulation (read-only by convention) and the :class:`~go1study.runner.Scenario`;
* ``act(*, model, data) -> np.ndarray``: 12 joint position targets (rad) in
  actuator order, held until the next call.

PPO (:mod:`go1study.rl`) and predictive sampling (:mod:`go1study.planner`)
provide adapters with this interface, so both go through the same loop.
"""

from __future__ import annotations

from typing import Protocol, runtime_checkable

import mujoco
import numpy as np

from go1study import model as go1
from go1study._validate import check_positive


@runtime_checkable
class Controller(Protocol):
    """What :func:`go1study.runner.run` needs from a controller."""

    control_dt_s: float

    def reset(self, *, model: mujoco.MjModel, data: mujoco.MjData, scenario) -> None: ...

    def act(self, *, model: mujoco.MjModel, data: mujoco.MjData) -> np.ndarray: ...


class StandController:
    """Holds the home pose: the baseline for tests and for push-response sanity checks.

    Args:
        control_dt_s: control period (s).
    """

    name = "stand"

    def __init__(self, *, control_dt_s: float = 0.02):
        self.control_dt_s = check_positive("control_dt_s", control_dt_s)

    def reset(self, *, model, data, scenario) -> None:
        pass

    def act(self, *, model, data) -> np.ndarray:
        return go1.HOME_JOINTS.copy()

    def describe(self) -> dict:
        return {"controller": self.name, "control_dt_s": self.control_dt_s}
