"""The one closed loop that every controller and every experiment goes through.

``run(controller, scenario) -> Trajectory`` steps a :class:`ClosedLoop` to its end; the live
viewer (:mod:`go1study.watch`) steps the same object, so what it shows is what ``run`` records.
The runner builds the scene, resets the robot to its home pose, asks the controller for joint
targets every ``controller.control_dt_s``, applies the scenario's pushes to the trunk through
``xfrc_applied`` (world frame, at the trunk's centre of mass), logs a tidy row
every ``scenario.log_dt_s`` and watches for the paper's failure: any robot geom
other than the four feet touching the ground. Physics advances with
``mj_step(model, data, nstep)`` in chunks between events (control, log, push
start or end), so contacts are checked at least every control or log period.
Each chunk starts with ``mj_step1`` (positions, contacts, sensors of the
current state) and ends the first substep with ``mj_step2``: what is logged,
checked and shown to the controller is the present state, not the state one
substep earlier that a bare ``mj_step`` leaves behind.

A failure does not stop the trial unless ``scenario.stop_on_failure`` is set:
the paper counts a fall whether or not the robot recovers, and the recovery
experiment needs to see what happens next. A diverging simulation (NaN, or
MuJoCo's bad-acceleration warning) and a non-finite action end the trial as
failed with the reason recorded; they never raise. MuJoCo resets the state
when it warns about a bad position, velocity or acceleration, so the runner
watches those warnings as well as NaN.
"""

from __future__ import annotations

import dataclasses
import functools
import subprocess
import time
from dataclasses import dataclass, field
from typing import Any

import mujoco
import numpy as np
import pandas as pd

import go1study
from go1study import model as go1
from go1study._validate import check_int, check_positive, check_real, check_vector
from go1study.paths import REPO_ROOT


@dataclass(frozen=True)
class Push:
    """A constant world-frame force on the trunk's centre of mass."""

    force_n: tuple[float, float, float]
    """Force vector (N), world frame."""
    start_s: float
    """When the push starts (s from the start of the trial)."""
    duration_s: float = 0.2
    """How long it lasts (s); the paper uses 0.2 s."""

    def __post_init__(self):
        force = check_vector("Push.force_n", self.force_n, 3)
        object.__setattr__(self, "force_n", tuple(float(f) for f in force))
        check_real("Push.start_s", self.start_s, min_value=0.0)
        check_positive("Push.duration_s", self.duration_s)

    @property
    def end_s(self) -> float:
        return self.start_s + self.duration_s

    @property
    def magnitude_n(self) -> float:
        return float(np.linalg.norm(self.force_n))


#: Unit directions of the paper's four pushes.
PUSH_DIRECTIONS = {"+x": (1.0, 0.0, 0.0), "-x": (-1.0, 0.0, 0.0), "+y": (0.0, 1.0, 0.0), "-y": (0.0, -1.0, 0.0)}


def push_along(direction: str, *, force_n: float, start_s: float, duration_s: float = 0.2) -> Push:
    """A push of ``force_n`` newtons along ``"+x"``, ``"-x"``, ``"+y"`` or ``"-y"``."""
    if direction not in PUSH_DIRECTIONS:
        raise ValueError(f"direction must be one of {list(PUSH_DIRECTIONS)}, got {direction!r}")
    check_real("force_n", force_n, min_value=0.0)
    unit = np.array(PUSH_DIRECTIONS[direction])
    return Push(force_n=tuple(unit * force_n), start_s=start_s, duration_s=duration_s)


@dataclass(frozen=True)
class Scenario:
    """One trial: where, how long, what command, which seed, which pushes."""

    scene: go1.SceneConfig = field(default_factory=go1.SceneConfig)
    """The ground (``go1study.model.scene("flat")`` etc.); a scene name is accepted too."""
    duration_s: float = 20.0
    """Simulated length of the trial (s)."""
    command_vx_mps: float = 0.5
    """Commanded forward velocity along world +x (m/s)."""
    seed: int = 0
    """Seed of the initial joint perturbation, handed to the controller too (and recorded)."""
    init_joint_noise_rad: float = 0.02
    """Uniform perturbation of the initial joint angles (rad), drawn from ``seed``: the same
    start for every controller given a seed, a different one for each seed."""
    pushes: tuple[Push, ...] = ()
    """Pushes applied during the trial; each must end before ``duration_s``, and its start and
    duration must be multiples of the physics step (forces act per step)."""
    log_dt_s: float = 0.02
    """Logging period of the trajectory (s); a multiple of the physics step."""
    model: go1.ModelConfig = field(default_factory=go1.ModelConfig)
    """Simulation settings (physics step, servo gains, torque limits)."""
    stop_on_failure: bool = False
    """End the trial at the first failure instead of watching the recovery."""

    def __post_init__(self):
        if isinstance(self.scene, str):
            object.__setattr__(self, "scene", go1.scene(self.scene))
        if not isinstance(self.scene, go1.SceneConfig):
            raise TypeError(f"Scenario.scene must be a SceneConfig or a scene name {list(go1.SCENES)}, "
                            f"got {self.scene!r}")
        if not isinstance(self.model, go1.ModelConfig):
            raise TypeError(f"Scenario.model must be a ModelConfig, got {self.model!r}")
        check_positive("Scenario.duration_s", self.duration_s)
        check_real("Scenario.command_vx_mps", self.command_vx_mps, min_value=-2.0, max_value=2.0)
        check_int("Scenario.seed", self.seed, min_value=0)
        check_real("Scenario.init_joint_noise_rad", self.init_joint_noise_rad, min_value=0.0, max_value=0.3)
        check_positive("Scenario.log_dt_s", self.log_dt_s)
        if not isinstance(self.stop_on_failure, bool):
            raise TypeError(f"Scenario.stop_on_failure must be a bool, got {self.stop_on_failure!r}")
        _check_multiple("Scenario.log_dt_s", self.log_dt_s, self.model.timestep_s)
        pushes = tuple(self.pushes) if isinstance(self.pushes, (list, tuple)) else self.pushes
        if not isinstance(pushes, tuple) or not all(isinstance(p, Push) for p in pushes):
            raise TypeError(f"Scenario.pushes must be a tuple of Push, got {self.pushes!r}")
        object.__setattr__(self, "pushes", pushes)
        for i, p in enumerate(pushes):
            # Forces act per physics step: a push off that grid would silently gain or lose a step of impulse.
            _check_on_grid(f"Scenario.pushes[{i}].start_s", p.start_s, self.model.timestep_s)
            _check_on_grid(f"Scenario.pushes[{i}].duration_s", p.duration_s, self.model.timestep_s)
            if p.end_s > self.duration_s + 1e-9:
                raise ValueError(
                    f"Scenario.pushes[{i}] ends at {p.end_s:g} s, after the trial's duration_s={self.duration_s:g} s; "
                    f"pushes must lie inside [0, duration_s]"
                )

    def to_dict(self) -> dict:
        return dataclasses.asdict(self)


def _check_multiple(field_name: str, value: float, step: float) -> int:
    ratio = value / step
    n = int(round(ratio))
    if n < 1 or abs(ratio - n) > 1e-6:
        raise ValueError(f"{field_name} must be a positive multiple of the physics step {step:g} s, got {value!r}")
    return n


def _check_on_grid(field_name: str, value: float, step: float) -> None:
    ratio = value / step
    if abs(ratio - round(ratio)) > 1e-6:
        raise ValueError(f"{field_name} must be a multiple of the physics step {step:g} s, got {value!r}")


@functools.cache
def git_commit() -> str:
    """The repository's current commit (``unknown`` outside a git checkout)."""
    try:
        out = subprocess.run(["git", "-C", str(REPO_ROOT), "rev-parse", "--short", "HEAD"],
                             capture_output=True, text=True, timeout=5)
        return out.stdout.strip() or "unknown"
    except (OSError, subprocess.SubprocessError):
        return "unknown"


def _columns() -> list[str]:
    joints = [j.removesuffix("_joint") for j in go1.JOINT_NAMES]
    return (
        ["t", "x", "y", "z", "vx", "vy", "vz", "roll", "pitch", "yaw", "trunk_height"]
        + [f"q_{j}" for j in joints] + [f"dq_{j}" for j in joints] + [f"tau_{j}" for j in joints]
        + ["push_fx", "push_fy", "push_fz"]
        + [f"contact_{leg}" for leg in go1.LEGS]
        + ["nonfoot_contact", "failed"]
        + [f"qpos_{i}" for i in range(19)]
    )


COLUMNS = _columns()


@dataclass
class Trajectory:
    """The result of one trial: a tidy frame (one row per log tick) and its metadata.

    Columns: ``t`` (s); ``x, y, z`` CoM position (m); ``vx, vy, vz`` CoM velocity
    (m/s, world frame); ``roll, pitch, yaw`` of the trunk (rad); ``trunk_height``
    (m above the ground under the trunk); ``q_*``, ``dq_*``, ``tau_*`` per joint
    (rad, rad/s, N·m); ``push_f*`` the applied push (N); ``contact_<leg>`` foot
    contacts; ``nonfoot_contact`` (a non-foot geom touches the ground now);
    ``failed`` (the trial has failed at or before this row); ``qpos_*`` the full
    state, for replay and video.
    """

    frame: pd.DataFrame
    meta: dict[str, Any]

    @property
    def failed(self) -> bool:
        return bool(self.meta["failed"])

    @property
    def failure_time_s(self) -> float | None:
        return self.meta["failure_time_s"]

    @property
    def failure_reason(self) -> str | None:
        return self.meta["failure_reason"]


def _euler(xmat: np.ndarray) -> tuple[float, float, float]:
    r = xmat.reshape(3, 3)
    roll = np.arctan2(r[2, 1], r[2, 2])
    pitch = -np.arcsin(np.clip(r[2, 0], -1.0, 1.0))
    yaw = np.arctan2(r[1, 0], r[0, 0])
    return float(roll), float(pitch), float(yaw)


class _Logger:
    def __init__(self, n_rows: int):
        self.buf = np.full((n_rows, len(COLUMNS)), np.nan)
        self.n = 0

    def log(self, model, data, layout, push_force, nonfoot: bool, failed: bool):
        s = data.sensordata
        com = s[layout.sensor("com_pos")]
        vel = s[layout.sensor("com_vel")]
        trunk = layout.trunk_body
        tz = data.xpos[trunk]
        row = np.concatenate([
            [data.time], com, vel, _euler(data.xmat[trunk]),
            [tz[2] - go1.terrain_height(model, tz[0], tz[1])],
            data.qpos[layout.joint_qpos], data.qvel[layout.joint_dof], data.actuator_force,
            push_force, go1.foot_contacts(layout, data).astype(float), [float(nonfoot), float(failed)],
            data.qpos[:19],
        ])
        if self.n < len(self.buf):
            self.buf[self.n] = row
            self.n += 1

    def frame(self) -> pd.DataFrame:
        df = pd.DataFrame(self.buf[: self.n], columns=COLUMNS)
        for col in [f"contact_{leg}" for leg in go1.LEGS] + ["nonfoot_contact", "failed"]:
            df[col] = df[col].astype(bool)
        return df


_DIVERGENCE_WARNINGS = {
    mujoco.mjtWarning.mjWARN_BADQPOS: "bad qpos (NaN/Inf or huge value)",
    mujoco.mjtWarning.mjWARN_BADQVEL: "bad qvel (NaN/Inf or huge value)",
    mujoco.mjtWarning.mjWARN_BADQACC: "bad qacc (NaN/Inf or huge value); the simulation is unstable",
}


def _divergence(data: mujoco.MjData) -> str | None:
    """Why the simulation has diverged, or None. MuJoCo resets the state when it warns, so check both."""
    for warning, what in _DIVERGENCE_WARNINGS.items():
        if data.warning[warning].number > 0:
            return what
    if not (np.isfinite(data.qpos).all() and np.isfinite(data.qvel).all()):
        return "NaN/Inf in qpos or qvel"
    return None


def _check_action(action, nu: int) -> tuple[np.ndarray | None, str | None]:
    """The action as a float array, or None and what is wrong with it (a trial never raises on it)."""
    try:
        ctrl = np.asarray(action, dtype=float)
    except (TypeError, ValueError):
        return None, f"not an array of numbers: {action!r}"
    if ctrl.shape != (nu,):
        return None, f"shape {ctrl.shape}, expected ({nu},)"
    if not np.isfinite(ctrl).all():
        return None, f"non-finite values at indices {np.flatnonzero(~np.isfinite(ctrl)).tolist()}"
    return ctrl, None


class ClosedLoop:
    """One trial, stepped from event to event: the loop that :func:`run` drives and the live viewer shows.

    Building it makes the scene, resets the robot and the controller; each :meth:`step` advances
    the physics to the next event (control, log, push start or end) and :meth:`trajectory` gives
    the record. :meth:`add_push` adds a push during the trial (a push by hand in the viewer);
    ``run()`` never calls it, so its results are those of the scenario alone.

    Args:
        controller: an object following :class:`go1study.controllers.Controller`.
        scenario: the :class:`Scenario` to run.
    """

    def __init__(self, controller, scenario: Scenario):
        from go1study.controllers import Controller

        if not isinstance(scenario, Scenario):
            raise TypeError(f"scenario must be a Scenario, got {scenario!r}")
        if not isinstance(controller, Controller):
            raise TypeError(f"controller must have control_dt_s, reset() and act(); got {controller!r}")
        self.controller, self.scenario = controller, scenario
        self.dt = dt = scenario.model.timestep_s
        self._ctrl_every = _check_multiple("controller.control_dt_s", controller.control_dt_s, dt)
        self._log_every = _check_multiple("Scenario.log_dt_s", scenario.log_dt_s, dt)
        self.n_steps = int(round(scenario.duration_s / dt))

        self.model = model = go1.make_model(scenario.scene, scenario.model)
        self.data = data = mujoco.MjData(model)
        self.layout = layout = go1.Layout(model)
        go1.reset_to_home(model, data)
        if scenario.init_joint_noise_rad > 0:
            rng = np.random.default_rng(scenario.seed)
            data.qpos[layout.joint_qpos] += rng.uniform(-1, 1, len(layout.joint_qpos)) * scenario.init_joint_noise_rad
            mujoco.mj_forward(model, data)
        data.ctrl[:] = go1.HOME_JOINTS

        self._windows: list[tuple[int, int, np.ndarray]] = []
        self._boundaries: list[int] = []
        for p in scenario.pushes:
            self._add_window(p)
        self.added_pushes: list[Push] = []
        """Pushes added with :meth:`add_push`, in order."""
        self._logger = _Logger(self.n_steps // self._log_every + 2)
        self.failed, self.failure_time_s, self.failure_reason = False, None, None
        self.push_force_n = np.zeros(3)
        """The push on the trunk over the last step (N, world frame)."""
        self.done = False
        self.k = 0
        """Physics steps taken."""
        self._wall0 = time.perf_counter()
        controller.reset(model=model, data=data, scenario=scenario)

    @property
    def time_s(self) -> float:
        """Simulated time reached (s)."""
        return self.k * self.dt

    def _add_window(self, push: Push) -> None:
        s, e = int(round(push.start_s / self.dt)), int(round(push.end_s / self.dt))
        self._windows.append((s, e, np.array(push.force_n)))
        self._boundaries = sorted(set(self._boundaries) | {s, e})

    def push_force(self, k: int) -> np.ndarray:
        """The total push on the trunk during physics step ``k`` (N, world frame)."""
        f = np.zeros(3)
        for s, e, force in self._windows:
            if s <= k < e:
                f += force
        return f

    def add_push(self, push: Push) -> None:
        """Apply ``push`` as well as the scenario's (a push by hand).

        Raises:
            ValueError: when it starts before the present or ends after the trial, or lies off the physics step.
        """
        if not isinstance(push, Push):
            raise TypeError(f"push must be a Push, got {push!r}")
        _check_on_grid("push.start_s", push.start_s, self.dt)
        _check_on_grid("push.duration_s", push.duration_s, self.dt)
        if push.start_s < self.time_s - 1e-9:
            raise ValueError(f"push.start_s={push.start_s:g} s is in the past; the trial is at {self.time_s:g} s")
        if push.end_s > self.scenario.duration_s + 1e-9:
            raise ValueError(f"push ends at {push.end_s:g} s, after the trial's duration_s="
                             f"{self.scenario.duration_s:g} s")
        self._add_window(push)
        self.added_pushes.append(push)

    def step(self) -> float:
        """Advance to the next event; returns the simulated time advanced (s), 0 once :attr:`done`."""
        if self.done:
            return 0.0
        model, data, layout, scenario = self.model, self.data, self.layout, self.scenario
        k, n_steps = self.k, self.n_steps
        # mj_step leaves contacts and sensors at the state *before* its last substep; mj_step1
        # brings them up to date for the current state, and mj_step2 then finishes the same
        # step, so logging, failure checks and the controller see the present at no extra cost.
        mujoco.mj_step1(model, data)
        touching = go1.non_foot_ground_contact(layout, data)
        nonfoot = touching is not None
        if nonfoot and not self.failed:
            self.failed, self.failure_time_s = True, data.time
            self.failure_reason = f"non-foot ground contact: {touching}"
        force = self.push_force(k) if k < n_steps else np.zeros(3)
        self.push_force_n = force
        if k >= n_steps or (self.failed and scenario.stop_on_failure):
            mujoco.mj_fwdActuation(model, data)
            self._logger.log(model, data, layout, force, nonfoot, self.failed)
            self.done = True
            return 0.0
        if k % self._ctrl_every == 0:
            ctrl, problem = _check_action(self.controller.act(model=model, data=data), model.nu)
            if problem:
                self.failed, self.failure_time_s = True, data.time
                self.failure_reason = f"controller returned an invalid action: {problem}"
                self.done = True
                return 0.0
            data.ctrl[:] = ctrl
        data.xfrc_applied[layout.trunk_body, :3] = force
        if k % self._log_every == 0:
            mujoco.mj_fwdActuation(model, data)  # torques of the new targets, as applied from now on
            self._logger.log(model, data, layout, force, nonfoot, self.failed)
        nxt = min((k // self._ctrl_every + 1) * self._ctrl_every, (k // self._log_every + 1) * self._log_every,
                  n_steps)
        nxt = min([nxt] + [b for b in self._boundaries if b > k])
        mujoco.mj_step2(model, data)
        if nxt - k > 1:
            mujoco.mj_step(model, data, nstep=nxt - k - 1)
        self.k = nxt
        problem = _divergence(data)
        if problem:
            # MuJoCo resets the state after a bad position, velocity or acceleration: the trial ends.
            if not self.failed:
                self.failure_time_s = nxt * self.dt
            self.failed, self.failure_reason = True, f"diverged: {problem}"
            self.done = True
        return (nxt - k) * self.dt

    def trajectory(self) -> Trajectory:
        """The record so far: the logged frame and the metadata :func:`run` documents."""
        wall = time.perf_counter() - self._wall0
        sim_time = self.k * self.dt
        describe = getattr(self.controller, "describe", None)
        meta = {
            "scenario": self.scenario.to_dict(),
            "controller": describe() if callable(describe) else {"controller": type(self.controller).__name__},
            "seed": self.scenario.seed,
            "package_version": go1study.__version__,
            "git_commit": git_commit(),
            "mujoco_version": mujoco.__version__,
            "model_mass_kg": go1.total_mass(self.model),
            "sim_time_s": sim_time,
            "wall_time_s": wall,
            "realtime_factor": sim_time / wall if wall > 0 else float("inf"),
            "failed": self.failed,
            "failure_time_s": self.failure_time_s,
            "failure_reason": self.failure_reason,
        }
        if self.added_pushes:
            meta["added_pushes"] = [dataclasses.asdict(p) for p in self.added_pushes]
        return Trajectory(frame=self._logger.frame(), meta=meta)


def run(controller, scenario: Scenario, *, progress: bool = False) -> Trajectory:
    """Run one closed-loop trial (a :class:`ClosedLoop` stepped to its end).

    Args:
        controller: an object following :class:`go1study.controllers.Controller`.
        scenario: the :class:`Scenario` to run.
        progress: show a tqdm bar over simulated time.

    Returns:
        The :class:`Trajectory`. ``meta`` holds the scenario, the controller's
        description, the seed, the package version, the git commit, wall and
        simulated time, the real-time factor, and the failure (if any).
    """
    loop = ClosedLoop(controller, scenario)
    bar = None
    if progress:
        from tqdm.auto import tqdm

        bar = tqdm(total=round(scenario.duration_s, 3), unit="sim s", desc=getattr(controller, "name", "run"))
    while not loop.done:
        advanced = loop.step()
        if bar is not None and advanced:
            bar.update(round(advanced, 6))
    if bar is not None:
        bar.close()
    return loop.trajectory()
