"""The largest push survived: bisection on the force, and the first failing push of a ladder."""

from __future__ import annotations

import socket
from collections.abc import Iterable, Sequence

import numpy as np
import pandas as pd

from go1study import executor as executorlib
from go1study._validate import check_choice, check_int, check_positive, check_real
from go1study.experiments import trials
from go1study.experiments.configs import MaxPushConfig
from go1study.experiments.scenarios import push_scenario
from go1study.experiments.specs import ControllerSpec
from go1study.runner import PUSH_DIRECTIONS, Scenario, Trajectory

_MAX = MaxPushConfig()  # the defaults below

def _survived_push(traj: Trajectory, start_s: float) -> tuple[bool, bool]:
    """(survived, failed before the push)."""
    t_fail = traj.failure_time_s
    if not traj.failed or t_fail is None:
        return True, False
    return (False, False) if t_fail >= start_s else (False, True)


def max_push_force(spec: ControllerSpec, direction: str, *, seed: int = 0, lo_n: float = _MAX.lo_n,
                   hi_n: float = _MAX.hi_n, tol_n: float = _MAX.tol_n,
                   duration_push_s: float = _MAX.push.duration_push_s, earliest_s: float = _MAX.push.earliest_s,
                   spread_s: float = _MAX.push.spread_s, after_push_s: float = _MAX.push.after_push_s,
                   max_probes: int = _MAX.max_probes) -> dict:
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
        traj = trials.run_cached(spec, sc)
        ok, pre = _survived_push(traj, sc.pushes[0].start_s)
        probes.append({"force_n": float(force), "survived": ok, "failed_before_push": pre,
                       "failure_time_s": traj.failure_time_s, "push_start_s": sc.pushes[0].start_s,
                       "trial_key": trials.trial_key(spec, sc)})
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


def _search(job: tuple) -> tuple[dict, list]:
    """One bisection where the executor put it; also the probes' trajectories when this worker's
    cache is not the caller's (another machine), so the caller can store them."""
    spec, direction, seed, kwargs, caller = job
    result = max_push_force(spec, direction, seed=seed, **kwargs)
    if caller == (socket.gethostname(), str(trials.trials_dir())):
        return result, []
    root = trials.trials_dir()
    return result, [(p["trial_key"], trials._read_trajectory(root / p["trial_key"], spec.label))
                    for p in result["probes"]]


def max_push_sweep(specs: Iterable[ControllerSpec], directions: Iterable[str], seeds: Iterable[int], *,
                   progress: bool = True, executor: str | executorlib.ExecutorConfig | None = None,
                   **kwargs) -> tuple[pd.DataFrame, pd.DataFrame]:
    """:func:`max_push_force` for every controller, direction and seed, the searches run by ``executor``
    (see :mod:`go1study.executor`; each search's probes run one after the other, in one worker).

    Returns:
        ``(results, probes)``: one row per (controller, direction, seed), and one row per probe trial.
    """
    caller = (socket.gethostname(), str(trials.trials_dir()))
    jobs = [(s, d, seed, kwargs, caller) for s in specs for d in directions for seed in seeds]
    root = trials.trials_dir()

    def arrived(_, value) -> None:  # probes run elsewhere: cache them here as each search arrives
        for key, traj in value[1]:
            if not trials._finished(root / key):
                trials.store(root / key, traj)

    results = executorlib.run(_search, jobs, executor=executor, on_result=arrived, progress=progress,
                              desc="bisections")
    failed = executorlib.failures(results)
    if failed:
        raise trials.TrialsFailed([(jobs[f.index][0], push_scenario(jobs[f.index][2], jobs[f.index][1]), f.error)
                                   for f in failed])
    rows, probe_rows = [], []
    for (spec, d, seed, _, _), (r, _) in zip(jobs, results):
        r = dict(r)
        probes = r.pop("probes")
        rows.append({"controller": spec.label, "policy_seed": spec.policy_seed, **r})
        probe_rows += [{"controller": spec.label, "policy_seed": spec.policy_seed, "direction": d, "seed": seed,
                        "probe": i, **p}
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
    if "policy_seed" not in probes.columns:
        probes = probes.assign(policy_seed=None)
    for (ctrl, policy_seed, d, seed), g in probes.groupby(["controller", "policy_seed", "direction", "seed"],
                                                         sort=False, dropna=False):
        failed = g.loc[~g["survived"].astype(bool), "force_n"]
        if failed.empty:
            continue
        above = g.loc[g["survived"].astype(bool) & (g["force_n"] > failed.min()), "force_n"]
        if not above.empty:
            rows.append({"controller": ctrl, "policy_seed": policy_seed, "direction": d, "seed": seed,
                         "failed_at_n": float(failed.min()),
                         "survived_at_n": float(above.max())})
    return pd.DataFrame(rows, columns=["controller", "policy_seed", "direction", "seed", "failed_at_n",
                                       "survived_at_n"])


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
        traj = trials.run_cached(spec, sc)
        ok, _ = _survived_push(traj, sc.pushes[0].start_s)
        if not ok:
            break
    return sc, traj


