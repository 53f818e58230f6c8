"""Planning costs as data: each term is a residual, a norm and a weight.

The planner evaluates every term on a whole batch of rollouts at once: a
residual maps the rollout arrays (shape ``(N candidates, H steps, ...)``) to
``(N, H, dim)``, a norm turns that into ``(N, H)``, and the weighted sum over
terms and steps is the candidate's total cost. Change a weight with
``cost.with_weight("gait", 1.0)``; list the terms with ``cost.table()``.

Norms (``r`` the residual vector, ``p`` the norm parameter):

* ``quadratic``: ½ Σ r²
* ``smooth_abs``: Σ (√(r² + p²) − p), quadratic near 0 and linear far away
* ``l2``: √(Σ r² + p²) − p, the Euclidean length, smoothed at 0
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from go1study import gait
from go1study import model as go1
from go1study import terrain
from go1study._validate import check_choice, check_positive, check_real

NORMS = ("quadratic", "smooth_abs", "l2")
GRAVITY = 9.81


@dataclass
class RolloutBatch:
    """What residuals see: the planned rollouts as arrays.

    ``time`` (N, H) s; ``qpos`` (N, H, 19); ``qvel`` (N, H, 18); ``ctrl``
    (N, H, 12) joint targets; ``sensor(name)`` (N, H, dim) from the model's
    sensors; ``params`` the cost's :class:`CostParams`.

    A batch is a snapshot: quantities several residuals share (leg sensors, the mean foot, the
    gait phase) are computed once and kept, so build a new batch (``dataclasses.replace``)
    rather than editing its arrays in place.
    """

    time: np.ndarray
    qpos: np.ndarray
    qvel: np.ndarray
    ctrl: np.ndarray
    sensordata: np.ndarray
    layout: go1.Layout
    params: "CostParams"
    kp: float
    kv: float
    torque_limits: np.ndarray

    _cache: dict = field(default_factory=dict, init=False, repr=False, compare=False)

    def sensor(self, name: str) -> np.ndarray:
        return self.sensordata[..., self.layout.sensor(name)]

    def legs(self, prefix: str) -> np.ndarray:
        """(N, H, 4, dim): sensor ``<prefix>_<leg>`` of the four legs in order FL, FR, RL, RR.

        Computed once per batch; a view into ``sensordata`` when the four sensors are adjacent."""
        if prefix not in self._cache:
            slices = [self.layout.sensor(f"{prefix}_{leg}") for leg in go1.LEGS]
            dim = slices[0].stop - slices[0].start
            start = slices[0].start
            if all(sl.start == start + i * dim and sl.stop == sl.start + dim for i, sl in enumerate(slices)):
                block = self.sensordata[..., start:start + 4 * dim]
                self._cache[prefix] = block.reshape(block.shape[:-1] + (4, dim))
            else:
                self._cache[prefix] = np.stack([self.sensordata[..., sl] for sl in slices], axis=-2)
        return self._cache[prefix]

    def feet_pos(self) -> np.ndarray:
        """(N, H, 4, 3) foot centre positions."""
        return self.legs("foot_pos")

    # Shared by several residuals, computed once per batch. Sums over the four legs are written
    # out: numpy's reductions over a trailing axis of 4 on these strided views cost several times
    # more than three adds.
    def feet_mean(self) -> np.ndarray:
        """(N, H, 3) mean foot centre position."""
        if "feet_mean" not in self._cache:
            f = self.feet_pos()
            self._cache["feet_mean"] = (f[..., 0, :] + f[..., 1, :] + f[..., 2, :] + f[..., 3, :]) * 0.25
        return self._cache["feet_mean"]

    def ground_z(self) -> np.ndarray:
        """(N, H, 1) height of the lowest foot's bottom: the ground under the robot."""
        if "ground_z" not in self._cache:
            z = self.feet_pos()[..., 2]
            low = np.minimum(np.minimum(z[..., 0], z[..., 1]), np.minimum(z[..., 2], z[..., 3]))
            self._cache["ground_z"] = low[..., None] - go1.FOOT_RADIUS_M
        return self._cache["ground_z"]

    def phase(self) -> np.ndarray:
        """Trot phase at each step: (1, H) when every candidate shares the clock (a replan), else (N, H)."""
        if "phase" not in self._cache:
            t = self.time
            if t.ndim == 2 and (t == t[:1]).all():
                t = t[:1]
            self._cache["phase"] = gait.phase_at(t, self.params.cadence_hz)
        return self._cache["phase"]


# --------------------------------------------------------------------------------------
# Residuals
# --------------------------------------------------------------------------------------
def _upright(b: RolloutBatch) -> np.ndarray:
    z = b.sensor("trunk_zaxis").copy()
    z[..., 2] -= 1.0
    return z


def _height(b: RolloutBatch) -> np.ndarray:
    feet_z = b.feet_mean()[..., 2]
    trunk_z = b.qpos[..., 2]
    return (trunk_z - feet_z - b.params.height_m)[..., None]


def _gait(b: RolloutBatch) -> np.ndarray:
    p = b.params
    ref = gait.trot_reference_heights(b.phase(), p.swing_height_m, p.duty_factor)
    return b.feet_pos()[..., 2] - (ref + go1.FOOT_RADIUS_M)


def _contact_schedule(b: RolloutBatch) -> np.ndarray:
    # Each foot's load, as a fraction of contact_force_n and capped at 1, minus the schedule's
    # stance flag: a stance foot that hovers or carries nothing costs as much as a swing foot
    # left on the ground. Foot heights alone cannot say this: a centimetre is almost free.
    p = b.params
    load = b.legs("foot_force")[..., 0]
    stance = gait.in_stance(b.phase(), p.duty_factor)
    return np.minimum(load / p.contact_force_n, 1.0) - stance


def _balance(b: RolloutBatch) -> np.ndarray:
    com = b.sensor("com_pos")
    vel = b.sensor("com_vel")
    feet = b.feet_mean()
    height = np.maximum(com[..., 2] - feet[..., 2], 0.05)
    capture = com[..., :2] + vel[..., :2] * np.sqrt(height / GRAVITY)[..., None]
    return capture - feet[..., :2]


def _effort(b: RolloutBatch) -> np.ndarray:
    q = b.qpos[..., 7:19]
    qd = b.qvel[..., 6:18]
    tau = np.clip(b.kp * (b.ctrl - q) - b.kv * qd, -b.torque_limits, b.torque_limits)
    return tau / b.torque_limits


def _posture(b: RolloutBatch) -> np.ndarray:
    return b.qpos[..., 7:19] - go1.HOME_JOINTS


def _velocity(b: RolloutBatch) -> np.ndarray:
    vel = b.sensor("com_vel")
    return np.stack([vel[..., 0] - b.params.goal_vx_mps, vel[..., 1]], axis=-1)


def _velocity_paper(b: RolloutBatch) -> np.ndarray:
    # The authors' residual: forward CoM velocity in the torso frame minus the goal,
    # and the mean forward foot velocity (world) minus the goal.
    local = b.sensor("trunk_vel_local")[..., 0]
    feet_vx = b.legs("foot_vel")[..., 0].mean(axis=-1)
    g = b.params.goal_vx_mps
    return np.stack([local - g, feet_vx - g], axis=-1)


def _heading(b: RolloutBatch) -> np.ndarray:
    x = b.sensor("trunk_xaxis")
    return np.stack([x[..., 0] - 1.0, x[..., 1]], axis=-1)


def _yaw_rate(b: RolloutBatch) -> np.ndarray:
    # The trunk's angular velocity about its own z-axis (the free joint's qvel is body-frame):
    # the walks that fell had swung their heading by tens of degrees in the second before.
    return b.qvel[..., 5:6]


def _lateral(b: RolloutBatch) -> np.ndarray:
    return b.sensor("com_pos")[..., 1:2] - b.params.lateral_target_m


def _foot_placement(b: RolloutBatch) -> np.ndarray:
    # Each foot's horizontal offset from the trunk in the trunk's heading frame, minus where it
    # stands at the home pose (under its hip): legs that trail behind or splay tip the trunk.
    feet = b.feet_pos()[..., :2]
    d = feet - b.qpos[..., None, :2]
    x = b.sensor("trunk_xaxis")[..., :2]
    norm = np.sqrt(x[..., 0] ** 2 + x[..., 1] ** 2) + 1e-9
    c, s = (x[..., 0] / norm)[..., None], (x[..., 1] / norm)[..., None]
    off = b.layout.hip_offsets_xy
    p = b.params
    ex = ey = 0.0
    if p.foot_placement_gain_s > 0:
        # Raibert's rule: step toward where the trunk is drifting, by the gain times the velocity
        # error (heading frame, capped), so that a pushed robot may catch itself with a wide step.
        v = b.sensor("com_vel")
        lim = p.foot_placement_max_shift_m
        ex = np.clip(p.foot_placement_gain_s * (c[..., 0] * v[..., 0] + s[..., 0] * v[..., 1] - p.goal_vx_mps),
                     -lim, lim)[..., None]
        ey = np.clip(p.foot_placement_gain_s * (-s[..., 0] * v[..., 0] + c[..., 0] * v[..., 1]), -lim, lim)[..., None]
    r = np.concatenate([c * d[..., 0] + s * d[..., 1] - off[:, 0] - ex,
                        -s * d[..., 0] + c * d[..., 1] - off[:, 1] - ey], axis=-1)
    # Free within the tolerance, which a trot's stride needs (about ±6 cm at 0.5 m/s).
    tol = p.foot_placement_tol_m
    return np.sign(r) * np.maximum(np.abs(r) - tol, 0.0) if tol > 0 else r


def _stance_width(b: RolloutBatch) -> np.ndarray:
    # How far the left and right feet of the front pair and of the hind pair stand closer than
    # stance_width_m, across the heading: the feet-only planning model lets legs cross under the
    # trunk, and in the simulation the feet then strike each other.
    feet = b.feet_pos()[..., :2]
    x = b.sensor("trunk_xaxis")[..., :2]
    norm = np.sqrt(x[..., 0] ** 2 + x[..., 1] ** 2) + 1e-9
    c, s = (x[..., 0] / norm)[..., None], (x[..., 1] / norm)[..., None]
    lateral = -s * feet[..., 0] + c * feet[..., 1]
    width = lateral[..., [0, 2]] - lateral[..., [1, 3]]  # FL − FR, RL − RR
    return np.maximum(b.params.stance_width_m - width, 0.0)


def _knee_clearance(b: RolloutBatch) -> np.ndarray:
    # Zero while every knee is at least knee_clearance_m above the lowest foot, growing as it
    # drops below: knee and shank strikes are the usual way a sampled plan falls.
    knees = b.legs("knee_pos")[..., 2]
    return np.maximum(b.params.knee_clearance_m - (knees - b.ground_z()), 0.0)


def _shin_clearance(b: RolloutBatch) -> np.ndarray:
    # The same for a point on each lower shank: a shank on the ground is a failure too.
    shins = b.legs("shin_pos")[..., 2]
    return np.maximum(b.params.shin_clearance_m - (shins - b.ground_z()), 0.0)


def calf_bottom_heights(b: RolloutBatch) -> np.ndarray:
    """(N, H, 4) height of the bottom of each lower calf capsule above the terrain under it (m).

    The capsule's far end is a fixed combination of the knee, shin and foot sensors
    (:attr:`go1study.model.Layout.calf_tip_weights`), so no extra sensor is needed."""
    a, c = b.layout.calf_tip_weights
    knees = b.legs("knee_pos")
    tip = knees + a * (b.legs("shin_pos") - knees) + c * (b.feet_pos() - knees)
    ground = terrain.ground_heights(b.layout.model, tip[..., 0], tip[..., 1])
    return tip[..., 2] - b.layout.calf_radius_m - ground


def _calf_clearance(b: RolloutBatch) -> np.ndarray:
    # Measured from the real terrain, not from the lowest foot: a foot sinks centimetres into the
    # ground in a fast strike at the 0.01 s step, and the capsule ends 4 cm above the foot centre,
    # so a sunken foot under a leg stretched far from vertical lays the calf on the ground: the
    # fall the feet-only planning model cannot see.
    return np.maximum(b.params.calf_clearance_m - calf_bottom_heights(b), 0.0)


def _control(b: RolloutBatch) -> np.ndarray:
    return b.ctrl - go1.HOME_JOINTS


#: Residual name -> (function, description).
RESIDUALS = {
    "upright": (_upright, "trunk z-axis minus world z (3)"),
    "height": (_height, "trunk height above the mean foot height minus height_m (1, m)"),
    "gait": (_gait, "foot clearance minus the trot schedule's reference height (4, m)"),
    "contact_schedule": (_contact_schedule, "each foot's load over contact_force_n (capped at 1) minus the "
                                            "trot schedule's stance flag (4)"),
    "balance": (_balance, "capture point minus mean foot position, horizontal (2, m)"),
    "effort": (_effort, "servo torque over its limit, from kp·(target − q) − kv·q̇ (12)"),
    "posture": (_posture, "joint angles minus home (12, rad)"),
    "velocity": (_velocity, "world CoM velocity minus (goal, 0) (2, m/s)"),
    "velocity_paper": (_velocity_paper, "torso-frame forward CoM velocity and mean foot forward velocity "
                                        "minus the goal (2, m/s): the authors' term"),
    "heading": (_heading, "trunk x-axis minus world x, horizontal (2)"),
    "yaw_rate": (_yaw_rate, "trunk angular velocity about its z-axis (1, rad/s)"),
    "lateral": (_lateral, "CoM y minus lateral_target_m (1, m)"),
    "foot_placement": (_foot_placement, "each foot's horizontal offset from the trunk, heading frame, minus its "
                                        "home offset under the hip, beyond foot_placement_tol_m (8, m)"),
    "stance_width": (_stance_width, "how far the front and the hind feet stand closer than stance_width_m "
                                    "across the heading (2, m)"),
    "knee_clearance": (_knee_clearance, "how far each knee is below knee_clearance_m above the ground (4, m)"),
    "shin_clearance": (_shin_clearance, "how far each lower shank is below shin_clearance_m above the ground (4, m)"),
    "calf_clearance": (_calf_clearance, "how far each lower calf capsule's bottom is below calf_clearance_m "
                                        "above the terrain under it (4, m)"),
    "control": (_control, "joint targets minus home (12, rad)"),
}


def apply_norm(r: np.ndarray, norm: str, p: float) -> np.ndarray:
    """Apply ``norm`` with parameter ``p`` over the last axis of ``r``."""
    if norm == "quadratic":
        return 0.5 * np.sum(r * r, axis=-1)
    if norm == "smooth_abs":
        return np.sum(np.sqrt(r * r + p * p) - p, axis=-1)
    if norm == "l2":
        return np.sqrt(np.sum(r * r, axis=-1) + p * p) - p
    raise ValueError(f"norm must be one of {list(NORMS)}, got {norm!r}")


def summed_norm(r: np.ndarray, norm: str, p: float) -> np.ndarray:
    """``apply_norm(r, norm, p).sum(axis=1)`` for ``r`` of shape (N, H, dim): each candidate's norm
    summed over its steps. The element-wise norms sum over steps and dimensions in one
    contiguous reduction, which is several times faster than reducing a small last axis first."""
    n = r.shape[0]
    if norm == "quadratic":
        return 0.5 * (r * r).reshape(n, -1).sum(axis=1)
    if norm == "smooth_abs":
        return (np.sqrt(r * r + p * p) - p).reshape(n, -1).sum(axis=1)
    return apply_norm(r, norm, p).sum(axis=1)


@dataclass(frozen=True)
class CostTerm:
    """One weighted term of the planning cost."""

    residual: str
    """A key of :data:`RESIDUALS`."""
    weight: float
    """Multiplies the term's norm, summed over the horizon, in the candidate's total cost."""
    norm: str = "quadratic"
    """One of ``quadratic``, ``smooth_abs``, ``l2``."""
    norm_param: float = 0.1
    """Smoothing parameter ``p`` of ``smooth_abs`` and ``l2``."""

    def __post_init__(self):
        check_choice("CostTerm.residual", self.residual, RESIDUALS)
        check_real("CostTerm.weight", self.weight, min_value=0.0)
        check_choice("CostTerm.norm", self.norm, NORMS)
        check_positive("CostTerm.norm_param", self.norm_param)


@dataclass(frozen=True)
class CostParams:
    """Targets shared by the residuals."""

    goal_vx_mps: float = 0.5
    """Forward velocity goal (m/s); the MPC controller sets it from the scenario."""
    height_m: float = 0.25
    """Trunk height above the mean foot centre height (m); home is about 0.25."""
    cadence_hz: float = 2.0
    """Trot frequency of the gait schedule (Hz)."""
    swing_height_m: float = 0.03
    """Peak foot clearance of the schedule (m)."""
    duty_factor: float = 0.5
    """Share of the trot's cycle each foot stands in the schedule (0.5: the two diagonals swap at
    once; above it all four feet stand between the swings)."""
    lateral_target_m: float = 0.0
    """Lateral position the ``lateral`` residual holds (m)."""
    contact_force_n: float = 40.0
    """Normal force (N) at which ``contact_schedule`` counts a foot as fully loaded (the Go1 weighs
    about 125 N, so about 60 N per stance foot of a trot)."""
    knee_clearance_m: float = 0.08
    """Knee height above the ground below which ``knee_clearance`` costs (m)."""
    foot_placement_tol_m: float = 0.06
    """How far a foot may stand from its home offset under the hip before ``foot_placement`` costs (m)."""
    foot_placement_gain_s: float = 0.0
    """Shifts ``foot_placement``'s home offsets by this gain times the trunk's velocity error in the
    heading frame (s; 0: the offsets under the hips): Raibert's foot-placement rule."""
    foot_placement_max_shift_m: float = 0.15
    """Largest shift of ``foot_placement``'s home offsets by ``foot_placement_gain_s`` (m)."""
    shin_clearance_m: float = 0.04
    """Lower-shank height above the ground below which ``shin_clearance`` costs (m)."""
    calf_clearance_m: float = 0.03
    """Height of a lower calf capsule's bottom above the terrain below which ``calf_clearance``
    costs (m); standing at home, after the feet have settled, it is about 0.04 m."""
    stance_width_m: float = 0.18
    """Lateral distance between the left and right feet of a pair below which ``stance_width`` costs
    (m); they stand 0.25 m apart at home and touch at about 0.04 m."""

    def __post_init__(self):
        check_real("CostParams.duty_factor", self.duty_factor, min_value=0.5, max_value=0.9)
        check_real("CostParams.foot_placement_tol_m", self.foot_placement_tol_m, min_value=0.0)
        check_real("CostParams.foot_placement_gain_s", self.foot_placement_gain_s, min_value=0.0)
        check_positive("CostParams.foot_placement_max_shift_m", self.foot_placement_max_shift_m)
        check_real("CostParams.stance_width_m", self.stance_width_m, min_value=0.0)
        check_real("CostParams.calf_clearance_m", self.calf_clearance_m, min_value=0.0)


@dataclass(frozen=True)
class Cost:
    """A planning cost: weighted terms plus the targets they share."""

    terms: tuple[CostTerm, ...]
    """The weighted terms, one per residual."""
    params: CostParams = field(default_factory=CostParams)
    """Targets the residuals share (the velocity goal, the trunk height, ...)."""
    name: str = "custom"
    """A label for tables and plots (``walking``, ``paper_task``, ...)."""

    def __post_init__(self):
        if not self.terms or not all(isinstance(t, CostTerm) for t in self.terms):
            raise TypeError(f"Cost.terms must be a non-empty tuple of CostTerm, got {self.terms!r}")
        names = [t.residual for t in self.terms]
        if len(set(names)) != len(names):
            raise ValueError(f"Cost.terms has a residual twice: {names}")

    def with_weight(self, residual: str, weight: float) -> "Cost":
        """A copy with one term's weight changed (adds the term with a quadratic norm if absent)."""
        check_choice("residual", residual, RESIDUALS)
        terms = list(self.terms)
        for i, t in enumerate(terms):
            if t.residual == residual:
                terms[i] = dataclasses.replace(t, weight=weight)
                break
        else:
            terms.append(CostTerm(residual, weight))
        return dataclasses.replace(self, terms=tuple(terms))

    def with_params(self, **kwargs) -> "Cost":
        return dataclasses.replace(self, params=dataclasses.replace(self.params, **kwargs))

    def evaluate(self, batch: RolloutBatch) -> np.ndarray:
        """Total cost of each candidate, shape (N,): Σ over steps and terms of weight × norm."""
        total = np.zeros(batch.time.shape[0])
        for t in self.terms:
            if t.weight == 0:
                continue
            r = RESIDUALS[t.residual][0](batch)
            total += t.weight * summed_norm(r, t.norm, t.norm_param)
        return total

    def breakdown(self, batch: RolloutBatch) -> pd.DataFrame:
        """Per-term cost of each candidate (a tidy frame: candidate, term, cost)."""
        rows = []
        for t in self.terms:
            r = RESIDUALS[t.residual][0](batch)
            c = t.weight * summed_norm(r, t.norm, t.norm_param)
            rows += [{"candidate": i, "term": t.residual, "cost": float(v)} for i, v in enumerate(c)]
        return pd.DataFrame(rows)

    def table(self) -> pd.DataFrame:
        """The terms as a table, for notebooks."""
        return pd.DataFrame([{"term": t.residual, "weight": t.weight, "norm": t.norm,
                              "norm_param": t.norm_param, "residual": RESIDUALS[t.residual][1]}
                             for t in self.terms])


def paper_task() -> Cost:
    """The authors' public MJPC Go1 task: upright (3), velocity (1), heading (1), control (0.2)."""
    return Cost(name="paper_task", terms=(
        CostTerm("upright", 3.0, "quadratic"),
        CostTerm("velocity_paper", 1.0, "smooth_abs", 0.1),
        CostTerm("heading", 1.0, "quadratic"),
        CostTerm("control", 0.2, "quadratic"),
    ))


def walking() -> Cost:
    """A walking cost in the spirit of MJPC's quadruped task, with a 2 Hz trot schedule.

    ``contact_schedule`` is left out: it brings the feet closer to the schedule but costs walks
    with plain predictive sampling (``data/ablations/costs.csv``).
    """
    return Cost(name="walking", terms=(
        CostTerm("upright", 3.0, "quadratic"),
        CostTerm("height", 300.0, "quadratic"),
        CostTerm("gait", 150.0, "quadratic"),
        CostTerm("balance", 0.5, "quadratic"),
        CostTerm("effort", 0.03, "quadratic"),
        CostTerm("posture", 0.05, "quadratic"),
        CostTerm("velocity", 1.0, "smooth_abs", 0.1),
        CostTerm("heading", 1.0, "quadratic"),
        CostTerm("knee_clearance", 1000.0, "quadratic"),
        CostTerm("shin_clearance", 1000.0, "quadratic"),
    ))


COSTS = {"paper_task": paper_task, "walking": walking}
