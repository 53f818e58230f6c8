"""How reliably the MPC walks, and how that depends on its compute.

Every trial goes through :func:`go1study.runner.run` with the planner recording its
replans, so each fall is classified by :mod:`go1study.falls`. The conditions are the
study's: long flat walks, the paper's four 150 N pushes, and 20 s walks on slippery
and uneven ground (the uneven heightfield of a trial is drawn from its seed, so the
evaluation seeds 100+ walk on fields no tuning run saw). Trials are cached one file
each, keyed by the planner, the trial and the source they ran with, and written
atomically: an interrupted sweep resumes and loses no finished trial.

``python -m go1study.reliability bars`` writes ``data/results/mpc_reliability.csv`` (the study
planner on the evaluation seeds) and ``python -m go1study.reliability curve`` writes
``data/ablations/mpc_compute.csv`` (the compute curve on tuning seeds); ``... feet`` writes
``data/ablations/mpc_push_feet.csv`` (the feet on the ground where each push meets the walk).
Their summaries are in :mod:`go1study.reliability_report`.
"""

from __future__ import annotations

import argparse
import ast
import dataclasses
import hashlib
import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from go1study import falls, fastmode, metrics
from go1study import model as go1
from go1study import planner as plannerlib
from go1study import runner
from go1study._validate import check_choice, check_int, check_positive
from go1study.io import atomic_write_text, config_hash, config_to_dict
from go1study.paths import cache_dir

CONDITIONS = ("flat_60s", "push_+x", "push_-x", "push_+y", "push_-y", "slippery_20s", "uneven_20s")
PUSH_CONDITIONS = CONDITIONS[1:5]


@dataclass(frozen=True)
class ReliabilityConfig:
    """The trials of the reliability study. Presets: :meth:`paper` (full) and :meth:`fast`."""

    walk_s: float = 60.0
    """Length of the flat walks (s): long enough to see the falls that come after 20-50 s."""
    terrain_s: float = 20.0
    """Length of the slippery and uneven walks (s)."""
    force_n: float = 150.0
    """Push magnitude (N), for 0.2 s at the trunk: the paper's recovery test."""
    push_earliest_s: float = 4.0
    """The push starts uniformly in ``[push_earliest_s, push_earliest_s + push_spread_s]``, from the seed."""
    push_spread_s: float = 2.0
    """Spread of the push start (s)."""
    after_push_s: float = 3.0
    """Simulated time watched after the push ends (s)."""
    command_vx_mps: float = 0.5
    """Commanded forward speed (m/s)."""
    settle_after_s: float = 2.0
    """Mean vx is taken after this start-up time (s)."""
    back_band_mps: float = 0.1
    """A push is met when vx is back within this band of the command ..."""
    back_within_s: float = 2.0
    """... within this time after the push ends (s)."""

    def __post_init__(self):
        for name in ("walk_s", "terrain_s", "force_n", "after_push_s", "back_band_mps", "back_within_s"):
            check_positive(f"ReliabilityConfig.{name}", getattr(self, name))

    @classmethod
    def paper(cls) -> "ReliabilityConfig":
        """The bars' trials: 60 s flat walks, 20 s terrain walks, pushes watched for 3 s."""
        return cls()

    @classmethod
    def fast(cls) -> "ReliabilityConfig":
        """The same trials, seconds long (for tests and fast mode)."""
        return cls(walk_s=1.5, terrain_s=1.0, push_earliest_s=0.8, push_spread_s=0.2, after_push_s=0.6,
                   settle_after_s=0.5, back_within_s=0.5)


def default_config() -> ReliabilityConfig:
    return fastmode.pick(ReliabilityConfig.paper(), ReliabilityConfig.fast())


def push_start_s(seed: int, cfg: ReliabilityConfig) -> float:
    """The seed's push start (s): the study's push time (``experiments.push_time``) in this window."""
    from go1study.experiments.scenarios import push_time

    return push_time(seed, earliest_s=cfg.push_earliest_s, spread_s=cfg.push_spread_s)


def scenario(condition: str, seed: int, cfg: ReliabilityConfig | None = None) -> runner.Scenario:
    """The :class:`~go1study.runner.Scenario` of one trial of ``condition``."""
    cfg = default_config() if cfg is None else cfg
    check_choice("condition", condition, CONDITIONS)
    check_int("seed", seed, min_value=0)
    common = dict(command_vx_mps=cfg.command_vx_mps, seed=seed, log_dt_s=0.01)
    if condition == "flat_60s":
        return runner.Scenario(scene=go1.scene("flat"), duration_s=cfg.walk_s, **common)
    if condition == "slippery_20s":
        return runner.Scenario(scene=go1.scene("slippery"), duration_s=cfg.terrain_s, **common)
    if condition == "uneven_20s":
        return runner.Scenario(scene=go1.scene("uneven", terrain_seed=seed), duration_s=cfg.terrain_s, **common)
    start = push_start_s(seed, cfg)
    push = runner.push_along(condition.removeprefix("push_"), force_n=cfg.force_n, start_s=start)
    push = dataclasses.replace(push, force_n=tuple(f + 0.0 for f in push.force_n))
    return runner.Scenario(scene=go1.scene("flat"), duration_s=round(push.end_s + cfg.after_push_s, 6),
                           pushes=(push,), **common)


# ----------------------------------------------------------------------------------------
# One trial
# ----------------------------------------------------------------------------------------
@dataclass
class RecordedTrial:
    """A trial with what the planner saw: the trajectory, the planner's records and their analyses
    (plan log, replay on the planning model, leg contacts) and, if it fell, the fall."""

    scenario: runner.Scenario
    records: dict
    trajectory: runner.Trajectory
    plan_log: pd.DataFrame | None
    replay: pd.DataFrame | None
    leg_contact: pd.DataFrame | None
    fall: dict | None
    cause: str | None


def recorded_trial(planner_cfg: plannerlib.PlannerConfig, condition: str, seed: int,
                   cfg: ReliabilityConfig | None = None, *, stop_on_failure: bool = False) -> RecordedTrial:
    """Run one trial with the planner recording, and analyse its fall (:mod:`go1study.falls`)."""
    cfg = default_config() if cfg is None else cfg
    sc = dataclasses.replace(scenario(condition, seed, cfg), stop_on_failure=stop_on_failure)
    controller = plannerlib.MPCController(planner_cfg, record=True)
    try:
        traj = runner.run(controller, sc)
        records = controller.recorder.arrays()
        sampler = controller.planner
        log = replay = None
        if len(records["time"]) > planner_cfg.horizon_steps:
            log = falls.plan_log(records, planner_cfg.cost, horizon_steps=planner_cfg.horizon_steps,
                                 model_cfg=sampler.model_cfg, layout=sampler.layout,
                                 step_ratio=planner_cfg.replan_period_s / planner_cfg.planning_timestep_s)
            replay = falls.replay_error(records, sampler.model, horizon_steps=planner_cfg.horizon_steps, every=5)
        sim_model = go1.make_model(sc.scene, sc.model)
        leg_contact = pd.DataFrame({"t": records["time"], "leg_contact": falls.leg_contacts(records, sim_model)})
    finally:
        controller.close()
    features = falls.fall_features(traj.frame, traj.meta, log, replay=replay, leg_contact=leg_contact)
    return RecordedTrial(sc, records, traj, log, replay, leg_contact, features,
                         falls.classify(features) if features else None)


def trial_row(label: str, planner_cfg: plannerlib.PlannerConfig, condition: str, seed: int,
              cfg: ReliabilityConfig | None = None) -> dict:
    """Run one trial and summarize it as a row (see :data:`COLUMNS`). A trial ends at its first
    fall: the fall is what the row records, and the rest would cost compute for nothing."""
    cfg = default_config() if cfg is None else cfg
    rec = recorded_trial(planner_cfg, condition, seed, cfg, stop_on_failure=True)
    row = summarize(label, planner_cfg, condition, seed, rec.trajectory, cfg, fall_cause=rec.cause)
    if rec.replay is not None and len(rec.replay):
        row["replay_tilt_error_median_rad"] = float(rec.replay["replay_tilt_error_rad"].median())
        row["replay_tilt_error_p90_rad"] = float(rec.replay["replay_tilt_error_rad"].quantile(0.9))
    row["leg_contact_fraction"] = float(rec.leg_contact["leg_contact"].mean()) if len(rec.leg_contact) else np.nan
    for k, v in (rec.fall or {}).items():
        if k in FALL_FEATURES:
            row[f"fall_{k}"] = v
    return row


#: The fall features kept in a trial's row (``fall_<name>``), from which :func:`go1study.falls.classify`
#: gives the cause whenever a table is assembled.
FALL_FEATURES = ("failure_reason", "geom_body", "heading_change_deg", "roll_rad", "pitch_rad", "hind_stance",
                 "front_stance", "warning_lead_s", "peak_predicted_cost_ratio", "incurred_over_predicted",
                 "peak_replay_tilt_rad", "leg_contact_before_fall")


def trial_outcome(traj: runner.Trajectory, condition: str, cfg: ReliabilityConfig) -> dict:
    """What the bars ask of one trial, whichever controller ran it: the fall, tracking after the
    start-up, heading and lateral drift over the trial, and for a push whether vx came back within
    ``back_band_mps`` of the command within ``back_within_s`` after the push ends (and stayed)."""
    check_choice("condition", condition, CONDITIONS)
    f = traj.frame
    after = f[f["t"] >= cfg.settle_after_s]
    yaw = np.unwrap(f["yaw"].to_numpy()) if len(f) else np.array([np.nan])
    row = {"failed": traj.failed, "failure_time_s": traj.failure_time_s, "failure_reason": traj.failure_reason,
           "mean_vx_mps": float(after["vx"].mean()) if len(after) else np.nan,
           "vx_rms_error_mps": float(np.sqrt(np.mean((after["vx"] - cfg.command_vx_mps) ** 2)))
           if len(after) else np.nan,
           "vy_variance": float(after["vy"].var()) if len(after) > 1 else np.nan,
           "heading_drift_deg": float(np.degrees(yaw[-1] - yaw[0])),
           "lateral_drift_m": float(f["y"].iloc[-1] - f["y"].iloc[0]) if len(f) else np.nan,
           "push_start_s": np.nan, "settling_time_s": np.nan, "met_push_bar": np.nan}
    if condition in PUSH_CONDITIONS:
        pushes = traj.meta["scenario"].get("pushes") or []
        row.update(push_start_s=pushes[0]["start_s"] if pushes else np.nan, settling_time_s=np.inf,
                   met_push_bar=False)
        if pushes and len(f) and f["t"].iloc[-1] > pushes[0]["start_s"] + pushes[0]["duration_s"] + 0.05:
            p = pushes[0]
            end = p["start_s"] + p["duration_s"]
            resp = metrics.push_response(f["t"].to_numpy(), f["vx"].to_numpy(), push_start_s=p["start_s"],
                                         push_end_s=end, reference=cfg.command_vx_mps, band=cfg.back_band_mps,
                                         window_s=min(cfg.after_push_s, f["t"].iloc[-1] - end))
            back = bool(resp["settled"]) and resp["settling_time_s"] <= cfg.back_within_s
            row.update(settling_time_s=resp["settling_time_s"], met_push_bar=bool(back and not traj.failed))
    return row


def summarize(label: str, planner_cfg: plannerlib.PlannerConfig, condition: str, seed: int,
              traj: runner.Trajectory, cfg: ReliabilityConfig, *, fall_cause: str | None = None) -> dict:
    """The row of a finished trial: :func:`trial_outcome` and the planner's compute."""
    return {"planner": label, "condition": condition, "seed": seed, "duration_s": float(traj.meta["sim_time_s"]),
            "fall_cause": fall_cause, **trial_outcome(traj, condition, cfg),
            "realtime_factor": float(traj.meta["realtime_factor"]),
            "n_samples": planner_cfg.n_samples, "iterations": planner_cfg.iterations,
            "horizon_s": planner_cfg.horizon_s, "replan_period_s": planner_cfg.replan_period_s,
            "rollouts_per_s": planner_cfg.rollouts_per_replan / planner_cfg.replan_period_s,
            "planning_steps_per_s": planner_cfg.planning_steps_per_s, "nthread": planner_cfg.threads}


COLUMNS = ("planner", "condition", "seed", "duration_s", "failed", "failure_time_s", "failure_reason",
           "fall_cause", "mean_vx_mps", "vx_rms_error_mps", "vy_variance", "realtime_factor", "n_samples",
           "iterations", "horizon_s", "replan_period_s", "rollouts_per_s", "planning_steps_per_s", "nthread",
           "push_start_s", "settling_time_s", "met_push_bar", "heading_drift_deg", "lateral_drift_m",
           "replay_tilt_error_median_rad",
           "replay_tilt_error_p90_rad", "leg_contact_fraction") + tuple(f"fall_{k}" for k in FALL_FEATURES)


# ----------------------------------------------------------------------------------------
# Cached sweeps
# ----------------------------------------------------------------------------------------
#: The source a trial runs, as module -> top-level names left out ("-") or the only ones kept ("+").
#: Preset builders are left out: they only make configs, and the config is part of the key.
_TRIAL_SOURCES = {
    "planner/splines.py": ("-", set()),
    "planner/config.py": ("-", {"paper", "tuned", "refined", "fast", "oneround", "study", "with_refinement",
                                 "PRESETS", "CALF_CLEARANCE_WEIGHT", "VELOCITY_INTEGRAL_GAIN",
                                 "STUDY_VELOCITY_WEIGHT"}),
    "planner/sampler.py": ("-", set()),
    "planner/controller.py": ("-", set()),
    "costs.py": ("-", {"paper_task", "walking", "COSTS"}),
    "model.py": ("-", set()),
    "terrain.py": ("-", set()),
    "runner.py": ("-", set()),
    "gait.py": ("-", set()),
    "metrics.py": ("-", set()),
    "falls.py": ("-", {"plot_fall", "classify", "RULES"}),
    "reliability.py": ("+", {"ReliabilityConfig", "push_start_s", "scenario", "RecordedTrial", "recorded_trial",
                             "trial_row", "trial_outcome", "summarize", "PUSH_CONDITIONS", "CONDITIONS",
                             "FALL_FEATURES"}),
}


def _definition_name(node) -> str | None:
    if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
        return node.name
    if isinstance(node, ast.Assign) and len(node.targets) == 1 and isinstance(node.targets[0], ast.Name):
        return node.targets[0].id
    if isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name):
        return node.target.id
    return None


def _strip_docstrings(tree: ast.AST) -> None:
    for node in ast.walk(tree):
        body = getattr(node, "body", None)
        if isinstance(body, list) and body and isinstance(body[0], ast.Expr) and isinstance(
                getattr(body[0], "value", None), ast.Constant) and isinstance(body[0].value.value, str):
            node.body = body[1:] or [ast.Pass()]


def code_fingerprint(sources: dict | None = None) -> str:
    """A hash of the source a trial runs and MuJoCo's version, docstrings and comments left out
    (they change no result). ``sources`` maps a file to ``("-", names to leave out)`` or
    ``("+", the only names to keep)``; default :data:`_TRIAL_SOURCES` of the package."""
    import mujoco

    pkg = Path(__file__).parent
    sources = _TRIAL_SOURCES if sources is None else sources
    h = hashlib.sha256()
    for name, (mode, names) in sources.items():
        tree = ast.parse((pkg / name if not Path(name).is_absolute() else Path(name)).read_text())
        _strip_docstrings(tree)
        kept = [n for n in tree.body if (_definition_name(n) in names) == (mode == "+")]
        h.update(name.encode())
        h.update(ast.dump(ast.Module(body=kept, type_ignores=[])).encode())
    h.update(mujoco.__version__.encode())
    return h.hexdigest()[:12]


_FINGERPRINT: str | None = None


def _fingerprint() -> str:
    global _FINGERPRINT
    if _FINGERPRINT is None:
        _FINGERPRINT = code_fingerprint()
    return _FINGERPRINT


def trial_key(planner_cfg: plannerlib.PlannerConfig, condition: str, seed: int, cfg: ReliabilityConfig) -> str:
    # The thread count changes no outcome (planning is in simulated time), only the speed.
    planner_dict = config_to_dict(dataclasses.replace(planner_cfg, nthread=None))
    return config_hash({"planner": planner_dict, "condition": condition, "seed": seed,
                        "trials": config_to_dict(cfg), "code": _fingerprint()}, length=16)


def trials_dir() -> Path:
    return cache_dir() / "reliability"


def with_rollout_threads(planner_cfg: plannerlib.PlannerConfig) -> plannerlib.PlannerConfig:
    """``planner_cfg`` with its thread count set where it is None: the executor's share of the
    cores for one worker's rollouts."""
    if planner_cfg.nthread is not None:
        return planner_cfg
    from go1study import executor

    return dataclasses.replace(planner_cfg, nthread=executor.rollout_threads())


def _run_job(job: tuple) -> dict:
    """One trial of :func:`sweep` (module level, so that process back-ends can pickle it)."""
    label, planner_cfg, condition, seed, cfg = job
    return trial_row(label, with_rollout_threads(planner_cfg), condition, seed, cfg)


def sweep(planners: dict[str, plannerlib.PlannerConfig], conditions=CONDITIONS, seeds=(100,), *,
          cfg: ReliabilityConfig | None = None, progress: bool = True, root: Path | None = None,
          executor=None, cached_only: bool = False) -> pd.DataFrame:
    """Every (planner, condition, seed) trial, one row each, from the cache where already run.

    Args:
        planners: label -> planner config.
        conditions: any of :data:`CONDITIONS`.
        seeds: trial seeds (the study's evaluation seeds are 100 and up).
        cfg: the trials' settings (default: :meth:`ReliabilityConfig.paper`, or ``fast`` in fast mode).
        progress: a tqdm bar counting trials as they finish.
        root: cache folder (default ``.cache/<mode>/reliability``).
        executor: where the missing trials run (:func:`go1study.executor.run`; default
            ``GO1STUDY_EXECUTOR``, else in this process). Each is cached as it finishes.
        cached_only: run nothing; the table holds the trials already cached (a sweep still running
            elsewhere, or one cut short).
    """
    from go1study import executor as executorlib

    cfg = default_config() if cfg is None else cfg
    for c in conditions:
        check_choice("condition", c, CONDITIONS)
    root = trials_dir() if root is None else Path(root)
    root.mkdir(parents=True, exist_ok=True)
    jobs = [(label, p, c, s) for label, p in planners.items() for c in conditions for s in seeds]
    paths = [root / f"{trial_key(p, c, s, cfg)}.json" for _, p, c, s in jobs]
    rows: list = [None] * len(jobs)
    missing = []
    for i, path in enumerate(paths):
        if path.exists():
            rows[i] = json.loads(path.read_text())
        else:
            missing.append(i)

    def store(k: int, row: dict) -> None:
        i = missing[k]
        atomic_write_text(paths[i], json.dumps(row, default=_json_default))
        rows[i] = row

    if cached_only:
        missing = []
    results = executorlib.run(_run_job, [(*jobs[i], cfg) for i in missing], executor=executor, on_result=store,
                              progress=progress and bool(missing), desc="MPC reliability trials")
    lost = executorlib.failures(results)
    if lost:
        what = "; ".join(f"{jobs[missing[f.index]][0]} {jobs[missing[f.index]][2]} seed "
                         f"{jobs[missing[f.index]][3]}: {f.error.strip().splitlines()[-1]}" for f in lost)
        raise RuntimeError(f"{len(lost)} of {len(missing)} trials did not finish ({what}); the others are "
                           f"cached in {root}: run again to retry only these")
    kept = [(label, row) for (label, *_), row in zip(jobs, rows) if row is not None]
    for label, row in kept:
        row["planner"] = label
    table = pd.DataFrame([row for _, row in kept], columns=list(COLUMNS))
    table["fall_cause"] = classify_falls(table)
    return table


def classify_falls(table: pd.DataFrame) -> pd.Series:
    """Each row's fall cause from its stored ``fall_*`` features (None where it did not fall), with
    today's :func:`go1study.falls.classify`: changing the rules needs no rerun."""
    causes = []
    for _, r in table.iterrows():
        if not bool(r["failed"]):
            causes.append(None)
            continue
        feats = {k: r.get(f"fall_{k}") for k in FALL_FEATURES}
        feats = {k: (None if isinstance(v, float) and np.isnan(v) else v) for k, v in feats.items()}
        feats["failure_reason"] = feats.get("failure_reason") or r.get("failure_reason")
        causes.append(falls.classify({k: v for k, v in feats.items() if v is not None}))
    return pd.Series(causes, index=table.index, dtype=object)


def _json_default(x):
    if isinstance(x, (np.floating, np.integer, np.bool_)):
        return x.item()
    raise TypeError(f"not JSON serializable: {x!r}")


# ----------------------------------------------------------------------------------------
# Command line
# ----------------------------------------------------------------------------------------
def curve_seed_range(first: int, last: int) -> tuple[int, ...]:
    """Tuning seeds ``first`` to ``last`` (both included) for the compute curve, within 1-99 (the
    curve's seeds start at 1)."""
    from go1study import seeds as seedlib

    last = check_int("--seeds", last, min_value=1, max_value=len(seedlib.TUNING_SEEDS) - 1)
    first = check_int("--first-seed", first, min_value=1, max_value=last)
    return tuple(s for s in seedlib.tuning_seeds(last + 1) if s >= first)


def main(argv=None) -> None:
    """``python -m go1study.reliability {bars,curve}``: run a reliability sweep and write its table."""
    from go1study import experiments, seeds as seedlib
    from go1study.reliability_report import bars, compute_curve, curve_planners, falls_by_condition, CURVE_SEEDS, \
        CURVE_CONDITIONS, curve_meta, merge_bars_rows, merge_curve_rows, write_compute_table

    p = argparse.ArgumentParser(prog="python -m go1study.reliability", description=main.__doc__)
    p.add_argument("what", choices=("bars", "curve", "feet"),
                   help="bars: the study planner on the evaluation seeds -> data/results/mpc_reliability.csv; "
                        "curve: the compute curve on tuning seeds -> data/ablations/mpc_compute.csv; "
                        "feet: the feet on the ground at each push's start of curve planners (default: the study's, "
                        "on the evaluation seeds too), tuning seeds 1 to --seeds -> data/ablations/mpc_push_feet.csv")
    p.add_argument("--planners", default=None,
                   help=f"bars: comma-separated presets of go1study.planner ({', '.join(plannerlib.PRESETS)}; "
                        "default: study); "
                        "curve: comma-separated planners of reliability_report.curve_planners, whose rows "
                        "replace theirs in the committed table (default: every one)")
    p.add_argument("--conditions", default=None, help="comma-separated conditions (default: bars all, curve those of "
                                                              "reliability_report.CURVE_CONDITIONS)")
    p.add_argument("--seeds", type=int, default=None, help="bars: how many evaluation seeds (default: the study's); "
                                                           "curve: tuning seeds 1 to N (default: CURVE_SEEDS)")
    p.add_argument("--first-seed", type=int, default=1, help="curve: start the tuning seeds at this one instead of 1 "
                                                             "(with --seeds N: seeds FIRST to N)")
    p.add_argument("--threads", type=int, default=None, help="rollout threads (default: every core)")
    p.add_argument("--cached-only", action="store_true", help="run nothing: write the table of the trials cached")
    args = p.parse_args(argv)
    cfg = default_config()
    if args.what == "feet":
        from go1study.reliability_report import PUSH_FEET_PLANNER, write_push_feet

        every = curve_planners()
        names = [n for n in (args.planners or PUSH_FEET_PLANNER).split(",") if n]
        for n in names:
            check_choice("--planners", n, every)
        table, path = write_push_feet({n: dataclasses.replace(every[n], nthread=args.threads) for n in names},
                                      curve_seed_range(args.first_seed, args.seeds or 99), cfg)
        print(table.groupby(["planner", "feet_down"]).size().unstack(fill_value=0).to_string())
        print(f"wrote {path}")
        return
    if args.what == "curve":
        conditions = args.conditions.split(",") if args.conditions else list(CURVE_CONDITIONS)
        every = curve_planners()
        names = list(every) if args.planners is None else [n for n in args.planners.split(",") if n]
        for n in names:
            check_choice("--planners", n, every)
        planners = {n: dataclasses.replace(every[n], nthread=args.threads) for n in names}
        curve_seeds = CURVE_SEEDS if args.seeds is None and args.first_seed == 1 else \
            curve_seed_range(args.first_seed, max(CURVE_SEEDS) if args.seeds is None else args.seeds)
        table = sweep(planners, conditions, curve_seeds, cfg=cfg, cached_only=args.cached_only)
        partial = len(names) < len(every) or tuple(curve_seeds) != tuple(CURVE_SEEDS)
        extra = curve_meta(planners, cfg, partial)
        if partial:
            table = merge_curve_rows(table)
        path = write_compute_table(table, extra=extra)
        print(compute_curve(table).to_string(index=False))
    else:
        names = [n for n in (args.planners or "study").split(",") if n]
        for n in names:
            check_choice("--planners", n, plannerlib.PRESETS)
        conditions = (args.conditions or ",".join(CONDITIONS)).split(",")
        planners = {n: dataclasses.replace(plannerlib.PRESETS[n](), nthread=args.threads) for n in names}
        eval_seeds = seedlib.evaluation_seeds(args.seeds)
        table = sweep(planners, conditions, eval_seeds, cfg=cfg, cached_only=args.cached_only)
        expected = len(planners) * len(conditions) * len(eval_seeds)
        if len(table) < expected:
            print(f"{len(table)} of {expected} trials are cached: "
                  "the table is not written (run without --cached-only to run the others)")
            return
        table, extra = merge_bars_rows(seedlib.check_evaluation_seeds(table), planners)
        path = experiments.write_results("mpc_reliability", table, config=cfg, extra=extra)
        for n in names:
            print(bars(table, n, cfg).to_string(index=False))
    print(falls_by_condition(table).to_string(index=False))
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
