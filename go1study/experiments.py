"""The paper's experiments as thin compositions: a controller, a scenario, the runner, the metrics.

Notebooks 04 to 11 are built from this module:

* **controllers**: :class:`ControllerSpec` (serializable, so trials can be
  cached by it), :func:`ppo`, :func:`mpc`, and :func:`study_planner` (the tuned
  planner, or a small one in fast mode);
* **scenarios**: :func:`walk_scenario`, :func:`push_scenario` (a push at a
  seed-dependent time, the same for every controller);
* **trials**: :func:`run_cached` and :func:`sweep`. Every trial is cached on
  disk by a hash of (controller spec, scenario, the source of the code that
  simulates it, MuJoCo's version): a rerun skips what is done, an interrupted
  sweep resumes where it stopped, and each result is written atomically. A
  trial folder holds ``trajectory.csv.gz`` (the runner's tidy frame) and
  ``meta.json`` (config, seed, versions, failure), written last;
* **summaries**, one dict of numbers per trial: :func:`walk_summary`,
  :func:`push_summary`, :func:`cot_summary`, :func:`recovery_summary`,
  :func:`joint_usage`; searches: :func:`max_push_force`, :func:`first_failing_push`;
* **results tables**: :func:`results_path`, :func:`write_results`,
  :func:`read_results`. Full runs write ``data/results/<name>.csv`` (committed);
  fast runs write under the fast cache, so they never overwrite shipped results;
* **the paper's claims**: :data:`PAPER`, :data:`CLAIMS` and :func:`claims_table`
  (notebook 11's final table).
"""

from __future__ import annotations

import dataclasses
import functools
import hashlib
import json
import math
import os
import re
import tempfile
import time
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np
import pandas as pd

import go1study
from go1study import fastmode, metrics
from go1study import model as go1
from go1study import planner as plannerlib
from go1study._validate import check_choice, check_int, check_positive, check_real
from go1study.io import atomic_write_csv, atomic_write_text, config_hash, config_to_dict
from go1study.paths import POLICY_DIR, RESULTS_DIR, cache_dir
from go1study.runner import PUSH_DIRECTIONS, Push, Scenario, Trajectory, git_commit, push_along, run

CONTROLLER_KINDS = ("ppo", "mpc", "stand")


# --------------------------------------------------------------------------------------
# Controllers
# --------------------------------------------------------------------------------------
@dataclass(frozen=True)
class ControllerSpec:
    """A serializable description of a controller, so trials can be cached by it."""

    kind: str
    """``ppo``, ``mpc`` or ``stand``."""
    planner: plannerlib.PlannerConfig | None = None
    """MPC: the planner settings (default :func:`go1study.planner.tuned`)."""
    policy_dir: str | None = None
    """PPO: a policy folder (default: the shipped ``data/policies/ppo_tuned``)."""
    label: str = ""
    """Name in tables and plots (default: the kind)."""
    deterministic: bool | None = None
    """PPO: mean actions (True), seeded samples of the policy's Gaussian (False), or the policy
    folder's ``evaluation.json`` choice (None)."""

    def __post_init__(self):
        check_choice("ControllerSpec.kind", self.kind, CONTROLLER_KINDS)
        if self.deterministic is not None and not isinstance(self.deterministic, bool):
            raise TypeError(f"ControllerSpec.deterministic must be a bool or None, got {self.deterministic!r}")
        if self.kind == "mpc" and self.planner is None:
            object.__setattr__(self, "planner", plannerlib.tuned())
        if self.planner is not None and not isinstance(self.planner, plannerlib.PlannerConfig):
            raise TypeError(f"ControllerSpec.planner must be a go1study.planner.PlannerConfig, got {self.planner!r}")
        if not self.label:
            object.__setattr__(self, "label", self.kind)

    @property
    def resolved_policy_dir(self) -> Path:
        return Path(self.policy_dir) if self.policy_dir else POLICY_DIR / "ppo_tuned"

    def cache_key(self) -> dict:
        """What decides this controller's behaviour (the label does not)."""
        d = {"kind": self.kind}
        if self.kind == "mpc":
            # Threads change the speed, never the result: keep them out of the key.
            d["planner"] = config_to_dict(dataclasses.replace(self.planner, nthread=None))
        if self.kind == "ppo":
            d["policy"] = _policy_fingerprint(self.resolved_policy_dir)
            if self.deterministic is not None:  # None keeps the keys of trials cached before the field
                d["deterministic"] = self.deterministic
        return d


def _policy_fingerprint(policy_dir: Path) -> str:
    """A hash of the policy's files (weights, normalization, config); the path when none exist."""
    files = [policy_dir / name for name in ("model.zip", "vecnormalize.pkl", "config.json", "evaluation.json")]
    if not files[0].is_file():
        return str(policy_dir)
    h = hashlib.sha256()
    for f in files:
        if f.is_file():
            h.update(f.name.encode())
            h.update(f.read_bytes())
    return h.hexdigest()[:16]


def mpc(planner: plannerlib.PlannerConfig | None = None, label: str = "MPC") -> ControllerSpec:
    """The predictive-sampling controller (default planner: :func:`go1study.planner.tuned`)."""
    return ControllerSpec("mpc", planner=planner, label=label)


def ppo(policy_dir: str | Path | None = None, label: str = "RL", *, deterministic: bool | None = None) -> ControllerSpec:
    """The PPO policy (default: the shipped ``data/policies/ppo_tuned``, in its folder's action mode)."""
    return ControllerSpec("ppo", policy_dir=None if policy_dir is None else str(policy_dir), label=label,
                          deterministic=deterministic)


def stand(label: str = "stand") -> ControllerSpec:
    """The standing controller (holds the home pose): a baseline for tests."""
    return ControllerSpec("stand", label=label)


#: Fast mode's planner: the tuned one with fewer candidates and a shorter horizon (about 1x real time
#: on 2 cores instead of about 0.3x). It walks worse: fast-mode numbers check the pipeline, not the paper.
FAST_PLANNER_OVERRIDES = {"n_samples": 8, "horizon_s": 0.2}


def fast_planner() -> plannerlib.PlannerConfig:
    """:func:`go1study.planner.tuned` with :data:`FAST_PLANNER_OVERRIDES`."""
    return dataclasses.replace(plannerlib.tuned(), **FAST_PLANNER_OVERRIDES)


def study_planner() -> plannerlib.PlannerConfig:
    """The planner the study notebooks use: ``tuned()``, or :func:`fast_planner` in fast mode."""
    return fastmode.pick(plannerlib.tuned(), fast_planner())


def study_controllers() -> list[ControllerSpec]:
    """Both controllers of the comparison: ``[ppo(), mpc(study_planner())]``."""
    return [ppo(), mpc(study_planner())]


_CONTROLLERS: dict = {}


def make_controller(spec: ControllerSpec):
    """Build (or reuse) the controller object for ``spec``; MPC planners and PPO models are reused."""
    key = json.dumps(spec.cache_key(), sort_keys=True, default=str) + str(spec.planner.nthread if spec.planner else "")
    if key not in _CONTROLLERS:
        if spec.kind == "ppo":
            from go1study.rl import PPOController

            _CONTROLLERS[key] = PPOController(spec.policy_dir, deterministic=spec.deterministic)
        elif spec.kind == "mpc":
            _CONTROLLERS[key] = plannerlib.MPCController(spec.planner)
        else:
            from go1study.controllers import StandController

            _CONTROLLERS[key] = StandController()
    return _CONTROLLERS[key]


# --------------------------------------------------------------------------------------
# Cached trials
# --------------------------------------------------------------------------------------
#: The modules whose source decides a trial's outcome, per controller kind: a change to any of them
#: makes the cached trials of that kind stale (they are rerun, never silently reused).
TRIAL_CODE = {
    "common": ("runner.py", "model.py", "controllers.py"),
    "mpc": ("planner.py", "costs.py", "gait.py"),
    "ppo": ("rl.py", "env.py", "gait.py"),
    "stand": (),
}


@functools.cache
def _source_hash(kind: str, mtimes: tuple) -> str:
    h = hashlib.sha256(mujoco.__version__.encode())
    for name in TRIAL_CODE["common"] + TRIAL_CODE[kind]:
        h.update(name.encode())
        h.update((Path(go1study.__file__).parent / name).read_bytes())
    return h.hexdigest()[:16]


def code_fingerprint(kind: str) -> str:
    """A hash of MuJoCo's version and the source of :data:`TRIAL_CODE` for controller ``kind``."""
    check_choice("kind", kind, CONTROLLER_KINDS)
    pkg = Path(go1study.__file__).parent
    mtimes = tuple(os.stat(pkg / n).st_mtime_ns for n in TRIAL_CODE["common"] + TRIAL_CODE[kind])
    return _source_hash(kind, mtimes)


def trial_key(spec: ControllerSpec, scenario: Scenario) -> str:
    """The cache key of one trial: a hash of the controller, the scenario and the code that runs them."""
    return config_hash({"controller": spec.cache_key(), "scenario": scenario.to_dict(),
                        "code": code_fingerprint(spec.kind)})


def trials_dir() -> Path:
    """Where cached trials live: ``<cache>/trials`` (separate for fast and full mode)."""
    return cache_dir() / "trials"


_BOOL_COLUMNS = ("nonfoot_contact", "failed")


def _read_trajectory(folder: Path, label: str) -> Trajectory:
    frame = pd.read_csv(folder / "trajectory.csv.gz")
    for col in [c for c in frame.columns if c.startswith("contact_")] + list(_BOOL_COLUMNS):
        frame[col] = frame[col].astype(bool)
    meta = json.loads((folder / "meta.json").read_text())
    meta["label"] = label
    return Trajectory(frame=frame, meta=meta)


def _atomic_write_gzip_csv(path: Path, frame: pd.DataFrame) -> None:
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    os.close(fd)
    try:
        frame.to_csv(tmp, index=False, compression="gzip")
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def run_cached(spec: ControllerSpec, scenario: Scenario, *, root: Path | None = None,
               progress: bool = False) -> Trajectory:
    """Run one trial, or load it from the cache when the same spec and scenario ran before.

    Args:
        spec: the controller.
        scenario: the trial.
        root: the cache folder (default :func:`trials_dir`).
        progress: a tqdm bar over simulated time while the trial runs.

    Returns:
        The :class:`~go1study.runner.Trajectory`; ``meta`` gains ``label`` (the spec's label),
        ``trial_key`` and ``cached`` (whether it came from the cache).
    """
    if not isinstance(spec, ControllerSpec):
        raise TypeError(f"spec must be a ControllerSpec (experiments.ppo() or experiments.mpc()), got {spec!r}")
    if not isinstance(scenario, Scenario):
        raise TypeError(f"scenario must be a go1study.runner.Scenario, got {scenario!r}")
    key = trial_key(spec, scenario)
    folder = Path(root or trials_dir()) / key
    if (folder / "trajectory.csv.gz").is_file() and (folder / "meta.json").is_file():
        traj = _read_trajectory(folder, spec.label)
        traj.meta["cached"] = True
        return traj
    traj = run(make_controller(spec), scenario, progress=progress)
    traj.meta.update(label=spec.label, trial_key=key, controller_spec=config_to_dict(spec))
    folder.mkdir(parents=True, exist_ok=True)
    _atomic_write_gzip_csv(folder / "trajectory.csv.gz", traj.frame)
    # meta.json is written last: its presence marks a finished trial.
    atomic_write_text(folder / "meta.json", json.dumps(traj.meta, indent=2, default=str))
    traj.meta["cached"] = False
    return traj


# --------------------------------------------------------------------------------------
# Scenarios
# --------------------------------------------------------------------------------------
def push_time(seed: int, *, earliest_s: float = 4.0, spread_s: float = 2.0) -> float:
    """The seed-dependent push start (s): random, but the same for every controller given the seed.

    Uniform in ``[earliest_s, earliest_s + spread_s]``, rounded to 0.01 s (the physics step).
    """
    check_int("seed", seed, min_value=0)
    check_real("earliest_s", earliest_s, min_value=0.0)
    check_real("spread_s", spread_s, min_value=0.0)
    rng = np.random.default_rng(10_000 + seed)
    # Rounded to the 0.01 s physics step so that push windows line up with steps.
    return float(np.round(earliest_s + spread_s * rng.random(), 2))


#: The study logs every physics step (s). With the runner's default 0.02 s, every log row of the PPO
#: policy falls on a control instant (its targets change every 0.02 s), where the torque has just
#: jumped toward the new target: power and torque statistics sampled there alone are far from their
#: averages over the hold (the positive power of a walk came out about 5x too small).
STUDY_LOG_DT_S = 0.01


def walk_scenario(seed: int, *, duration_s: float = 20.0, scene: go1.SceneConfig | str = "flat",
                  command_vx_mps: float = 0.5, pushes=(), log_dt_s: float = STUDY_LOG_DT_S) -> Scenario:
    """The standardized task: walk along +x at ``command_vx_mps`` for ``duration_s`` seconds.

    Logged every ``log_dt_s`` (default :data:`STUDY_LOG_DT_S`, every physics step).
    """
    return Scenario(scene=scene if isinstance(scene, go1.SceneConfig) else go1.scene(scene), duration_s=duration_s,
                    command_vx_mps=command_vx_mps, seed=seed, pushes=tuple(pushes), log_dt_s=log_dt_s)


def push_scenario(seed: int, direction: str, *, force_n: float = 150.0, duration_push_s: float = 0.2,
                  duration_s: float = 10.0, earliest_s: float = 4.0, spread_s: float = 2.0,
                  after_push_s: float = 2.5, scene: go1.SceneConfig | str = "flat",
                  log_dt_s: float = STUDY_LOG_DT_S) -> Scenario:
    """The paper's push trial: walk, then one push along ``direction`` at the seed's push time.

    Args:
        seed: the trial's seed; it also picks the push time (:func:`push_time`).
        direction: ``+x``, ``-x``, ``+y`` or ``-y`` (world frame).
        force_n: push magnitude (N); the paper's recovery tests use 150 N.
        duration_push_s: how long the push lasts (s); the paper uses 0.2 s.
        duration_s: the shortest trial length (s); the trial is lengthened to watch
            ``after_push_s`` seconds after the push ends.
        earliest_s, spread_s: the push starts uniformly in ``[earliest_s, earliest_s + spread_s]``.
        after_push_s: simulated time kept after the push ends (s).
        scene: the ground.
        log_dt_s: logging period (s), default :data:`STUDY_LOG_DT_S`.
    """
    check_choice("direction", direction, PUSH_DIRECTIONS)
    check_positive("after_push_s", after_push_s)
    start = push_time(seed, earliest_s=earliest_s, spread_s=spread_s)
    push = push_along(direction, force_n=force_n, start_s=start, duration_s=duration_push_s)
    # -0.0 + 0.0 is 0.0: a zero push is then the same trial (one cache entry) whatever its direction.
    push = dataclasses.replace(push, force_n=tuple(f + 0.0 for f in push.force_n))
    length = max(duration_s, round(start + duration_push_s + after_push_s, 6))
    return walk_scenario(seed, duration_s=length, scene=scene, pushes=(push,), log_dt_s=log_dt_s)


# --------------------------------------------------------------------------------------
# Per-trial summaries
# --------------------------------------------------------------------------------------
def trial_push(traj: Trajectory) -> Push:
    """The (first) push of a trial, rebuilt from its metadata."""
    pushes = traj.meta["scenario"]["pushes"]
    if not pushes:
        raise ValueError("the trial has no push; build it with experiments.push_scenario(...)")
    p = pushes[0]
    return Push(force_n=tuple(p["force_n"]), start_s=p["start_s"], duration_s=p["duration_s"])


def push_direction(force_n: Sequence[float]) -> str:
    """``+x``, ``-x``, ``+y`` or ``-y``: the direction of the largest horizontal force component."""
    fx, fy = float(force_n[0]), float(force_n[1])
    if fx == 0 and fy == 0:
        return "none"
    if abs(fx) >= abs(fy):
        return "+x" if fx > 0 else "-x"
    return "+y" if fy > 0 else "-y"


def walk_summary(traj: Trajectory, *, after_s: float = 2.0) -> dict:
    """Standardized-task numbers of a trial, over ``t >= after_s`` (the start-up is skipped).

    ``mean_vx_mps``, ``vy_variance`` (m²/s², the paper's metric), ``distance_m``,
    ``failure_time_s``, ``final_yaw_deg``, ``yaw_drift_deg`` (final minus
    initial heading, unwrapped), ``final_y_m`` (lateral drift), ``mean_trunk_height_m``,
    ``cot_paper`` (:func:`go1study.metrics.trajectory_cost_of_transport`) and
    ``rms_torque_<kind>_nm``. Empty when the trial is not longer than ``after_s``.
    """
    check_real("after_s", after_s, min_value=0.0)
    f = traj.frame
    if f["t"].iloc[-1] <= after_s:
        return {}
    out = metrics.summarize(f, after_s=after_s)
    yaw = np.unwrap(f["yaw"].to_numpy())
    out["yaw_drift_deg"] = float(np.degrees(yaw[-1] - yaw[0]))
    out["final_y_m"] = float(f["y"].iloc[-1] - f["y"].iloc[0])
    out.update({f"rms_torque_{k}_nm": v for k, v in metrics.rms_torque_by_joint_kind(f).items()})
    return out


#: The push-response settings every notebook uses (the arguments of ``metrics.push_response``).
PUSH_RESPONSE = {"band": 0.1, "smooth_s": 0.2, "window_s": 2.0, "baseline_s": 1.0}


def _doc_section(func, heading: str) -> str:
    """The bullet list under ``heading:`` in ``func``'s docstring, up to the next section."""
    import textwrap

    doc = func.__doc__ or ""
    m = re.search(rf"{heading}[^\n]*\n(.*?)(?:\n\s*(?:Returns|Args):|\Z)", doc, flags=re.S)
    if not m:
        raise RuntimeError(f"{func.__qualname__}'s docstring lost its '{heading}' section")
    return textwrap.dedent(m.group(1)).strip()


def push_definitions() -> str:
    """The overshoot and settling-time definitions, verbatim from ``metrics.push_response``'s docstring."""
    return _doc_section(metrics.push_response, "Definitions")


def recovery_definitions() -> str:
    """The fall and recovery definitions, verbatim from :func:`recovery_summary`'s docstring."""
    return _doc_section(recovery_summary, "Definitions")


def push_summary(traj: Trajectory, *, band_mps: float | None = None, window_s: float | None = None,
                 smooth_s: float | None = None, baseline_s: float | None = None) -> dict:
    """Push-response numbers of a trial with one push (definitions: :func:`push_definitions`).

    The reference of every velocity is its own mean over the ``baseline_s``
    before the push (not the command: a controller that walks a little slower
    than commanded is not "unsettled"). The window is cut to the data left
    after the push. Defaults come from :data:`PUSH_RESPONSE`.

    Returns:
        ``direction``, ``push_axis``, ``push_start_s``, ``force_n``;
        along the push axis: ``velocity_overshoot_mps``, ``settling_time_s``
        (``inf``: not settled in the window), ``position_deviation_m`` (peak
        deviation of the CoM position from its pre-push straight-line trend);
        forward: ``vx_overshoot_mps``, ``vx_settling_time_s``; ``vx_back_to_command_s``
        (settling time of vx into the band around the *command*, not the pre-push mean);
        ``failed_after_push`` (the paper's failure at or after the push start), ``recovered``
        (settled along the push axis and did not fail) and ``meets_push_bar`` (no failure
        in the trial, and vx back within the band of the command within the window: the
        push bar of the controller issues).
    """
    cfg = dict(PUSH_RESPONSE)
    for k, v in {"band": band_mps, "window_s": window_s, "smooth_s": smooth_s, "baseline_s": baseline_s}.items():
        if v is not None:
            cfg[k] = v
    f = traj.frame
    push = trial_push(traj)
    t = f["t"].to_numpy()
    left = float(t[-1]) - push.end_s
    if left <= 0:
        raise ValueError(f"the trial ends at {t[-1]:g} s, before the push ends at {push.end_s:g} s")
    window = min(cfg["window_s"], left)
    direction = push_direction(push.force_n)
    axis = direction[1]
    kw = dict(push_start_s=push.start_s, push_end_s=push.end_s, band=cfg["band"], window_s=window,
              smooth_s=cfg["smooth_s"], baseline_s=cfg["baseline_s"])
    along = metrics.push_response(t, f[f"v{axis}"], **kw)
    fwd = along if axis == "x" else metrics.push_response(t, f["vx"], **kw)
    failed_after = bool(traj.failed and traj.failure_time_s is not None and traj.failure_time_s >= push.start_s)
    # The issues' bar: forward velocity back within the band of the *command* inside the window.
    command = float(traj.meta["scenario"]["command_vx_mps"])
    to_command = metrics.push_response(t, f["vx"], reference=command, **kw)
    return {"direction": direction, "push_axis": axis, "push_start_s": push.start_s, "force_n": push.magnitude_n,
            "velocity_reference_mps": along["reference"],
            "velocity_overshoot_mps": along["overshoot"], "settling_time_s": along["settling_time_s"],
            "position_deviation_m": metrics.position_deviation(t, f[axis], push_start_s=push.start_s,
                                                               window_s=window + push.duration_s,
                                                               baseline_s=cfg["baseline_s"]),
            "vx_overshoot_mps": fwd["overshoot"], "vx_settling_time_s": fwd["settling_time_s"],
            "vx_back_to_command_s": to_command["settling_time_s"],
            "failed_after_push": failed_after, "recovered": bool(along["settled"] and not failed_after),
            "meets_push_bar": bool(to_command["settled"] and not traj.failed)}


def cot_summary(traj: Trajectory, *, after_s: float = 0.0) -> dict:
    """Cost of transport of a trial in three labelled variants (NaN when it hardly moved).

    * ``cot_paper``: the paper's Σ max(0, τ·q̇)·Δt / (m g d) with m = 12.0 kg;
    * ``cot_model_mass``: the same with the model's own mass (``model_mass_kg``);
    * ``cot_abs``: |τ·q̇| instead of max(0, τ·q̇), m = 12.0 kg.

    Power is summed over the logged samples (every ``log_dt_s``: log every physics step, as
    :func:`walk_scenario` does by default, or the sum sees only some phases of the control
    period), d is the net horizontal CoM displacement over ``t >= after_s``.
    """
    f = traj.frame
    mass = float(traj.meta["model_mass_kg"])
    g = f[f["t"] >= after_s]
    distance = metrics.distance_travelled(g["x"], g["y"]) if len(g) >= 2 else 0.0
    energy = cumulative_energy(g)["energy_j"].iloc[-1] if len(g) >= 2 else 0.0
    span = float(g["t"].iloc[-1] - g["t"].iloc[0]) if len(g) >= 2 else 0.0
    out = {"distance_m": distance, "model_mass_kg": mass, "paper_mass_kg": metrics.PAPER_MASS_KG,
           "positive_energy_j": float(energy), "mean_positive_power_w": float(energy / span) if span > 0 else np.nan,
           "mean_vx_mps": float(g["vx"].mean()) if len(g) else np.nan}
    if distance <= 0.05:
        return out | {"cot_paper": np.nan, "cot_model_mass": np.nan, "cot_abs": np.nan}
    out["cot_paper"] = metrics.trajectory_cost_of_transport(f, after_s=after_s)
    out["cot_model_mass"] = metrics.trajectory_cost_of_transport(f, mass_kg=mass, after_s=after_s)
    out["cot_abs"] = metrics.trajectory_cost_of_transport(f, positive_only=False, after_s=after_s)
    return out


def cumulative_energy(frame: pd.DataFrame, *, positive_only: bool = True) -> pd.DataFrame:
    """Actuator energy done so far (J) at each row: ``t``, ``distance_m`` (from the first row) and ``energy_j``.

    Power is Σ_j max(0, τ_j·q̇_j) (or |τ_j·q̇_j|) at each logged sample, held for one log period,
    as in :func:`go1study.metrics.mechanical_energy`; its slope against distance is CoT × m g.
    """
    tau = frame[[c for c in frame.columns if c.startswith("tau_")]].to_numpy()
    qd = frame[[c for c in frame.columns if c.startswith("dq_")]].to_numpy()
    if tau.shape[1] == 0 or tau.shape != qd.shape:
        raise ValueError("frame needs matching tau_* and dq_* columns (a runner Trajectory.frame)")
    t = frame["t"].to_numpy()
    dt = float(np.median(np.diff(t))) if len(t) > 1 else 0.0
    power = tau * qd
    power = np.maximum(power, 0.0) if positive_only else np.abs(power)
    x, y = frame["x"].to_numpy(), frame["y"].to_numpy()
    # Energy up to and including each sample, as the metric sums it: sample k covers [t_k, t_k + dt).
    energy = np.cumsum(power.sum(axis=1)) * dt
    return pd.DataFrame({"t": t, "distance_m": np.hypot(x - x[0], y - y[0]), "energy_j": energy})


_KIND_PART = {"abduction": "hip", "hip": "thigh", "knee": "calf"}


def joint_usage(frame: pd.DataFrame, *, after_s: float = 0.0) -> dict:
    """How much each joint kind works, all legs pooled, over ``t >= after_s``.

    ``rms_torque_<kind>_nm`` (RMS actuator torque), ``motion_std_<kind>_rad``
    (RMS over the legs of each joint angle's standard deviation: the amplitude
    of its motion, the paper's "amplitude of the control input"), and the knee's
    share of each, ``knee_torque_share`` and ``knee_motion_share`` (knee / sum of
    the three kinds; 1/3 is perfectly balanced).
    """
    f = frame[frame["t"] >= after_s]
    if len(f) < 2:
        raise ValueError(f"need at least two rows with t >= after_s={after_s} s, got {len(f)}")
    out = {f"rms_torque_{k}_nm": v for k, v in metrics.rms_torque_by_joint_kind(f).items()}
    for kind, part in _KIND_PART.items():
        cols = [c for c in f.columns if c.startswith("q_") and c.endswith(f"_{part}")]
        out[f"motion_std_{kind}_rad"] = float(np.sqrt(np.mean(f[cols].std(ddof=0).to_numpy() ** 2)))
    for what, prefix, unit in (("torque", "rms_torque", "nm"), ("motion", "motion_std", "rad")):
        total = sum(out[f"{prefix}_{k}_{unit}"] for k in _KIND_PART)
        out[f"knee_{what}_share"] = out[f"{prefix}_knee_{unit}"] / total if total > 0 else np.nan
    return out


def joint_usage_summary(traj: Trajectory, *, after_s: float = 2.0) -> dict:
    """:func:`joint_usage` of a trial: from the push start when it has a push, else from ``after_s``."""
    pushes = traj.meta["scenario"]["pushes"]
    start = trial_push(traj).start_s if pushes else after_s
    return {"window_start_s": start, **joint_usage(traj.frame, after_s=start)}


def recovery_summary(traj: Trajectory, *, stable_s: float = 0.5, height_fraction: float = 0.7,
                     resume_window_s: float = 2.0, resume_vx_fraction: float = 0.5) -> dict:
    """Did the robot fall after the push, get back on its feet, and resume walking?

    Definitions:

    * **fell**: the paper's failure (a non-foot geom touches the ground) at or after the push start;
    * **back on its feet** at the first time after the fall from which, for ``stable_s``
      seconds, no non-foot geom touches the ground and the trunk is at least
      ``height_fraction`` of its mean height in the second before the push;
    * **resumed walking**: back on its feet, and over the last ``resume_window_s``
      of the trial no non-foot contact and a mean forward velocity of at least
      ``resume_vx_fraction`` × the command.
    """
    check_positive("stable_s", stable_s)
    check_real("height_fraction", height_fraction, min_value=0.0, max_value=1.0)
    check_positive("resume_window_s", resume_window_s)
    f = traj.frame
    t = f["t"].to_numpy()
    push = trial_push(traj)
    command = float(traj.meta["scenario"]["command_vx_mps"])
    pre = (t >= push.start_s - 1.0) & (t < push.start_s)
    ref_height = float(f.loc[pre, "trunk_height"].mean()) if pre.any() else float(f["trunk_height"].iloc[0])
    fell = bool(traj.failed and traj.failure_time_s is not None and traj.failure_time_s >= push.start_s)
    back_at = np.nan
    if fell:
        ok = (~f["nonfoot_contact"].to_numpy()) & (f["trunk_height"].to_numpy() >= height_fraction * ref_height)
        dt = float(np.median(np.diff(t)))
        need = max(1, int(round(stable_s / dt)))
        run_len = 0
        for i in np.flatnonzero(t >= traj.failure_time_s):
            run_len = run_len + 1 if ok[i] else 0
            if run_len >= need:
                back_at = float(t[i - need + 1])
                break
    last = t >= t[-1] - resume_window_s
    final_vx = float(f.loc[last, "vx"].mean())
    upright_at_end = not bool(f.loc[last, "nonfoot_contact"].any())
    resumed = bool(upright_at_end and final_vx >= resume_vx_fraction * command and (not fell or np.isfinite(back_at)))
    return {"direction": push_direction(push.force_n), "force_n": push.magnitude_n, "push_start_s": push.start_s,
            "fell": fell, "fall_time_s": traj.failure_time_s if fell else np.nan,
            "back_on_feet_s": back_at, "time_to_stand_s": back_at - traj.failure_time_s if fell else np.nan,
            "final_vx_mps": final_vx, "final_trunk_height_m": float(f.loc[last, "trunk_height"].mean()),
            "resumed_walking": resumed, "recovered_from_fall": bool(fell and resumed)}


# --------------------------------------------------------------------------------------
# Sweeps and searches
# --------------------------------------------------------------------------------------
def _progress(items, **kw):
    """A tqdm bar (the notebook widget where ipywidgets exists, text otherwise, without a warning)."""
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        from tqdm.auto import tqdm

        return tqdm(items, **kw)


def trial_row(spec: ControllerSpec, scenario: Scenario, traj: Trajectory) -> dict:
    """The columns every per-trial table starts with: who, what, and how it went."""
    return {"controller": spec.label, "seed": scenario.seed, "scene": scenario.scene.name,
            "duration_s": scenario.duration_s, "failed": traj.failed, "failure_time_s": traj.failure_time_s,
            "failure_reason": traj.failure_reason, "realtime_factor": traj.meta["realtime_factor"],
            "trial_key": trial_key(spec, scenario)}


def sweep(specs: Iterable[ControllerSpec], scenarios: Iterable[Scenario], *, progress: bool = True,
          summarize: Callable[[Trajectory], dict] | None = None,
          keep: list | None = None) -> pd.DataFrame:
    """Run every (controller, scenario) pair (cached) and return one summary row per trial.

    Args:
        specs: the controllers.
        scenarios: the trials, run for every controller.
        progress: a tqdm bar over trials.
        summarize: ``traj -> dict`` of numbers (default :func:`walk_summary`).
        keep: a list that receives every :class:`~go1study.runner.Trajectory`, for plots.
            Trajectories are not kept otherwise (a long sweep would hold them all).
    """
    specs, scenarios = list(specs), list(scenarios)
    pairs = [(s, sc) for s in specs for sc in scenarios]
    it = _progress(pairs, desc="trials", unit="trial") if progress else pairs
    rows = []
    for spec, sc in it:
        traj = run_cached(spec, sc)
        row = trial_row(spec, sc, traj)
        row.update((summarize or walk_summary)(traj))
        rows.append(row)
        if keep is not None:
            keep.append(traj)
    return pd.DataFrame(rows)


@dataclass
class PushStudy:
    """What :func:`push_study` returns: the trials' plan, their summaries and trajectories."""

    scenarios: pd.DataFrame
    """One row per push trial: seed, direction, push start and end, trial length."""
    trials: pd.DataFrame
    """One row per (controller, trial): :func:`trial_row` plus :func:`push_summary`."""
    trajectories: list
    """Every :class:`~go1study.runner.Trajectory`, for plots and videos."""
    path: Path
    """Where the trials table was written."""


def push_study(name: str, controllers: Sequence[ControllerSpec], directions: Sequence[str], seeds: Sequence[int],
               *, force_n: float = 150.0, duration_push_s: float = 0.2, earliest_s: float = 4.0,
               spread_s: float = 2.0, after_push_s: float = 3.0, band_mps: float | None = None,
               progress: bool = True) -> PushStudy:
    """The push experiment of notebooks 05 and 06: every controller, direction and seed, cached.

    Each trial is :func:`push_scenario` (the push starts at the seed's :func:`push_time`, the
    same moment for every controller). The summaries (:func:`push_summary` with ``band_mps``,
    default ``PUSH_RESPONSE["band"]``) are written to the results table ``name`` together
    with every setting.
    """
    band = PUSH_RESPONSE["band"] if band_mps is None else check_positive("band_mps", band_mps)
    scenarios = [push_scenario(seed, d, force_n=force_n, duration_push_s=duration_push_s, duration_s=0.0,
                               earliest_s=earliest_s, spread_s=spread_s, after_push_s=after_push_s)
                 for d in directions for seed in seeds]
    plan = pd.DataFrame([{"seed": sc.seed, "direction": push_direction(sc.pushes[0].force_n),
                          "push_start_s": sc.pushes[0].start_s, "push_end_s": sc.pushes[0].end_s,
                          "trial_length_s": sc.duration_s} for sc in scenarios])
    trajectories: list = []
    trials = sweep(controllers, scenarios, keep=trajectories, progress=progress,
                   summarize=functools.partial(push_summary, band_mps=band))
    path = write_results(name, trials, config={
        "seeds": list(seeds), "directions": list(directions), "force_n": force_n,
        "push_duration_s": duration_push_s, "earliest_s": earliest_s, "spread_s": spread_s,
        "after_push_s": after_push_s, "push_response": {**PUSH_RESPONSE, "band": band},
        "controllers": list(controllers)})
    return PushStudy(scenarios=plan, trials=trials, trajectories=trajectories, path=path)


def push_table(trials: pd.DataFrame, directions: Sequence[str], labels: Sequence[str]) -> pd.DataFrame:
    """Mean ± std over seeds of the push response per direction and controller, with counts.

    Adds ``falls after the push`` and ``meets the push bar`` (no failure, and vx back within
    the band of the command within the window: ``push_summary``'s ``meets_push_bar``).
    """
    out = summary_table(trials, ["position_deviation_m", "velocity_overshoot_mps", "settling_time_s"],
                        by=["direction", "controller"], order={"direction": directions, "controller": labels})
    g = trials.groupby(["direction", "controller"])
    out["falls after the push"] = g["failed_after_push"].sum()
    out["meets the push bar"] = g["meets_push_bar"].sum()
    return out


def push_videos(trajectories: Iterable[Trajectory], *, seed: int, direction: str, fps: float,
                size: tuple[int, int], before_s: float = 0.5, duration_s: float = 2.2) -> dict:
    """Videos, one per controller, of one seed's push along ``direction``: label -> frames."""
    width, height = size
    videos = {}
    for traj in trajectories:
        push = trial_push(traj)
        if traj.meta["seed"] == seed and push_direction(push.force_n) == direction:
            videos[traj.meta["label"]] = video(traj, fps=fps, width=width, height=height,
                                               start_s=max(0.0, push.start_s - before_s), duration_s=duration_s)
    return videos


def _survived_push(traj: Trajectory, start_s: float) -> tuple[bool, bool]:
    """(survived, failed before the push)."""
    t_fail = traj.failure_time_s
    if not traj.failed or t_fail is None:
        return True, False
    return (False, False) if t_fail >= start_s else (False, True)


def max_push_force(spec: ControllerSpec, direction: str, *, seed: int = 0, lo_n: float = 0.0, hi_n: float = 1200.0,
                   tol_n: float = 10.0, duration_push_s: float = 0.2, earliest_s: float = 4.0,
                   spread_s: float = 2.0, after_push_s: float = 2.5, max_probes: int = 30) -> dict:
    """Largest push (N) along ``direction`` the controller survives, by bisection on the force.

    A trial survives when no failure (a non-foot geom touching the ground)
    happens from the push start to the trial's end, ``after_push_s`` after the
    push. Bisection assumes failure is monotone in the force; the result keeps
    every probe so the assumption can be checked.

    Returns:
        ``direction``, ``seed``, ``max_force_n`` (largest force survived; NaN when
        even ``lo_n`` fails, ``hi_n`` when ``hi_n`` is survived), ``min_failed_force_n``
        (smallest force that failed; NaN if none), ``n_probes``, ``failed_before_push``
        (the walk failed before any push: no answer), and ``probes`` (one dict per trial).
    """
    check_choice("direction", direction, PUSH_DIRECTIONS)
    check_real("lo_n", lo_n, min_value=0.0)
    check_real("hi_n", hi_n, min_value=lo_n, strict_min=True)
    check_positive("tol_n", tol_n)
    check_int("max_probes", max_probes, min_value=2)
    probes: list[dict] = []

    def survives(force: float) -> bool:
        sc = push_scenario(seed, direction, force_n=force, duration_push_s=duration_push_s, duration_s=0.0,
                           earliest_s=earliest_s, spread_s=spread_s, after_push_s=after_push_s)
        traj = run_cached(spec, sc)
        ok, pre = _survived_push(traj, sc.pushes[0].start_s)
        probes.append({"force_n": float(force), "survived": ok, "failed_before_push": pre,
                       "failure_time_s": traj.failure_time_s, "push_start_s": sc.pushes[0].start_s})
        return ok

    def result(max_force):
        failed = [p["force_n"] for p in probes if not p["survived"]]
        return {"direction": direction, "seed": seed, "max_force_n": max_force,
                "min_failed_force_n": min(failed) if failed else np.nan, "n_probes": len(probes),
                "failed_before_push": any(p["failed_before_push"] for p in probes), "probes": probes}

    if not survives(lo_n):
        return result(np.nan)
    if survives(hi_n):
        return result(float(hi_n))
    lo, hi = float(lo_n), float(hi_n)
    while hi - lo > tol_n and len(probes) < max_probes:
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if survives(mid) else (lo, mid)
    return result(lo)


def max_push_sweep(specs: Iterable[ControllerSpec], directions: Iterable[str], seeds: Iterable[int], *,
                   progress: bool = True, **kwargs) -> tuple[pd.DataFrame, pd.DataFrame]:
    """:func:`max_push_force` for every controller, direction and seed.

    Returns:
        ``(results, probes)``: one row per (controller, direction, seed), and one row per probe trial.
    """
    jobs = [(s, d, seed) for s in specs for d in directions for seed in seeds]
    it = _progress(jobs, desc="bisections", unit="search") if progress else jobs
    rows, probe_rows = [], []
    for spec, d, seed in it:
        r = max_push_force(spec, d, seed=seed, **kwargs)
        probes = r.pop("probes")
        rows.append({"controller": spec.label, **r})
        probe_rows += [{"controller": spec.label, "direction": d, "seed": seed, "probe": i, **p}
                       for i, p in enumerate(probes)]
    return pd.DataFrame(rows), pd.DataFrame(probe_rows)


def monotonicity_violations(probes: pd.DataFrame) -> pd.DataFrame:
    """Searches whose probes contradict bisection's assumption: a force survived above one that failed.

    Args:
        probes: the probe table of :func:`max_push_sweep`.

    Returns:
        One row per offending (controller, direction, seed): the smallest failed force and the largest
        survived one above it. Empty when every search was monotone.
    """
    rows = []
    for (ctrl, d, seed), g in probes.groupby(["controller", "direction", "seed"], sort=False):
        failed = g.loc[~g["survived"].astype(bool), "force_n"]
        if failed.empty:
            continue
        above = g.loc[g["survived"].astype(bool) & (g["force_n"] > failed.min()), "force_n"]
        if not above.empty:
            rows.append({"controller": ctrl, "direction": d, "seed": seed, "failed_at_n": float(failed.min()),
                         "survived_at_n": float(above.max())})
    return pd.DataFrame(rows, columns=["controller", "direction", "seed", "failed_at_n", "survived_at_n"])


def first_failing_push(spec: ControllerSpec, direction: str, forces_n: Sequence[float], *, seed: int = 0,
                       **scenario_kwargs) -> tuple[Scenario, Trajectory]:
    """Push with each force in turn (ascending) until the robot fails after the push.

    Returns the first failing (scenario, trajectory), or the last one tried when none
    fails. ``scenario_kwargs`` go to :func:`push_scenario` (e.g. ``after_push_s``
    to watch the recovery for longer).
    """
    check_choice("direction", direction, PUSH_DIRECTIONS)
    forces = sorted(float(check_real("forces_n[]", f, min_value=0.0)) for f in forces_n)
    if not forces:
        raise ValueError("forces_n must hold at least one force (N)")
    for force in forces:
        sc = push_scenario(seed, direction, force_n=force, **scenario_kwargs)
        traj = run_cached(spec, sc)
        ok, _ = _survived_push(traj, sc.pushes[0].start_s)
        if not ok:
            break
    return sc, traj


# --------------------------------------------------------------------------------------
# Trajectories for plots and videos
# --------------------------------------------------------------------------------------
def timeseries(trajs: Iterable[Trajectory], columns: Sequence[str] = ("vx", "vy"), *,
               align_to_push: bool = False) -> pd.DataFrame:
    """One tidy frame of several trajectories: ``controller``, ``seed``, ``t`` and ``columns``.

    With ``align_to_push``, ``t_from_push_s`` is time since the trial's push start,
    and ``direction`` the push's direction.
    """
    parts = []
    for traj in trajs:
        f = traj.frame[["t", *columns]].copy()
        f.insert(0, "controller", traj.meta.get("label", traj.meta["controller"].get("controller")))
        f.insert(1, "seed", traj.meta["seed"])
        f.insert(2, "scene", traj.meta["scenario"]["scene"]["name"])
        if align_to_push:
            push = trial_push(traj)
            f["t_from_push_s"] = f["t"] - push.start_s
            f["direction"] = push_direction(push.force_n)
        parts.append(f)
    if not parts:
        raise ValueError("no trajectories given")
    return pd.concat(parts, ignore_index=True)


#: One colour per controller in every figure.
PALETTE = {"RL": "tab:blue", "MPC": "tab:orange", "stand": "tab:gray"}


def palette(labels: Iterable[str]) -> dict[str, str]:
    """:data:`PALETTE` for the given controller labels, other labels in matplotlib's cycle."""
    labels = list(dict.fromkeys(labels))
    return {c: PALETTE.get(c, f"C{i + 2}") for i, c in enumerate(labels)}


def push_aligned(trajs: Iterable[Trajectory], *, baseline_s: float = 1.0) -> pd.DataFrame:
    """Push trials on a common clock, with the signals the push figures show.

    Columns: ``controller``, ``seed``, ``direction``, ``t_from_push_s`` (time
    since the push start), ``push_end_s`` (its end on that clock), ``vx``, ``vy``,
    ``v_along_mps`` (CoM velocity along the push axis), and ``deviation_m`` (CoM
    position along the push axis minus its straight-line trend over the
    ``baseline_s`` before the push, as in ``metrics.position_deviation``).
    """
    check_positive("baseline_s", baseline_s)
    parts = []
    for traj in trajs:
        push = trial_push(traj)
        direction = push_direction(push.force_n)
        axis = direction[1]
        f = traj.frame
        t = f["t"].to_numpy()
        pre = (t >= push.start_s - baseline_s) & (t < push.start_s)
        if pre.sum() < 2:
            raise ValueError(f"need two samples in the {baseline_s} s before the push at {push.start_s} s")
        slope, icpt = np.polyfit(t[pre], f[axis].to_numpy()[pre], 1)
        parts.append(pd.DataFrame({
            "controller": traj.meta.get("label", "?"), "seed": traj.meta["seed"], "direction": direction,
            "t_from_push_s": np.round(t - push.start_s, 6), "push_end_s": push.duration_s,
            "vx": f["vx"].to_numpy(), "vy": f["vy"].to_numpy(), "v_along_mps": f[f"v{axis}"].to_numpy(),
            "deviation_m": f[axis].to_numpy() - (slope * t + icpt)}))
    if not parts:
        raise ValueError("no trajectories given")
    return pd.concat(parts, ignore_index=True)


def plot_push_response(aligned: pd.DataFrame, *, directions: Sequence[str], before_s: float = 1.0,
                       after_s: float = 2.5, paper_deviation: dict | None = None, force_n: float | None = None):
    """Velocity along the push and position deviation through the push, one column per direction.

    Lines are means over seeds, bands one standard deviation. ``paper_deviation``
    (``{"+x": {"RL": 0.4, "MPC": 0.65}}``) draws the paper's deviations as dashed lines.

    Returns:
        The matplotlib figure.
    """
    import matplotlib.pyplot as plt
    import seaborn as sns

    fig, axes = plt.subplots(2, len(directions), figsize=(5.5 * len(directions), 6.5), sharex=True, squeeze=False)
    window = aligned[(aligned["t_from_push_s"] >= -before_s) & (aligned["t_from_push_s"] <= after_s)]
    colours = palette(aligned["controller"])
    for j, d in enumerate(directions):
        part = window[window["direction"] == d]
        axis = d[1]
        for i, (col, label) in enumerate([("v_along_mps", f"CoM v{axis} (m/s)"),
                                          ("deviation_m", f"{axis} − pre-push trend (m)")]):
            ax = axes[i, j]
            if not part.empty:
                ax.axvspan(0.0, float(part["push_end_s"].iloc[0]), color="tab:red", alpha=0.15, label="push")
                sns.lineplot(data=part, x="t_from_push_s", y=col, hue="controller", palette=colours,
                             errorbar="sd", ax=ax)
            if col == "deviation_m" and paper_deviation and d in paper_deviation:
                sign = 1.0 if d[0] == "+" else -1.0
                for ctrl, value in paper_deviation[d].items():
                    ax.axhline(sign * value, color=colours.get(ctrl, PALETTE.get(ctrl, "k")), linestyle="--",
                               label=f"paper {ctrl}: {value:g}")
            title = f"push along {d.replace('-', '−')}" + (f", {force_n:g} N" if force_n else "")
            ax.set(xlabel="time since the push starts (s)", ylabel=label,
                   title=f"{title}: {'velocity' if i == 0 else 'position deviation'}")
            if ax.get_legend() is not None:
                ax.legend(loc="best", fontsize="small")
    fig.tight_layout()
    return fig


def trajectory_model(traj: Trajectory) -> mujoco.MjModel:
    """The MjModel a trajectory was simulated on (for videos), rebuilt from its metadata."""
    sc = traj.meta["scenario"]
    scene = go1.SceneConfig(**sc["scene"])
    model_cfg = go1.ModelConfig(**sc["model"])
    return go1.make_model(scene, model_cfg)


def video(traj: Trajectory, *, fps: float = 20.0, width: int = 320, height: int = 240, start_s: float = 0.0,
          duration_s: float | None = None, camera: str = "follow") -> list[np.ndarray]:
    """Frames of a trajectory between ``start_s`` and ``start_s + duration_s`` (for ``mediapy.show_video``).

    Software rendering costs about 0.3 s a frame on 2 cores: ``duration_s × fps`` frames.
    """
    from go1study import render

    f = traj.frame
    end = f["t"].iloc[-1] if duration_s is None else start_s + duration_s
    part = f[(f["t"] >= start_s - 1e-9) & (f["t"] <= end + 1e-9)]
    if part.empty:
        raise ValueError(f"no rows between {start_s} s and {end} s (the trial spans "
                         f"{f['t'].iloc[0]:g}..{f['t'].iloc[-1]:g} s)")
    return render.render_trajectory(trajectory_model(traj), part, fps=fps, width=width, height=height,
                                    camera=camera)


# --------------------------------------------------------------------------------------
# Results tables
# --------------------------------------------------------------------------------------
#: Each results table and the notebook that writes it.
RESULT_TABLES = {
    "standardized_task": "04_standardized_task",
    "push_x": "05_push_x",
    "push_y": "06_push_y",
    "max_push": "07_max_push",
    "max_push_probes": "07_max_push",
    "cost_of_transport": "08_cost_of_transport",
    "terrain": "09_terrain",
    "failure_recovery": "10_failure_recovery",
    "joint_usage": "10_failure_recovery",
    "claims": "11_results",
}
_NAME = re.compile(r"^[a-z0-9][a-z0-9_]*$")


def results_dir() -> Path:
    """Where results tables go: ``data/results`` in full mode (committed), ``<fast cache>/results`` in fast mode."""
    return cache_dir() / "results" if fastmode.is_fast() else RESULTS_DIR


def results_path(name: str) -> Path:
    """The CSV path of results table ``name`` (see :func:`results_dir`)."""
    if not isinstance(name, str) or not _NAME.match(name):
        raise ValueError(f"results table name must be lower-case letters, digits and '_', got {name!r}")
    return results_dir() / f"{name}.csv"


def write_results(name: str, frame: pd.DataFrame, *, config: dict | None = None) -> Path:
    """Write a tidy per-trial table atomically, with a ``<name>.meta.json`` record beside it.

    The record holds the settings (``config``), the package and MuJoCo versions,
    the git commit, fast mode, the row count and the time of writing.
    """
    if not isinstance(frame, pd.DataFrame):
        raise TypeError(f"frame must be a pandas DataFrame, got {type(frame).__name__}")
    path = results_path(name)
    meta = {"table": name, "notebook": RESULT_TABLES.get(name), "rows": len(frame), "columns": list(frame.columns),
            "fast_mode": fastmode.is_fast(), "package_version": go1study.__version__,
            "mujoco_version": mujoco.__version__, "git_commit": git_commit(),
            "written_at": time.strftime("%Y-%m-%dT%H:%M:%S%z"), "config": config_to_dict(config or {})}
    atomic_write_csv(path, frame)
    atomic_write_text(path.with_suffix(".meta.json"), json.dumps(meta, indent=2, default=str) + "\n")
    return path


def read_results(name: str) -> pd.DataFrame:
    """Read results table ``name``; a missing one says which notebook makes it."""
    path = results_path(name)
    if not path.is_file():
        nb = RESULT_TABLES.get(name, "the notebook that writes it")
        mode = "GO1STUDY_FAST=1 " if fastmode.is_fast() else ""
        raise FileNotFoundError(f"no results table {name!r} at {path}; run notebooks/{nb}.py first "
                                f"({mode}jupyter-execute, or `make study{' FAST=1' if mode else ''}`)")
    return pd.read_csv(path)


def read_results_record(name: str) -> dict | None:
    """The ``<name>.meta.json`` record written beside a results table (None when there is none)."""
    path = results_path(name).with_suffix(".meta.json")
    return json.loads(path.read_text()) if path.is_file() else None


def load_results(names: Iterable[str] | None = None) -> dict[str, pd.DataFrame | None]:
    """Every results table that exists (None for those not made yet)."""
    out = {}
    for name in names or [n for n in RESULT_TABLES if n != "claims"]:
        try:
            out[name] = read_results(name)
        except FileNotFoundError:
            out[name] = None
    return out


def mean_std(frame: pd.DataFrame, by: str | list[str], columns: Sequence[str]) -> pd.DataFrame:
    """Mean, std and count of ``columns`` per group: columns ``<col>_mean``, ``<col>_std``, ``n``."""
    g = frame.groupby(by, sort=False)
    parts = []
    for c in columns:
        parts.append(g[c].mean().rename(f"{c}_mean"))
        parts.append(g[c].std().rename(f"{c}_std"))
    parts.append(g.size().rename("n"))
    return pd.concat(parts, axis=1).reset_index()


def summary_table(trials: pd.DataFrame, columns: Sequence[str], *, by: Sequence[str] = ("controller",),
                  order: dict[str, Sequence] | None = None) -> pd.DataFrame:
    """Mean ± std (n) of ``columns`` per group, formatted (:func:`fmt_mean_std`), in a given order.

    Args:
        trials: a per-trial table.
        columns: the numeric columns to summarize.
        by: the grouping columns.
        order: for some of ``by``, the order of their values (e.g. ``{"direction": ["+x", "-x"]}``);
            other groups keep their order of appearance.
    """
    by = list(by)
    missing = [c for c in [*by, *columns] if c not in trials.columns]
    if missing:
        raise ValueError(f"trials lacks columns {missing}; has {list(trials.columns)}")
    out = trials.groupby(by, sort=False)[list(columns)].agg(fmt_mean_std)
    out["n"] = trials.groupby(by, sort=False).size()
    if order:
        keys = []
        for level in by:
            seen = list(dict.fromkeys(trials[level]))
            wanted = [v for v in order.get(level, seen) if v in seen]
            keys.append(wanted + [v for v in seen if v not in wanted])
        idx = pd.MultiIndex.from_product(keys, names=by) if len(by) > 1 else pd.Index(keys[0], name=by[0])
        out = out.reindex([i for i in idx if i in out.index])
    return out


def rl_minus_mpc(trials: pd.DataFrame, column: str, *, by: str = "direction", rl: str = "RL",
                 mpc: str = "MPC") -> pd.Series:
    """Mean ``column`` of RL minus that of MPC per ``by`` group, over finite values (a paper-style difference)."""
    finite = trials[np.isfinite(trials[column].astype(float))]
    means = finite.groupby([by, "controller"])[column].mean().unstack()
    groups = list(dict.fromkeys(trials[by]))
    means = means.reindex(index=groups, columns=[rl, mpc])
    return (means[rl] - means[mpc]).rename(f"{column}: {rl} − {mpc}")


def fmt_mean_std(values, digits: int = 3) -> str:
    """``mean ± std (n=…)`` of a sample, NaN dropped; a single value has no ``±``.

    Infinite values (a settling time outside the window) are left out of the
    mean and counted: ``0.41 ± 0.05 (n=4; 1 ∞)``.
    """
    v = pd.Series(values, dtype=float).dropna().to_numpy()
    if len(v) == 0:
        return "—"
    n_inf = int(np.isinf(v).sum())
    f = v[np.isfinite(v)]
    note = f"; {n_inf} ∞" if n_inf else ""
    if len(f) == 0:
        return f"∞ (n={len(v)})"
    if len(f) == 1:
        return f"{f[0]:.{digits}g} (n={len(v)}{note})"
    return f"{f.mean():.{digits}g} ± {f.std(ddof=1):.{digits}g} (n={len(v)}{note})"


# --------------------------------------------------------------------------------------
# The paper's numbers and claims
# --------------------------------------------------------------------------------------
#: The paper's numbers (PAPER_FACTS.md), for reference lines and the final table.
PAPER = {
    "vy_variance": {"RL": 0.0012, "MPC": 0.056},
    "command_vx_mps": 0.5,
    "push_force_n": 150.0,
    "push_duration_s": 0.2,
    "push_+x_deviation": {"RL": 0.4, "MPC": 0.65},
    "push_+x_settling_advantage_rl_s": 0.25,
    "push_-x_settling_disadvantage_rl_s": 0.3,
    "push_y_settling_advantage_rl_s": 0.33,
    "max_push_n": {"RL": {"+x": 520.0, "-x": 950.0, "+y": 210.0, "-y": 250.0},
                   "MPC": {"+x": 260.0, "-x": 330.0, "+y": 290.0, "-y": 340.0}},
    "cot": {"RL": 1.768, "MPC": 2.993},
    "cot_duration_s": 50.0,
}


@dataclass(frozen=True)
class Claim:
    """One checkable statement of the paper: ``mean(lhs) <op> mean(rhs)`` over a results table."""

    id: str
    """Row id: the PAPER_FACTS.md claim number, with a letter where a claim has several parts."""
    experiment: str
    """What was run."""
    metric: str
    """The quantity compared, with units."""
    table: str
    """The results table (a :data:`RESULT_TABLES` name)."""
    column: str
    """The table's column holding the metric."""
    where: tuple = ()
    """``(column, value)`` filters that pick the rows shown as "ours" (then split by controller)."""
    op: str = "<"
    """``<`` or ``>``: the paper's ordering, ``mean(lhs) op mean(rhs)``."""
    lhs: tuple | None = None
    """Filters of the comparison's left side; None: ``where`` and controller RL."""
    rhs: tuple | float | None = None
    """Filters of the right side, or a constant; None: ``where`` and controller MPC."""
    paper_rl: str = "—"
    """The paper's RL number or statement."""
    paper_mpc: str = "—"
    """The paper's MPC number or statement."""


def _claims() -> tuple[Claim, ...]:
    mp = PAPER["max_push_n"]
    rl_slip = (("controller", "RL"), ("scene", "slippery"))
    rl_flat = (("controller", "RL"), ("scene", "flat"))
    rows = [
        Claim("1", "standardized task: +x at 0.5 m/s, flat", "vy variance (m²/s²)", "standardized_task",
              "vy_variance", paper_rl="0.0012", paper_mpc="0.056"),
        Claim("2a", "+x push, 150 N × 0.2 s", "x deviation from the pre-push trend (m)", "push_x",
              "position_deviation_m", where=(("direction", "+x"),), paper_rl="0.4", paper_mpc="0.65"),
        Claim("2b", "+x push, 150 N × 0.2 s", "vx settling time (s)", "push_x", "settling_time_s",
              where=(("direction", "+x"),), paper_rl="~0.25 s faster than MPC", paper_mpc="—"),
        Claim("3a", "−x push, 150 N × 0.2 s", "x deviation from the pre-push trend (m)", "push_x",
              "position_deviation_m", where=(("direction", "-x"),), op=">",
              paper_rl="slightly larger than MPC", paper_mpc="—"),
        Claim("3b", "−x push, 150 N × 0.2 s", "vx settling time (s)", "push_x", "settling_time_s",
              where=(("direction", "-x"),), op=">", paper_rl="0.3 s longer than MPC", paper_mpc="—"),
        Claim("4a", "−y push, 150 N × 0.2 s", "vy settling time (s)", "push_y", "settling_time_s",
              where=(("direction", "-y"),), paper_rl="0.33 s shorter than MPC", paper_mpc="—"),
        Claim("4b", "−y push, 150 N × 0.2 s", "vy overshoot (m/s)", "push_y", "velocity_overshoot_mps",
              where=(("direction", "-y"),), op=">", paper_rl="—", paper_mpc="smaller than RL"),
        Claim("4c", "+y push, 150 N × 0.2 s", "vy settling time (s)", "push_y", "settling_time_s",
              where=(("direction", "+y"),), paper_rl="shorter (\"very similar\" to −y)", paper_mpc="—"),
        Claim("4d", "+y push, 150 N × 0.2 s", "vy overshoot (m/s)", "push_y", "velocity_overshoot_mps",
              where=(("direction", "+y"),), op=">", paper_rl="—", paper_mpc="smaller (\"very similar\" to −y)"),
    ]
    for letter, d in zip("abcd", ("+x", "-x", "+y", "-y")):
        op = ">" if mp["RL"][d] > mp["MPC"][d] else "<"
        rows.append(Claim(f"5{letter}", f"max allowable push along {d.replace('-', '−')}, 0.2 s",
                          "largest force survived (N)", "max_push", "max_force_n", where=(("direction", d),), op=op,
                          paper_rl=f"{mp['RL'][d]:.0f}", paper_mpc=f"{mp['MPC'][d]:.0f}"))
    rows += [
        Claim("6", "50 s walk, flat", "cost of transport, paper's formula (m = 12.0 kg, positive power)",
              "cost_of_transport", "cot_paper", paper_rl="1.768", paper_mpc="2.993"),
        Claim("7a", "slippery floor (RL trained on the standard floor)", "distance travelled (m)", "terrain",
              "distance_m", where=(("scene", "slippery"),), lhs=rl_slip, op="<", rhs=rl_flat,
              paper_rl="shorter than on flat", paper_mpc="not tested"),
        Claim("7b", "slippery floor", "mean vx after the start-up (m/s)", "terrain", "mean_vx_mps",
              where=(("scene", "slippery"),), lhs=rl_slip, op="<", rhs=PAPER["command_vx_mps"],
              paper_rl="does not reach 0.5 m/s", paper_mpc="not tested"),
        Claim("8a", "uneven terrain", "distance travelled (m)", "terrain", "distance_m",
              where=(("scene", "uneven"),), lhs=(("controller", "RL"), ("scene", "uneven")), op="<",
              rhs=rl_slip, paper_rl="even shorter than on slippery", paper_mpc="not tested"),
        Claim("8b", "uneven terrain", "vy variance (m²/s²)", "terrain", "vy_variance",
              where=(("scene", "uneven"),), lhs=(("controller", "RL"), ("scene", "uneven")), op=">",
              rhs=rl_flat, paper_rl="x/y fluctuation (more than on flat)",
              paper_mpc="not tested"),
        Claim("9", "failure (trunk touches the ground) and recovery", "fraction of falls after which it walks again",
              "failure_recovery", "resumed_walking", where=(("fell", True),),
              paper_rl="does not recover (0)", paper_mpc="recovers, resumes walking (1)"),
        Claim("10a", "joint usage, standardized walk", "knee share of RMS torque (1/3 = balanced)", "joint_usage",
              "knee_torque_share", where=(("condition", "walk"),), op=">", paper_rl="knee-dominant",
              paper_mpc="balanced"),
        Claim("10b", "joint usage, standardized walk", "knee share of joint motion (1/3 = balanced)", "joint_usage",
              "knee_motion_share", where=(("condition", "walk"),), op=">", paper_rl="knee-dominant",
              paper_mpc="balanced"),
    ]
    return tuple(rows)


CLAIMS = _claims()


def _select(frame: pd.DataFrame, filters) -> pd.DataFrame:
    mask = pd.Series(True, index=frame.index)
    for col, value in filters:
        if col not in frame.columns:
            return frame.iloc[0:0]
        s = frame[col]
        mask &= s.astype(str).str.lower() == str(value).lower() if isinstance(value, bool) else s == value
    return frame[mask]


def _describe_side(filters) -> str:
    if not isinstance(filters, tuple):
        return f"{filters:g}"
    return " ".join(str(v) for _, v in filters)


def evaluate_claim(claim: Claim, tables: dict[str, pd.DataFrame | None]) -> dict:
    """One row of the final table: the paper's values, ours (mean ± std, n), and a verdict.

    Verdict: ``agrees`` when the paper's ordering holds between the means,
    ``disagrees`` when it is reversed; ``(within noise)`` is added when, with at
    least two trials a side, the difference is under twice its standard error;
    ``not run`` when the table or the rows are missing.
    """
    table = tables.get(claim.table)
    row = {"claim": claim.id, "experiment": claim.experiment, "metric": claim.metric,
           "paper RL": claim.paper_rl, "paper MPC": claim.paper_mpc}
    lhs_d = claim.lhs if claim.lhs is not None else (("controller", "RL"),)
    rhs_d = claim.rhs if claim.rhs is not None else (("controller", "MPC"),)
    test = f"{_describe_side(lhs_d)} {claim.op} {_describe_side(rhs_d)}"
    if table is None or claim.column not in table.columns:
        return row | {"ours RL": "—", "ours MPC": "—", "ours RL mean": np.nan, "ours MPC mean": np.nan,
                      "test": test, "verdict": "not run",
                      "source": f"{claim.table}.csv ({RESULT_TABLES.get(claim.table)})"}
    shown = _select(table, claim.where)
    for ctrl in ("RL", "MPC"):
        values = _select(shown, (("controller", ctrl),))[claim.column].astype(float)
        row[f"ours {ctrl}"] = fmt_mean_std(values)
        finite = values[np.isfinite(values)]
        row[f"ours {ctrl} mean"] = float(finite.mean()) if len(finite) else np.nan
    lhs = claim.lhs if claim.lhs is not None else tuple(claim.where) + (("controller", "RL"),)
    rhs = claim.rhs if claim.rhs is not None else tuple(claim.where) + (("controller", "MPC"),)
    a = _select(table, lhs)[claim.column].astype(float).dropna()
    if isinstance(rhs, tuple):
        b = _select(table, rhs)[claim.column].astype(float).dropna()
    else:
        b = pd.Series([float(rhs)] * max(1, len(a)))
    if len(a) == 0 or len(b) == 0:
        return row | {"test": test, "verdict": "not run", "source": f"{claim.table}.csv"}
    ma, mb = float(a.mean()), float(b.mean())
    holds = ma < mb if claim.op == "<" else ma > mb
    verdict = "agrees" if holds else "disagrees"
    if ma == mb:
        verdict = "tie"
    finite = np.isfinite(a).all() and np.isfinite(b).all()
    if isinstance(rhs, tuple) and len(a) >= 2 and len(b) >= 2 and finite:
        se = math.sqrt(a.var(ddof=1) / len(a) + b.var(ddof=1) / len(b))
        if abs(ma - mb) < 2 * se:
            verdict += " (within noise)"
    elif not finite:
        verdict += " (some trials did not settle: mean is ∞)"
    elif min(len(a), len(b)) < 2:
        verdict += " (1 trial, no error bar)"
    test_values = f"{test}: {ma:.3g} {claim.op} {mb:.3g}"
    return row | {"test": test_values, "verdict": verdict, "source": f"{claim.table}.csv"}


def claims_table(tables: dict[str, pd.DataFrame | None] | None = None,
                 claims: Sequence[Claim] = CLAIMS) -> pd.DataFrame:
    """The final table: one row per claim (see :func:`evaluate_claim`); tables default to :func:`load_results`."""
    tables = load_results() if tables is None else tables
    return pd.DataFrame([evaluate_claim(c, tables) for c in claims])

