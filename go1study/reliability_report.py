"""The MPC reliability study's summaries: falls by condition, the bars, the compute curve and
its planners and table, and three diagnostics (planning-model errors, MuJoCo MPC's compute, the
feet on the ground where each push meets the walk).

The trials themselves are :mod:`go1study.reliability`'s.
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np
import pandas as pd

from go1study import falls, fastmode, runner, stats
from go1study import seeds as seedlib
from go1study import model as go1
from go1study import planner as plannerlib
from go1study._validate import check_choice, check_int
from go1study.io import atomic_write_text, config_to_dict
from go1study.paths import DATA_DIR
from go1study.planner.curve import RAIBERT_GAIN_S, STANCE_WIDTH_WEIGHT, curve_planners  # noqa: F401
from go1study.reliability import PUSH_CONDITIONS, RecordedTrial, ReliabilityConfig, default_config


# ----------------------------------------------------------------------------------------
# Summaries
# ----------------------------------------------------------------------------------------
def falls_by_condition(table: pd.DataFrame) -> pd.DataFrame:
    """Falls as k of n per planner and condition, with the causes counted."""
    g = table.groupby(["planner", "condition"], sort=False)
    out = g.agg(n=("failed", "size"), falls=("failed", "sum"), mean_vx_mps=("mean_vx_mps", "mean"),
                realtime_factor=("realtime_factor", "median")).reset_index()
    out["falls_k_of_n"] = [f"{int(k)} of {int(n)}" for k, n in zip(out["falls"], out["n"])]
    causes = (table[table["failed"]].groupby(["planner", "condition"])["fall_cause"]
              .agg(lambda s: ", ".join(f"{k} {v}" for k, v in s.value_counts().items())))
    out["causes"] = [causes.get((p, c), "") for p, c in zip(out["planner"], out["condition"])]
    return out


def bars(table: pd.DataFrame, planner: str, cfg: ReliabilityConfig | None = None) -> pd.DataFrame:
    """The reliability bars for one planner: what each measured, and whether it is met."""
    cfg = default_config() if cfg is None else cfg
    t = table[table["planner"] == planner]
    walks = t[t["condition"] == "flat_60s"]
    pushes = t[t["condition"].isin(PUSH_CONDITIONS)]
    rows = []
    if len(walks):
        vx = walks.loc[~walks["failed"], "mean_vx_mps"]
        ok_vx = bool(len(vx) and (abs(vx - cfg.command_vx_mps) <= 0.05).all())
        rows.append({"bar": f"{len(walks)} flat walks of {cfg.walk_s:g} s: no fall, mean vx within 0.5 ± 0.05 m/s",
                     "measured": f"{int(walks['failed'].sum())} of {len(walks)} fell; vx "
                                 f"{vx.min():.3f}-{vx.max():.3f} m/s" if len(vx) else "all fell",
                     "met": bool(not walks["failed"].any() and ok_vx)})
    if len(pushes):
        k, n = int(pushes["failed"].sum()), len(pushes)
        met = int(pushes["met_push_bar"].fillna(False).astype(bool).sum())
        rows.append({"bar": f"{n} pushes of {cfg.force_n:g} N: at most {n // 40 or 1} fall",
                     "measured": f"{k} of {n} fell", "met": k <= max(1, n // 40)})
        need = int(np.ceil(n * 38 / 40))
        rows.append({"bar": f"vx back within {cfg.back_band_mps} m/s within {cfg.back_within_s:g} s in >= {need}",
                     "measured": f"{met} of {n}", "met": met >= need})
    for c in ("slippery_20s", "uneven_20s"):
        w = t[t["condition"] == c]
        if len(w):
            rows.append({"bar": f"{c}: reported (goal: no fall)",
                         "measured": f"{int(w['failed'].sum())} of {len(w)} fell", "met": np.nan})
    return pd.DataFrame(rows)


def _pushes(table: pd.DataFrame, planner: str, conditions) -> pd.DataFrame:
    """``planner``'s rows of ``table`` in the push ``conditions`` (each checked)."""
    for c in conditions:
        check_choice("conditions", c, PUSH_CONDITIONS)
    return table[(table["planner"] == planner) & table["condition"].isin(conditions)]


def _k_of_n(group: pd.DataFrame) -> dict:
    """A group's falls as k of n, their share and its Wilson interval."""
    k, n = int(group["failed"].sum()), len(group)
    _, lo, hi = stats.proportion_ci(k, n)
    return {"falls_k_of_n": stats.fmt_k_of_n(k, n), "fell": k / n, "ci_low": lo, "ci_high": hi}


def push_falls(table: pd.DataFrame, planner: str, conditions=PUSH_CONDITIONS) -> tuple[int, int]:
    """How many of ``planner``'s pushes in ``table`` fell, and how many there were (of
    ``conditions``: by default all four directions)."""
    p = _pushes(table, planner, conditions)
    return int(p["failed"].sum()), len(p)


def falls_by_seed_stretch(table: pd.DataFrame, planner: str, conditions=PUSH_CONDITIONS,
                          width: int = 20) -> pd.DataFrame:
    """``planner``'s falls in ``conditions`` per stretch of ``width`` consecutive seeds (1-20,
    21-40, ...; the evaluation seeds from 100 on in their own stretches): k of n with a Wilson
    interval, to show whether falls cluster on some seeds."""
    width = check_int("width", width, min_value=1)
    p = _pushes(table, planner, conditions)
    first = seedlib.FIRST_EVALUATION_SEED
    start = np.where(p["seed"] < first, ((p["seed"] - 1) // width) * width + 1,
                     first + ((p["seed"] - first) // width) * width)
    return pd.DataFrame([{"seeds": f"{int(g['seed'].min())}-{int(g['seed'].max())}",
                          "kind": "evaluation" if s0 >= first else "tuning", **_k_of_n(g)}
                         for s0, g in p.groupby(start)])


def speed_steadiness(frame: pd.DataFrame, cfg: ReliabilityConfig | None = None, *, after_s: float = 5.0,
                     slow_hz: float = 2.0) -> dict:
    """How steady a walk's forward speed is, as the push bar sees it: vx smoothed as
    :func:`go1study.metrics.push_response` smooths it (a 0.2 s trailing mean), from ``after_s`` on;
    its mean, standard deviation and the share of the time it lies within ``back_band_mps`` of the
    command. A walk that leaves the band unpushed cannot be back in it within 2 s of a push.
    ``slow_share`` is the share of the raw vx's variance at frequencies below ``slow_hz`` (default
    the trot's 2 Hz cadence): a wander over strides rather than the oscillation within one."""
    from scipy.signal import periodogram

    from go1study import metrics

    cfg = default_config() if cfg is None else cfg
    t, vx = frame["t"].to_numpy(), frame["vx"].to_numpy()
    after = t >= after_s
    if after.sum() < 2:
        raise ValueError(f"the walk has fewer than 2 samples after after_s={after_s} s; walk longer or lower after_s")
    smooth = metrics.trailing_mean(t, vx, 0.2)[after]
    freq, power = periodogram(vx[after], fs=1.0 / float(np.median(np.diff(t))), detrend="constant")
    total = power[freq > 0].sum()
    return {"vx_mean_mps": float(smooth.mean()), "vx_smoothed_std_mps": float(smooth.std(ddof=1)),
            "share_in_band": float(np.mean(np.abs(smooth - cfg.command_vx_mps) <= cfg.back_band_mps)),
            "slow_share": float(power[(freq > 0) & (freq < slow_hz)].sum() / total) if total > 0 else np.nan}


def _rate_columns(falls: int, minutes: float) -> dict:
    rate, low, high = stats.fall_rate(falls, minutes)
    return {"walk_min": minutes, "falls_per_min": rate, "falls_per_min_low": low, "falls_per_min_high": high}


def compare_walk_falls(table: pd.DataFrame, a: str, b: str) -> stats.Comparison:
    """Planner ``a``'s flat-walk falls per minute walked against planner ``b``'s (the Poisson E-test)."""
    out = []
    for label in (a, b):
        w = table[(table["planner"] == label) & (table["condition"] == "flat_60s")]
        if w.empty:
            raise ValueError(f"no flat_60s walks of planner {label!r} in the table; planners: "
                             f"{sorted(table['planner'].unique())}")
        out.append((int(w["failed"].sum()), float(w["duration_s"].sum()) / 60.0, len(w)))
    (ka, ma, na), (kb, mb, nb) = out
    return stats.compare_fall_rates(ka, ma, kb, mb, n_a=na, n_b=nb)


def compute_curve(table: pd.DataFrame) -> pd.DataFrame:
    """Falls and tracking against the planner's compute: one row per planner.

    ``rollouts_per_s`` is candidates × rounds per replan ÷ replan period; ``walk_falls`` and
    ``push_falls`` count the falls and ``pushes_back`` the pushes after which vx was back in the
    recovery bar's band in time; ``walk_min`` is the time walked on flat ground (a walk ends at
    its fall) and ``falls_per_min`` the fall rate with its exact 95 % interval, which compares
    planners run on different numbers of seeds; tracking is the RMS vx error of the walks that
    did not fall.
    """
    rows = []
    for label, t in table.groupby("planner", sort=False):
        walks = t[t["condition"] == "flat_60s"]
        pushes = t[t["condition"].isin(PUSH_CONDITIONS)]
        rows.append({
            "planner": label, "rollouts_per_s": float(t["rollouts_per_s"].iloc[0]),
            "planning_steps_per_s": float(t["planning_steps_per_s"].iloc[0]),
            "iterations": int(t["iterations"].iloc[0]), "n_samples": int(t["n_samples"].iloc[0]),
            "walks": len(walks), "walk_falls": int(walks["failed"].sum()),
            **_rate_columns(int(walks["failed"].sum()), float(walks["duration_s"].sum()) / 60.0),
            "pushes": len(pushes), "push_falls": int(pushes["failed"].sum()),
            "pushes_back": int(pushes["met_push_bar"].fillna(False).astype(bool).sum()),
            "vx_rms_error_mps": float(walks.loc[~walks["failed"], "vx_rms_error_mps"].mean())
            if (~walks["failed"]).any() else np.nan,
            "realtime_factor": float(t["realtime_factor"].median()),
        })
    return pd.DataFrame(rows).sort_values("rollouts_per_s").reset_index(drop=True)


def planning_model_errors(trial: RecordedTrial, planner_cfg: plannerlib.PlannerConfig, *,
                          every: int = 5) -> pd.DataFrame:
    """Where planning models and the simulation disagree along a :func:`~go1study.reliability.recorded_trial`
    of ``planner_cfg``: the actions really applied, replayed from the recorded states on each
    candidate planning model (:func:`go1study.falls.replay_error`), summarized per model; plus how
    often the legs touched each other in the simulation."""
    sc, records = trial.scenario, trial.records
    variants = {
        "the study's planning model: feet-only collisions, pyramidal cone": dict(feet_only_collisions=True,
                                                                                 friction_cone="pyramidal"),
        "feet-only collisions, elliptic cone": dict(feet_only_collisions=True, friction_cone="elliptic"),
        "every collision, pyramidal cone": dict(feet_only_collisions=False, friction_cone="pyramidal"),
        "the simulation's model": dict(feet_only_collisions=False, friction_cone=sc.model.friction_cone),
    }
    rows = []
    for name, fields in variants.items():
        model = go1.make_model(sc.scene, dataclasses.replace(sc.model, timestep_s=planner_cfg.planning_timestep_s,
                                                             **fields))
        e = falls.replay_error(records, model, horizon_steps=planner_cfg.horizon_steps, every=every)
        rows.append({"planning model": name, "replays": len(e),
                     "median tilt error (deg)": float(np.degrees(e["replay_tilt_error_rad"].median())),
                     "90th pct tilt error (deg)": float(np.degrees(e["replay_tilt_error_rad"].quantile(0.9))),
                     "median position error (mm)": float(1e3 * e["replay_position_error_m"].median()),
                     "90th pct position error (mm)": float(1e3 * e["replay_position_error_m"].quantile(0.9))})
    out = pd.DataFrame(rows)
    out.attrs["leg_contact_fraction"] = float(trial.leg_contact["leg_contact"].mean())
    out.attrs["horizon_s"] = planner_cfg.horizon_s
    return out


def rollout_rate(planner_cfg: plannerlib.PlannerConfig, *, duration_s: float = 1.0, seed: int = 0) -> dict:
    """This machine's planning speed on a short flat walk: planning-model steps per wall second
    (inside rollouts, across the planner's threads) and wall time per replan."""
    controller = plannerlib.MPCController(planner_cfg)
    try:
        traj = runner.run(controller, runner.Scenario(duration_s=duration_s, seed=seed))
        stats = controller.planner.stats
    finally:
        controller.close()
    steps = stats["rollouts"] * planner_cfg.horizon_steps
    return {"threads": planner_cfg.threads, "steps_per_s": steps / max(stats["rollout_wall_s"], 1e-12),
            "ms_per_replan": 1e3 * stats["plan_wall_s"] / max(stats["replans"], 1),
            "realtime_factor": traj.meta["realtime_factor"]}


def mjpc_iterations_per_step(steps_per_s, *, n_samples: int = 10, horizon_steps: int = 35,
                             physics_step_s: float = 0.01):
    """Predictive-sampling iterations MuJoCo MPC completes per physics step at a planning speed of
    ``steps_per_s`` model steps per second: each iteration rolls out ``n_samples`` × ``horizon_steps``."""
    return np.asarray(steps_per_s, dtype=float) / (n_samples * horizon_steps) * physics_step_s


# ----------------------------------------------------------------------------------------
# The compute curve (tuning seeds) and its table
# ----------------------------------------------------------------------------------------
COMPUTE_TABLE = DATA_DIR / "ablations" / "mpc_compute.csv"
CURVE_SEEDS = (1, 2, 3)
#: The curve's trials: 60 s flat walks and the lateral 150 N pushes, where the study's MPC fell most.
CURVE_CONDITIONS = ("flat_60s", "push_+y", "push_-y")


def write_compute_table(table: pd.DataFrame, *, path: Path | None = None, extra: dict | None = None) -> Path:
    """Write the compute-curve trials (tuning seeds) atomically, with a ``.meta.json`` record."""
    from go1study.experiments.results import provenance
    from go1study.io import atomic_write_csv

    path = COMPUTE_TABLE if path is None else Path(path)
    made = provenance()  # before the table is written: the new table does not make the checkout dirty
    atomic_write_csv(path, table)
    meta = {"table": path.stem, "rows": len(table), "written_by": "python -m go1study.reliability curve",
            "seeds": "tuning seeds (0-99): this table chose the study's planner", **made, **(extra or {})}
    atomic_write_text(path.with_suffix(".meta.json"), json.dumps(meta, indent=2, default=str) + "\n")
    return path


def curve_meta(planners: dict, cfg: ReliabilityConfig, partial: bool) -> dict:
    """The compute table's meta for a run of ``planners``: their configs and, for every planner in
    the table, the commit that ran its trials (a partial run keeps the other planners' entries)."""
    meta_path = COMPUTE_TABLE.with_suffix(".meta.json")
    old = json.loads(meta_path.read_text()) if partial and meta_path.is_file() else {}
    return {"trials": config_to_dict(cfg), **_planner_meta(planners, old)}


def _planner_meta(planners: dict, old: dict) -> dict:
    from go1study.experiments.results import git_state

    configs = {**old.get("planners", {}), **{n: config_to_dict(c) for n, c in planners.items()}}
    commits = old.get("planner_commits") or {n: old.get("git_commit") for n in old.get("planners", {})}
    commits.update({n: git_state().get("git_commit") for n in planners})
    return {"planners": configs, "planner_commits": commits}


def merge_bars_rows(new: pd.DataFrame, planners: dict) -> tuple[pd.DataFrame, dict]:
    """The committed evaluation table (``mpc_reliability``) with the trials of ``new`` replaced by
    its rows, and the meta's ``planners`` and ``planner_commits`` for every planner in it.

    Running the bars of one planner keeps the others' rows. Each planner's committed rows stay
    under its name while its config there is still that name's (the run's, or the preset's); rows
    whose config is now another preset's move to that name (a renamed preset keeps its trials),
    and the rest are dropped."""
    from go1study.experiments.results import read_results_record, results_path

    record, path = read_results_record("mpc_reliability") or {}, results_path("mpc_reliability")
    old = pd.read_csv(path) if path.is_file() else new.iloc[:0]
    configs = dict(record.get("extra", {}).get("planners", {}))
    commits = dict(record.get("extra", {}).get("planner_commits") or {n: record.get("git_commit") for n in configs})
    renamed = {}
    for name, stored in list(configs.items()):
        now = planners.get(name) or (plannerlib.PRESETS[name]() if name in plannerlib.PRESETS else None)
        if now is not None and same_config(now, stored):
            continue
        configs.pop(name)
        commit = commits.pop(name, None)
        moved = next((n for n, make in plannerlib.PRESETS.items()
                      if n not in configs and n not in planners and n != name and same_config(make(), stored)), None)
        print(f"mpc_reliability: the rows of {name!r} " + (f"are now {moved!r}, the preset with their config"
                                                           if moved else "are dropped: no preset has their config"))
        if moved:
            renamed[name] = moved
            configs[moved], commits[moved] = stored, commit
    old = old.assign(planner=old["planner"].map(lambda n: renamed.get(n, n)))
    old = old[old["planner"].isin(set(configs) | set(planners))]
    key = ["planner", "condition", "seed"]
    replaced = old.set_index(key).index.isin(new.set_index(key).index)
    return pd.concat([old[~replaced], new], ignore_index=True), \
        _planner_meta(planners, {"planners": configs, "planner_commits": commits})


def same_config(planner_cfg: plannerlib.PlannerConfig, stored: dict) -> bool:
    """Whether ``stored`` (a config as a results record holds it) is ``planner_cfg``: a field the
    stored config lacks, added since, at its default now; the thread count aside (it changes no outcome)."""
    now = json.loads(json.dumps(config_to_dict(planner_cfg), default=str))

    def overlay(base, top):
        if isinstance(base, dict) and isinstance(top, dict):
            return {k: overlay(base.get(k), top[k]) if k in top else v for k, v in base.items()} | \
                {k: v for k, v in top.items() if k not in base}
        return top

    return {**now, "nthread": None} == {**overlay(now, stored), "nthread": None}


def planner_named(stored: dict) -> str | None:
    """The name of the planner ``stored`` is: ```planner.NAME()``` for a preset, else ```NAME``` of
    the compute curve; None when it is neither (its config is in the record)."""
    for name, make in plannerlib.PRESETS.items():
        if same_config(make(), stored):
            return f"`planner.{name}()`"
    return next((f"`{name}` of the compute curve" for name, cfg in curve_planners(full=True).items()
                 if same_config(cfg, stored)), None)


def merge_curve_rows(new: pd.DataFrame, path: Path | None = None) -> pd.DataFrame:
    """The committed compute-curve table with the trials of ``new`` (planner, condition, seed)
    replaced by ``new``'s rows: adding a planner or seeds to the curve runs only those trials (the
    meta's ``planner_commits`` says which commit last ran each planner)."""
    path = COMPUTE_TABLE if path is None else Path(path)
    return _merge_rows(path, new, ["planner", "condition", "seed"])


def _merge_rows(path: Path, new: pd.DataFrame, key: list[str]) -> pd.DataFrame:
    """The table at ``path`` (if any) with its rows whose ``key`` is in ``new`` replaced by ``new``'s."""
    if not path.is_file():
        return new
    old = pd.read_csv(path)
    replaced = old.set_index(key).index.isin(new.set_index(key).index)
    return pd.concat([old[~replaced], new], ignore_index=True)


def read_compute_table(path: Path | None = None) -> pd.DataFrame:
    """The compute-curve trials; a missing table says which command writes it."""
    path = COMPUTE_TABLE if path is None else Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"no compute-curve table at {path}; write it with "
                                f"`python -m go1study.reliability curve` (about an hour on 2 cores)")
    return pd.read_csv(path)


# ----------------------------------------------------------------------------------------
# Where the push meets the walk: the feet on the ground at its start
# ----------------------------------------------------------------------------------------
PUSH_FEET_TABLE = DATA_DIR / "ablations" / "mpc_push_feet.csv"
#: The compute curve's planner whose walks ``python -m go1study.reliability feet`` writes there.
PUSH_FEET_PLANNER = "tuned_fp20_cc_cold_vi"


def _feet_at_push_job(job: tuple) -> dict:
    """The walk of one push trial up to its push's start, unpushed (module level, for the executor)."""
    from go1study.reliability import scenario, with_rollout_threads

    planner_cfg, seed, cfg = job
    planner_cfg = with_rollout_threads(planner_cfg)
    sc = scenario("push_+y", seed, cfg)  # every direction shares the seed's push start
    start = sc.pushes[0].start_s
    controller = plannerlib.MPCController(planner_cfg)
    try:
        traj = runner.run(controller, dataclasses.replace(sc, pushes=(), duration_s=start))
    finally:
        controller.close()
    last = traj.frame.iloc[-1]
    down = [bool(last[f"contact_{leg}"]) for leg in go1.LEGS]
    return {"seed": seed, "push_start_s": start, "t_s": float(last["t"]), "feet_down": int(sum(down)),
            "contacts": "".join(leg if d else "-" for leg, d in zip(("L", "R", "l", "r"), down)),
            "walk_failed": bool(traj.failed)}


def feet_at_push(planner_cfg: plannerlib.PlannerConfig, seeds, cfg: ReliabilityConfig | None = None, *,
                 executor=None, progress: bool = True) -> pd.DataFrame:
    """How many feet ``planner_cfg``'s walk has on the ground at the last log row before each seed's
    push starts (the walk up to there is the pushed trial's: the planner does not see the push).

    ``contacts`` spells the feet down as ``L R l r`` (front left, front right, rear left, rear
    right; ``-`` for a foot in the air). A trot has two diagonal feet down; a push that meets the
    walk on one foot or none has less to push back with."""
    from go1study import executor as executorlib

    cfg = default_config() if cfg is None else cfg
    jobs = [(planner_cfg, int(s), cfg) for s in seeds]
    rows = executorlib.run(_feet_at_push_job, jobs, executor=executor, progress=progress, desc="walks to the push")
    failed = [r for r in rows if isinstance(r, executorlib.TrialFailure)]
    if failed:
        raise RuntimeError(f"{len(failed)} of {len(jobs)} walks to the push raised; the first: {failed[0]}")
    return pd.DataFrame(rows)


def pushes_with_feet(trials: pd.DataFrame, feet: pd.DataFrame, planner: str,
                     conditions=("push_+y", "push_-y")) -> pd.DataFrame:
    """``planner``'s push trials in ``conditions`` with the feet down at each push's start
    (:func:`feet_at_push`, joined on the seed; seeds without a walk there are left out)."""
    return _pushes(trials, planner, conditions).merge(feet[["seed", "feet_down"]], on="seed", how="inner")


def falls_by_feet_down(trials: pd.DataFrame, feet: pd.DataFrame, planner: str,
                       conditions=("push_+y", "push_-y")) -> pd.DataFrame:
    """``planner``'s push falls in ``conditions`` against the feet down at the push's start
    (:func:`pushes_with_feet`): k of n with a Wilson interval per count of feet."""
    m = pushes_with_feet(trials, feet, planner, conditions)
    return pd.DataFrame([{"feet_down": int(n_feet), **_k_of_n(g)} for n_feet, g in m.groupby("feet_down")])


def write_push_feet(planners: dict[str, plannerlib.PlannerConfig], tuning_seeds, cfg: ReliabilityConfig | None = None,
                    *, path: Path | None = None) -> tuple[pd.DataFrame, Path]:
    """:func:`feet_at_push` of each named curve planner on ``tuning_seeds`` (and, for
    :data:`PUSH_FEET_PLANNER`, the evaluation seeds), merged into the table at ``path`` (default
    :data:`PUSH_FEET_TABLE`) per (planner, seed) and written atomically with its meta."""
    from go1study.experiments.results import provenance
    from go1study.io import atomic_write_csv

    cfg = default_config() if cfg is None else cfg
    path = PUSH_FEET_TABLE if path is None else Path(path)
    new = pd.concat([feet_at_push(p, [*tuning_seeds, *(seedlib.evaluation_seeds() if n == PUSH_FEET_PLANNER else ())],
                                  cfg).assign(planner=n) for n, p in planners.items()], ignore_index=True)
    configs = {n: config_to_dict(p) for n, p in planners.items()}
    new = _merge_rows(path, new, ["planner", "seed"])
    old_meta = path.with_suffix(".meta.json")
    if old_meta.is_file():
        configs = {**json.loads(old_meta.read_text()).get("planners", {}), **configs}
    made = provenance()  # before the table is written: the new table does not make the checkout dirty
    atomic_write_csv(path, new)
    meta = {"table": path.stem, "rows": len(new), "written_by": "python -m go1study.reliability feet",
            "planners": configs, "trials": config_to_dict(cfg), **made}
    atomic_write_text(path.with_suffix(".meta.json"), json.dumps(meta, indent=2, default=str) + "\n")
    return new, path
