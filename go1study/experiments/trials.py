"""Cached trials and sweeps.

Every trial is cached on disk by a hash of (controller spec, scenario, the source of the code that
simulates it, MuJoCo's version): a rerun skips what is done, an interrupted sweep resumes where it
stopped, and each result is written atomically. A trial folder holds ``trajectory.csv.gz`` (the
runner's tidy frame) and ``meta.json`` (config, seed, versions, failure), written last.

A batch of trials (:func:`run_many`, and :func:`sweep` on top of it) runs through
:mod:`go1study.executor`: in this process by default, or on local worker processes or a Dask
cluster (``GO1STUDY_EXECUTOR``). The cache stays the single source: this process writes each
trial as it arrives, whatever ran it. Push trials of one controller that share their walk up to
the push are simulated from one copy of that walk (:mod:`go1study.branching`), with the same result.
"""

from __future__ import annotations

import dataclasses
import functools
import hashlib
import json
import os
import tempfile
from collections.abc import Callable, Iterable
from pathlib import Path

import mujoco
import pandas as pd

import go1study
from go1study import executor as executorlib
from go1study._validate import check_choice
from go1study.branching import prefix_key, run
from go1study.experiments.specs import CONTROLLER_KINDS, ControllerSpec, make_controller
from go1study.experiments.summaries import walk_summary
from go1study.io import atomic_write_text, config_hash, config_to_dict
from go1study.paths import cache_dir
from go1study.runner import Scenario, Trajectory

#: The modules (paths under ``go1study/``) whose source decides a trial's outcome, per controller kind:
#: a change to any of them makes the cached trials of that kind stale (they are rerun, never silently
#: reused). A test traces every function a trial of each kind calls and checks that its file is listed.
TRIAL_CODE = {
    "common": ("runner.py", "branching.py", "model.py", "terrain.py", "controllers.py", "io.py", "_validate.py", "experiments/specs.py"),
    "mpc": ("planner/__init__.py", "planner/splines.py", "planner/config.py", "planner/sampler.py",
            "planner/controller.py", "costs.py", "gait.py"),
    "ppo": ("rl.py", "env.py", "gait.py", "randomization.py"),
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
    if _finished(folder):
        traj = _read_trajectory(folder, spec.label)
        traj.meta["cached"] = True
        return traj
    traj = run(make_controller(spec), scenario, share=_share(spec), progress=progress)
    traj.meta.update(label=spec.label, trial_key=key, controller_spec=config_to_dict(spec))
    store(folder, traj)
    return traj


def _finished(folder: Path) -> bool:
    return (folder / "trajectory.csv.gz").is_file() and (folder / "meta.json").is_file()


def store(folder: Path, traj: Trajectory) -> None:
    """Write one finished trial to its cache folder, atomically (``meta.json`` last marks it done)."""
    folder.mkdir(parents=True, exist_ok=True)
    _atomic_write_gzip_csv(folder / "trajectory.csv.gz", traj.frame)
    atomic_write_text(folder / "meta.json", json.dumps(traj.meta, indent=2, default=str))
    traj.meta["cached"] = False


class TrialsFailed(RuntimeError):
    """Some trials of a batch raised or lost their worker; every other trial finished and is cached."""

    def __init__(self, failures: list[tuple[ControllerSpec, Scenario, str]]):
        self.failures = failures
        lines = [f"{spec.label}, seed {sc.seed}: {err.strip().splitlines()[-1] if err.strip() else '?'}"
                 for spec, sc, err in failures]
        super().__init__(f"{len(failures)} trial(s) failed (the others are cached; a rerun retries only "
                         f"these): " + "; ".join(lines))


def simulate(job: tuple[ControllerSpec, Scenario, str]) -> Trajectory:
    """Run one trial ``(spec, scenario, trial_key)`` where the executor put it; nothing is written.

    An MPC planner without a thread count gets the worker's share of the cores
    (:func:`go1study.executor.rollout_threads`); its plans do not depend on it.
    """
    spec, scenario, key = job
    traj = run(make_controller(_run_spec(spec)), scenario, share=_share(spec))
    traj.meta.update(label=spec.label, trial_key=key, controller_spec=config_to_dict(spec))
    if os.environ.get(executorlib.THREADS_ENV) and spec.kind == "mpc":
        release(spec)  # a worker serves many planners: free this one's threads
    return traj


def _share(spec: ControllerSpec) -> str:
    """What names a controller to :func:`go1study.branching.run`: trials of one spec share walks
    (its rollout thread count does not change a plan)."""
    return json.dumps(spec.cache_key(), sort_keys=True, default=str)


def _run_spec(spec: ControllerSpec) -> ControllerSpec:
    if spec.kind == "mpc" and spec.planner.nthread is None:
        return dataclasses.replace(spec, planner=dataclasses.replace(spec.planner,
                                                                     nthread=executorlib.rollout_threads()))
    return spec


def release(spec: ControllerSpec) -> None:
    """Close the MPC planner that :func:`simulate` built here for ``spec``, freeing its threads (if any)."""
    from go1study.experiments import specs as specslib

    rs = _run_spec(spec)
    key = _share(rs) + str(rs.planner.nthread if rs.planner else "")
    controller = specslib._CONTROLLERS.pop(key, None)  # the key make_controller files it under
    if controller is not None and hasattr(controller, "close"):
        controller.close()


def run_many(pairs: Iterable[tuple[ControllerSpec, Scenario]], *, root: Path | None = None,
             executor: str | executorlib.ExecutorConfig | None = None, progress: bool = False,
             desc: str = "trials") -> list[Trajectory]:
    """Run a batch of independent trials (cached) on the chosen executor, one trajectory per pair.

    Finished trials are loaded; the others run through :func:`go1study.executor.run` and are written
    to the cache here as each arrives, so an interrupted batch resumes where it stopped. A trial
    that raises or whose worker dies costs only itself: the others finish and are cached, then
    :class:`TrialsFailed` names it.

    Args:
        pairs: ``(spec, scenario)`` per trial; a trial listed twice runs once.
        root: the cache folder (default :func:`trials_dir`).
        executor: where to run (see :mod:`go1study.executor`; default ``GO1STUDY_EXECUTOR``'s).
        progress: a tqdm bar that counts trials as they finish.
        desc: the bar's label.
    """
    pairs = list(pairs)
    root = Path(root or trials_dir())
    out: list = [None] * len(pairs)
    jobs: list[tuple[ControllerSpec, Scenario, str]] = []
    where: dict[str, list[int]] = {}
    for i, (spec, sc) in enumerate(pairs):
        if not isinstance(spec, ControllerSpec) or not isinstance(sc, Scenario):
            raise TypeError(f"pairs[{i}] must be (ControllerSpec, Scenario), got {(spec, sc)!r}")
        key = trial_key(spec, sc)
        if key in where:
            where[key].append(i)
        elif _finished(root / key):
            out[i] = _read_trajectory(root / key, spec.label)
            out[i].meta["cached"] = True
        else:
            where[key] = [i]
            jobs.append((spec, sc, key))

    jobs = _by_shared_walk(jobs)

    def arrived(j: int, traj: Trajectory) -> None:
        key = jobs[j][2]
        store(root / key, traj)
        for i in where[key]:
            out[i] = Trajectory(frame=traj.frame, meta={**traj.meta, "label": pairs[i][0].label})

    cached = len(pairs) - sum(len(v) for v in where.values())
    results = executorlib.run(simulate, jobs, executor=executor, on_result=arrived, progress=progress,
                              desc=f"{desc} ({cached} cached)" if cached else desc)
    failed = executorlib.failures(results)
    if failed:
        raise TrialsFailed([(jobs[f.index][0], jobs[f.index][1], f.error) for f in failed])
    return out



def _by_shared_walk(jobs: list) -> list:
    """``jobs`` reordered so that trials that share their walk to the push run one after another
    (:mod:`go1study.branching`: a worker then walks there once), each group where its first trial was."""
    groups: dict = {}
    for i, job in enumerate(jobs):
        groups.setdefault(prefix_key(_share(job[0]), job[1]) or i, []).append(job)
    return [job for group in groups.values() for job in group]


def progress_bar(items, **kw):
    """A tqdm bar (the notebook widget where ipywidgets exists, text otherwise, without a warning)."""
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        from tqdm.auto import tqdm

        return tqdm(items, **kw)


def trial_row(spec: ControllerSpec, scenario: Scenario, traj: Trajectory) -> dict:
    """The columns every per-trial table starts with: who, what, and how it went."""
    return {"controller": spec.label, "policy_seed": spec.policy_seed, "seed": scenario.seed,
            "scene": scenario.scene.name,
            "duration_s": scenario.duration_s, "failed": traj.failed, "failure_time_s": traj.failure_time_s,
            "failure_reason": traj.failure_reason, "realtime_factor": traj.meta["realtime_factor"],
            "trial_key": trial_key(spec, scenario)}


def sweep(specs: Iterable[ControllerSpec], scenarios: Iterable[Scenario], *, progress: bool = True,
          summarize: Callable[[Trajectory], dict] | None = None,
          keep: list | None = None, executor: str | executorlib.ExecutorConfig | None = None) -> pd.DataFrame:
    """Run every (controller, scenario) pair (cached, through :func:`run_many`) and return one summary
    row per trial.

    Args:
        specs: the controllers.
        scenarios: the trials, run for every controller.
        progress: a tqdm bar over trials.
        summarize: ``traj -> dict`` of numbers (default :func:`~go1study.experiments.summaries.walk_summary`),
            evaluated in this process.
        keep: a list that receives every :class:`~go1study.runner.Trajectory`, for plots.
            Trajectories are not kept otherwise (a long sweep would hold them all).
        executor: where the trials run (see :mod:`go1study.executor`).
    """
    specs, scenarios = list(specs), list(scenarios)
    pairs = [(s, sc) for s in specs for sc in scenarios]
    trajectories = run_many(pairs, executor=executor, progress=progress)
    rows = []
    for (spec, sc), traj in zip(pairs, trajectories):
        row = trial_row(spec, sc, traj)
        row.update((summarize or walk_summary)(traj))
        rows.append(row)
        if keep is not None:
            keep.append(traj)
    return pd.DataFrame(rows)

