"""The MPC controller of the runner, and the record of its replans for the fall analysis."""

from __future__ import annotations

import mujoco
import numpy as np

from go1study.planner.config import PlannerConfig, tuned
from go1study.planner.sampler import PredictiveSampler


class PlanRecorder:
    """What the planner saw and predicted at each replan, for the fall analysis (``go1study.falls``).

    Per replan: the time, the winning plan's total cost, the trunk pose (qpos[:7]) it predicts
    over the horizon, the action applied from then, and the true state and sensors of the
    simulation it planned from.
    """

    def __init__(self):
        self.time, self.best_cost, self.predicted, self.ctrl = [], [], [], []
        self.qpos, self.qvel, self.sensordata = [], [], []

    def record(self, t: float, best_cost: float, predicted_qpos: np.ndarray, ctrl: np.ndarray,
               data: mujoco.MjData) -> None:
        self.time.append(t)
        self.best_cost.append(best_cost)
        self.predicted.append(predicted_qpos)
        self.ctrl.append(np.array(ctrl, dtype=float))
        self.qpos.append(data.qpos.copy())
        self.qvel.append(data.qvel.copy())
        self.sensordata.append(data.sensordata.copy())

    def arrays(self) -> dict[str, np.ndarray]:
        """The records stacked: ``time`` (R,), ``best_cost`` (R,), ``predicted`` (R, H, 7),
        ``ctrl`` (R, nu) the action applied from then, ``qpos`` (R, nq), ``qvel`` (R, nv),
        ``sensordata`` (R, nsensordata)."""
        return {"time": np.array(self.time), "best_cost": np.array(self.best_cost),
                "predicted": np.array(self.predicted), "ctrl": np.array(self.ctrl), "qpos": np.array(self.qpos),
                "qvel": np.array(self.qvel), "sensordata": np.array(self.sensordata)}


class MPCController:
    """Predictive-sampling MPC for :func:`go1study.runner.run`.

    Args:
        config: the :class:`PlannerConfig` (default :func:`tuned`).
        record: keep a :class:`PlanRecorder` of every replan (``controller.recorder``), for the
            fall analysis; it does not change what the planner does.
    """

    name = "mpc"

    def __init__(self, config: PlannerConfig | None = None, *, record: bool = False):
        self.config = tuned() if config is None else config
        if not isinstance(self.config, PlannerConfig):
            raise TypeError(f"config must be a PlannerConfig, got {self.config!r}")
        self.control_dt_s = self.config.control_dt_s
        self.planner: PredictiveSampler | None = None
        self._planner_key = None
        self._next_plan_t = 0.0
        self.record = bool(record)
        self.recorder: PlanRecorder | None = None
        self._ramping, self._command_vx, self._t0 = False, 0.0, 0.0
        self.velocity_offset_mps = 0.0
        """The integral action's current offset of the velocity goal (m/s)."""

    def reset(self, *, model, data, scenario) -> None:
        key = (scenario.scene, scenario.model)
        if self.planner is None or self._planner_key != key:
            if self.planner is not None:
                self.planner.close()
            self.planner = PredictiveSampler(self.config, scenario.scene, model_cfg=scenario.model,
                                             seed=scenario.seed)
            self._planner_key = key
        self.planner.reset(seed=scenario.seed, t0=float(data.time))
        self.planner.reset_stats()
        self.recorder = PlanRecorder() if self.record else None
        self.planner.recorder = self.recorder
        self._command_vx = float(scenario.command_vx_mps)
        self._t0 = float(data.time)
        self._ramping = self.config.goal_ramp_s > 0
        self._goal_vx = 0.0 if self._ramping else self._command_vx
        self.velocity_offset_mps = 0.0
        self.planner.set_goal(self._goal_vx)
        self._next_plan_t = float(data.time)

    def act(self, *, model, data) -> np.ndarray:
        t = float(data.time)
        if t >= self._next_plan_t - 1e-9:
            if self._ramping:
                frac = min(1.0, (t - self._t0) / self.config.goal_ramp_s)
                self._goal_vx = frac * self._command_vx
                self._ramping = frac < 1.0
            self.planner.set_goal(self._goal_vx + self._integrate_velocity(float(data.qvel[0])))
            self.planner.plan(data)
            self._next_plan_t = t + self.config.replan_period_s
        return self.planner.action(t)

    def _integrate_velocity(self, vx: float) -> float:
        """Advance the integral action by one replan period on the measured world-frame vx; the offset."""
        cfg = self.config
        error = self._goal_vx - vx
        if cfg.velocity_integral_gain > 0 and abs(error) < cfg.velocity_integral_band_mps:
            step = cfg.velocity_integral_gain * cfg.replan_period_s * error
            self.velocity_offset_mps = float(np.clip(self.velocity_offset_mps + step,
                                                     -cfg.velocity_integral_limit_mps,
                                                     cfg.velocity_integral_limit_mps))
        return self.velocity_offset_mps

    def describe(self) -> dict:
        from go1study.io import config_to_dict

        out = {"controller": self.name, "control_dt_s": self.control_dt_s, "planner": config_to_dict(self.config)}
        if self.planner is not None:
            s = self.planner.stats
            n = max(1, s["replans"])
            out.update(replans=s["replans"], plan_ms_mean=1e3 * s["plan_wall_s"] / n,
                       plan_ms_max=1e3 * s["plan_wall_max_s"],
                       rollout_fraction=s["rollout_wall_s"] / max(1e-12, s["plan_wall_s"]),
                       extra_fraction=s["extra_replans"] / n, velocity_offset_mps=self.velocity_offset_mps)
        return out

    def close(self) -> None:
        if self.planner is not None:
            self.planner.close()
            self.planner = None
