"""The paper's experiments as thin compositions: a controller, a scenario, the runner, the metrics.

Every trial is cached on disk by a hash of (controller spec, scenario): a
rerun skips what is done, an interrupted sweep resumes where it stopped, and
each result is written atomically. A trial folder holds ``trajectory.csv.gz``
(the runner's tidy frame) and ``meta.json`` (config, seed, versions, failure).
"""

from __future__ import annotations

import dataclasses
import json
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from go1study import metrics
from go1study import model as go1
from go1study import planner as plannerlib
from go1study._validate import check_choice, check_int, check_positive, check_real
from go1study.io import atomic_write_text, config_hash, config_to_dict
from go1study.paths import POLICY_DIR, cache_dir
from go1study.runner import PUSH_DIRECTIONS, Scenario, Trajectory, push_along, run

CONTROLLER_KINDS = ("ppo", "mpc", "stand")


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

    def __post_init__(self):
        check_choice("ControllerSpec.kind", self.kind, CONTROLLER_KINDS)
        if self.kind == "mpc" and self.planner is None:
            object.__setattr__(self, "planner", plannerlib.tuned())
        if not self.label:
            object.__setattr__(self, "label", self.kind)

    def cache_key(self) -> dict:
        d = {"kind": self.kind}
        if self.kind == "mpc":
            # Threads change the speed, never the result: keep them out of the key.
            d["planner"] = config_to_dict(dataclasses.replace(self.planner, nthread=None))
        if self.kind == "ppo":
            pdir = Path(self.policy_dir) if self.policy_dir else POLICY_DIR / "ppo_tuned"
            model = pdir / "model.zip"
            d["policy"] = config_hash(model.read_bytes().hex()) if model.is_file() else str(pdir)
        return d


def mpc(planner: plannerlib.PlannerConfig | None = None, label: str = "MPC") -> ControllerSpec:
    return ControllerSpec("mpc", planner=planner, label=label)


def ppo(policy_dir: str | Path | None = None, label: str = "RL") -> ControllerSpec:
    return ControllerSpec("ppo", policy_dir=None if policy_dir is None else str(policy_dir), label=label)


_CONTROLLERS: dict = {}


def make_controller(spec: ControllerSpec):
    """Build (or reuse) the controller object for ``spec``; MPC planners and PPO models are reused."""
    key = json.dumps(spec.cache_key(), sort_keys=True, default=str) + str(spec.planner.nthread if spec.planner else "")
    if key not in _CONTROLLERS:
        if spec.kind == "ppo":
            from go1study.rl import PPOController

            _CONTROLLERS[key] = PPOController(spec.policy_dir)
        elif spec.kind == "mpc":
            _CONTROLLERS[key] = plannerlib.MPCController(spec.planner)
        else:
            from go1study.controllers import StandController

            _CONTROLLERS[key] = StandController()
    return _CONTROLLERS[key]


def trial_key(spec: ControllerSpec, scenario: Scenario) -> str:
    return config_hash({"controller": spec.cache_key(), "scenario": scenario.to_dict()})


def run_cached(spec: ControllerSpec, scenario: Scenario, *, root: Path | None = None,
               progress: bool = False) -> Trajectory:
    """Run one trial, or load it from the cache when the same spec and scenario ran before."""
    folder = Path(root or cache_dir() / "trials") / trial_key(spec, scenario)
    traj_path, meta_path = folder / "trajectory.csv.gz", folder / "meta.json"
    if traj_path.is_file() and meta_path.is_file():
        frame = pd.read_csv(traj_path)
        for col in [c for c in frame.columns if c.startswith("contact_")] + ["nonfoot_contact", "failed"]:
            frame[col] = frame[col].astype(bool)
        return Trajectory(frame=frame, meta=json.loads(meta_path.read_text()))
    traj = run(make_controller(spec), scenario, progress=progress)
    traj.meta["label"] = spec.label
    folder.mkdir(parents=True, exist_ok=True)
    tmp = folder / ".trajectory.csv.gz.tmp"
    traj.frame.to_csv(tmp, index=False, compression="gzip")
    tmp.replace(traj_path)
    # meta.json is written last: its presence marks a finished trial.
    atomic_write_text(meta_path, json.dumps(traj.meta, indent=2, default=str))
    return traj


def push_time(seed: int, *, earliest_s: float = 4.0, spread_s: float = 2.0) -> float:
    """The seed-dependent push start (s): random, but the same for every controller given the seed."""
    check_int("seed", seed, min_value=0)
    rng = np.random.default_rng(10_000 + seed)
    # Rounded to the 0.01 s physics step so that push windows line up with steps.
    return float(np.round(earliest_s + spread_s * rng.random(), 2))


def walk_scenario(seed: int, *, duration_s: float = 20.0, scene: go1.SceneConfig | str = "flat",
                  command_vx_mps: float = 0.5, pushes=()) -> Scenario:
    return Scenario(scene=scene if isinstance(scene, go1.SceneConfig) else go1.scene(scene), duration_s=duration_s,
                    command_vx_mps=command_vx_mps, seed=seed, pushes=tuple(pushes))


def push_scenario(seed: int, direction: str, *, force_n: float = 150.0, duration_push_s: float = 0.2,
                  duration_s: float = 10.0, earliest_s: float = 4.0) -> Scenario:
    """The paper's push trial: walk, then one push along ``direction`` at the seed's push time."""
    start = push_time(seed, earliest_s=earliest_s)
    push = push_along(direction, force_n=force_n, start_s=start, duration_s=duration_push_s)
    return walk_scenario(seed, duration_s=max(duration_s, start + duration_push_s + 2.5), pushes=(push,))


def sweep(specs: Iterable[ControllerSpec], scenarios: Iterable[Scenario], *, progress: bool = True,
          summarize: Callable[[Trajectory], dict] | None = None) -> pd.DataFrame:
    """Run every (controller, scenario) pair (cached) and return one summary row per trial."""
    pairs = [(s, sc) for s in specs for sc in scenarios]
    it = pairs
    if progress:
        from tqdm.auto import tqdm

        it = tqdm(pairs, desc="trials", unit="trial")
    rows = []
    for spec, sc in it:
        traj = run_cached(spec, sc)
        row = {"controller": spec.label, "seed": sc.seed, "scene": sc.scene.name, "duration_s": sc.duration_s,
               "failed": traj.failed, "failure_time_s": traj.failure_time_s, "failure_reason": traj.failure_reason,
               "realtime_factor": traj.meta["realtime_factor"]}
        row.update((summarize or walk_summary)(traj))
        rows.append(row)
    return pd.DataFrame(rows)


def walk_summary(traj: Trajectory, *, after_s: float = 2.0) -> dict:
    """Standardized-task numbers of a trial (see :func:`go1study.metrics.summarize`)."""
    f = traj.frame
    if f["t"].iloc[-1] <= after_s:
        return {}
    out = metrics.summarize(f, after_s=after_s)
    out.update({f"rms_torque_{k}_nm": v for k, v in metrics.rms_torque_by_joint_kind(f).items()})
    return out


def push_summary(traj: Trajectory, *, band_mps: float = 0.1, window_s: float = 2.0) -> dict:
    """Push-response numbers: forward velocity settling against the command, deviations along the push."""
    f, sc = traj.frame, traj.meta["scenario"]
    push = sc["pushes"][0]
    start, end = push["start_s"], push["start_s"] + push["duration_s"]
    t = f["t"].to_numpy()
    axis = "x" if abs(push["force_n"][0]) > 0 else "y"
    fwd = metrics.push_response(t, f["vx"], push_start_s=start, push_end_s=end, reference=sc["command_vx_mps"],
                                band=band_mps, window_s=window_s)
    along = metrics.push_response(t, f[f"v{axis}"], push_start_s=start, push_end_s=end, band=band_mps,
                                  window_s=window_s)
    failed_after = traj.failed and traj.failure_time_s is not None and traj.failure_time_s >= start
    return {"push_start_s": start, "push_axis": axis, "force_n": float(np.linalg.norm(push["force_n"])),
            "vx_overshoot_mps": fwd["overshoot"], "vx_settling_time_s": fwd["settling_time_s"],
            "recovered_within_window": fwd["settled"] and not traj.failed,
            f"v{axis}_push_overshoot_mps": along["overshoot"], "push_axis_overshoot_mps": along["overshoot"],
            "push_axis_settling_time_s": along["settling_time_s"],
            "position_deviation_m": metrics.position_deviation(t, f[axis], push_start_s=start, window_s=window_s),
            "failed_after_push": bool(failed_after)}


def max_push_force(spec: ControllerSpec, direction: str, *, seed: int = 0, lo_n: float = 0.0, hi_n: float = 1200.0,
                   tol_n: float = 10.0, duration_push_s: float = 0.2) -> dict:
    """Largest push (N) along ``direction`` the controller survives, by bisection on the force.

    A trial survives when no failure happens between the push and its end
    (2.5 s after the push). Assumes failure is monotone in the force, which
    bisection needs; the table keeps every probe so the assumption can be checked.
    """
    check_choice("direction", direction, PUSH_DIRECTIONS)
    check_real("lo_n", lo_n, min_value=0.0)
    check_real("hi_n", hi_n, min_value=lo_n, strict_min=True)
    check_positive("tol_n", tol_n)
    probes = []

    def survives(force):
        sc = push_scenario(seed, direction, force_n=force, duration_push_s=duration_push_s, duration_s=0.0)
        traj = run_cached(spec, sc)
        start = sc.pushes[0].start_s
        ok = not (traj.failed and traj.failure_time_s is not None and traj.failure_time_s >= start)
        pre_fail = traj.failed and traj.failure_time_s is not None and traj.failure_time_s < start
        probes.append({"force_n": force, "survived": ok, "failed_before_push": pre_fail})
        return ok

    if not survives(lo_n):
        return {"direction": direction, "seed": seed, "max_force_n": np.nan, "probes": probes}
    if survives(hi_n):
        return {"direction": direction, "seed": seed, "max_force_n": hi_n, "probes": probes}
    lo, hi = lo_n, hi_n
    while hi - lo > tol_n:
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if survives(mid) else (lo, mid)
    return {"direction": direction, "seed": seed, "max_force_n": lo, "probes": probes}
