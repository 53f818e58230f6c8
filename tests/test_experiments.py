"""Experiments: cached trials (reruns, interrupted sweeps, atomic writes), scenarios, summaries, searches,
results-table locations and the final claims table."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from go1study import experiments as ex
from go1study import branching, metrics, planner, rl, runner
from go1study.paths import REPO_ROOT, RESULTS_DIR

#: A planner small enough for a test: 4 candidates over a 0.05 s horizon.
TINY_PLANNER = dataclasses.replace(planner.tuned(), n_samples=4, horizon_s=0.05, nthread=1)
TINY = {"stand": ex.stand(), "ppo": ex.ppo(), "mpc": ex.mpc(TINY_PLANNER)}


@pytest.fixture
def cache(tmp_path, monkeypatch):
    """A fresh cache (and results) folder for the test; fast mode off unless a test turns it on."""
    monkeypatch.setenv("GO1STUDY_CACHE", str(tmp_path / "cache"))
    monkeypatch.delenv("GO1STUDY_FAST", raising=False)
    monkeypatch.chdir(tmp_path)  # MuJoCo may write MUJOCO_LOG.TXT into the working directory
    return tmp_path / "cache"


@pytest.fixture
def counted_run(monkeypatch):
    """Replace the runner inside the trial cache by the real one plus a call counter."""
    calls = []
    real = ex.trials.run

    def run(controller, scenario, **kw):
        calls.append(scenario)
        return real(controller, scenario, **kw)

    monkeypatch.setattr(ex.trials, "run", run)
    return calls


def _short(seed=0, duration_s=0.2, **kw):
    return ex.walk_scenario(seed, duration_s=duration_s, **kw)


# ---------------------------------------------------------------- cached trials
@pytest.mark.parametrize("kind", list(TINY))
def test_run_cached_runs_once_and_reloads_the_same_trajectory(cache, counted_run, kind):
    sc = _short()
    first = ex.run_cached(TINY[kind], sc)
    second = ex.run_cached(TINY[kind], sc)
    assert len(counted_run) == 1
    assert first.meta["cached"] is False and second.meta["cached"] is True
    assert not first.frame.isna().any().any()
    pd.testing.assert_frame_equal(first.frame, second.frame, check_exact=False, rtol=1e-12)
    assert second.frame["failed"].dtype == bool and second.frame["contact_FL"].dtype == bool
    assert second.meta["label"] == TINY[kind].label and second.meta["trial_key"] == ex.trial_key(TINY[kind], sc)


def test_run_cached_keeps_fast_and_full_trials_apart(cache, counted_run, monkeypatch):
    sc = _short()
    ex.run_cached(ex.stand(), sc)
    monkeypatch.setenv("GO1STUDY_FAST", "1")
    ex.run_cached(ex.stand(), sc)
    assert len(counted_run) == 2
    assert (cache / "full" / "trials").is_dir() and (cache / "fast" / "trials").is_dir()


def test_run_cached_reruns_after_the_scenario_changes(cache, counted_run):
    ex.run_cached(ex.stand(), _short(seed=0))
    ex.run_cached(ex.stand(), _short(seed=1))
    ex.run_cached(ex.stand(), _short(seed=0))
    assert len(counted_run) == 2


def test_label_and_threads_do_not_change_the_key_but_the_planner_does():
    sc = _short()
    base = ex.trial_key(ex.mpc(TINY_PLANNER), sc)
    assert ex.trial_key(ex.mpc(TINY_PLANNER, label="other"), sc) == base
    assert ex.trial_key(ex.mpc(dataclasses.replace(TINY_PLANNER, nthread=2)), sc) == base
    assert ex.trial_key(ex.mpc(dataclasses.replace(TINY_PLANNER, n_samples=5)), sc) != base
    assert ex.trial_key(ex.stand(), sc) != base


def test_key_changes_with_the_simulation_code(monkeypatch):
    sc = _short()
    before = ex.trial_key(ex.stand(), sc)
    monkeypatch.setattr(ex.trials, "code_fingerprint", lambda kind: "edited")
    assert ex.trial_key(ex.stand(), sc) != before


def test_code_fingerprint_covers_each_kind():
    prints = {kind: ex.code_fingerprint(kind) for kind in ex.CONTROLLER_KINDS}
    assert len(set(prints.values())) == len(prints)
    with pytest.raises(ValueError, match="kind"):
        ex.code_fingerprint("dqn")


@pytest.mark.parametrize("kind", list(TINY))
def test_trial_code_lists_every_file_a_trial_runs(cache, monkeypatch, kind):
    import sys
    from pathlib import Path

    import go1study

    pkg = Path(go1study.__file__).parent
    monkeypatch.setattr(ex.specs, "_CONTROLLERS", {})  # build the controller afresh, inside the trace
    sc = ex.push_scenario(0, "+y", force_n=50.0, duration_s=0.0, earliest_s=0.1, spread_s=0.0, after_push_s=0.1)
    called = set()

    def profile(frame, event, arg):
        if event == "call" and frame.f_code.co_filename.startswith(str(pkg)):
            called.add(Path(frame.f_code.co_filename).relative_to(pkg).as_posix())

    other = dataclasses.replace(sc, pushes=(dataclasses.replace(sc.pushes[0], force_n=(0.0, -50.0, 0.0)),))
    branching.forget()
    sys.setprofile(profile)
    try:  # the way trials run: the first walks to the push, the second branches from that walk
        for scenario in (sc, other):
            ex.trials.run(ex.make_controller(TINY[kind]), scenario, share=f"trace {kind}")
    finally:
        sys.setprofile(None)
        branching.forget()
    assert {"runner.py", "branching.py", "model.py", "experiments/specs.py"} <= called  # the trace sees the trial
    listed = set(ex.TRIAL_CODE["common"] + ex.TRIAL_CODE[kind])
    assert called <= listed, f"TRIAL_CODE[{kind!r}] misses {sorted(called - listed)}"
    assert all((pkg / name).is_file() for names in ex.TRIAL_CODE.values() for name in names)


def test_interrupted_sweep_keeps_finished_trials_and_resumes(cache, monkeypatch):
    scenarios = [_short(seed=s) for s in range(4)]
    real = ex.trials.run
    calls = []

    def interrupted(controller, scenario, **kw):
        if len(calls) == 2:
            raise KeyboardInterrupt  # the user stops the sweep during its third trial
        calls.append(scenario.seed)
        return real(controller, scenario, **kw)

    monkeypatch.setattr(ex.trials, "run", interrupted)
    with pytest.raises(KeyboardInterrupt):
        ex.sweep([ex.stand()], scenarios, progress=False)
    assert calls == [0, 1]
    finished = [p for p in (cache / "full" / "trials").iterdir() if (p / "meta.json").is_file()]
    assert len(finished) == 2

    resumed = []
    monkeypatch.setattr(ex.trials, "run", lambda c, s, **kw: resumed.append(s.seed) or real(c, s, **kw))
    table = ex.sweep([ex.stand()], scenarios, progress=False, summarize=lambda traj: {})
    assert resumed == [2, 3]
    assert list(table["seed"]) == [0, 1, 2, 3] and list(table["controller"]) == ["stand"] * 4


def test_a_trial_that_fails_to_write_leaves_no_files_and_reruns(cache, counted_run, monkeypatch):
    sc = _short()
    real_to_csv = pd.DataFrame.to_csv

    def broken(self, path, *a, **kw):
        with open(path, "w") as fh:
            fh.write("t,x\n0.0,")  # half a file, then the disk fills up
        raise OSError("disk full")

    monkeypatch.setattr(pd.DataFrame, "to_csv", broken)
    with pytest.raises(OSError, match="disk full"):
        ex.run_cached(ex.stand(), sc)
    folder = cache / "full" / "trials" / ex.trial_key(ex.stand(), sc)
    assert list(folder.iterdir()) == []
    monkeypatch.setattr(pd.DataFrame, "to_csv", real_to_csv)
    assert ex.run_cached(ex.stand(), sc).meta["cached"] is False
    assert len(counted_run) == 2
    assert sorted(p.name for p in folder.iterdir()) == ["meta.json", "trajectory.csv.gz"]


def test_sweep_keeps_trajectories_on_request(cache):
    kept = []
    table = ex.sweep([ex.stand()], [_short(seed=0), _short(seed=1)], progress=False, keep=kept)
    assert len(kept) == 2 and len(table) == 2
    assert {"controller", "seed", "scene", "failed", "trial_key", "realtime_factor"} <= set(table.columns)


def test_run_cached_rejects_bad_arguments(cache):
    with pytest.raises(TypeError, match="ControllerSpec"):
        ex.run_cached("ppo", _short())
    with pytest.raises(TypeError, match="Scenario"):
        ex.run_cached(ex.stand(), {"duration_s": 1.0})
    with pytest.raises(ValueError, match="ControllerSpec.kind"):
        ex.ControllerSpec("sac")


# ---------------------------------------------------------------- controllers
def test_ppo_action_mode_is_part_of_the_trial_key():
    sc = _short()
    keys = {ex.trial_key(ex.ppo(deterministic=d), sc) for d in (None, True, False)}
    assert len(keys) == 3
    assert ex.trial_key(ex.ppo(label="a"), sc) == ex.trial_key(ex.ppo(label="b"), sc)
    with pytest.raises(TypeError, match="ControllerSpec.deterministic"):
        ex.ppo(deterministic="yes")


def test_ppo_spec_builds_a_controller_in_that_mode():
    assert ex.make_controller(ex.ppo(deterministic=True)).deterministic is True
    assert ex.make_controller(ex.ppo(deterministic=False)).deterministic is False


def test_trial_rows_say_which_training_seed_a_policy_comes_from(tmp_path):
    shipped = ex.ppo()
    meta = json.loads((shipped.resolved_policy_dir / "meta.json").read_text())
    assert shipped.policy_seed == meta["seed"]
    other = tmp_path / "ppo_seed7"
    other.mkdir()
    (other / "meta.json").write_text(json.dumps({**meta, "seed": 7}))
    assert ex.ppo(policy_dir=str(other)).policy_seed == 7
    assert ex.ppo(policy_dir=str(tmp_path / "none")).policy_seed is None
    assert ex.mpc(planner.fast()).policy_seed is None
    sc = _short()
    traj = runner.Trajectory(frame=pd.DataFrame(), meta={"failed": False, "failure_time_s": None,
                                                         "failure_reason": None, "realtime_factor": 1.0})
    rows = [ex.trials.trial_row(spec, sc, traj) for spec in (ex.ppo(policy_dir=str(other)), ex.mpc(planner.fast()))]
    assert [r["policy_seed"] for r in rows] == [7, None]


def test_study_planner_is_the_study_preset_in_full_mode_and_small_in_fast_mode(monkeypatch):
    monkeypatch.delenv("GO1STUDY_FAST", raising=False)
    assert ex.study_planner() == planner.study()
    monkeypatch.setenv("GO1STUDY_FAST", "1")
    fast = ex.study_planner()
    assert fast == planner.fast() == planner.PRESETS["fast"]()
    assert fast.n_samples < planner.tuned().n_samples and fast.horizon_s < planner.tuned().horizon_s
    specs = ex.study_controllers()
    assert [(s.label, s.policy_seed) for s in specs] == [("RL", 0), ("RL", 1), ("RL", 2), ("MPC", None)]
    assert specs[-1].planner == planner.fast()


def test_study_policies_are_the_three_shipped_draws_of_the_study_recipe():
    specs = ex.study_policies()
    assert rl.STUDY_RECIPE == "longfall"
    assert [Path(s.policy_dir).name for s in specs] == ["ppo_longfall", "ppo_longfall_s1", "ppo_longfall_s2"]
    assert len({s.cache_key()["policy"] for s in specs}) == 3  # three different weight files
    # The default policy and the study's seed 0 are the same trials (same cache key).
    assert specs[0].cache_key() == ex.ppo().cache_key()


def test_policy_folder_names_the_missing_recipe_and_how_to_train_it():
    with pytest.raises(FileNotFoundError, match=r"recipe='tuned', seed=7.*--preset tuned --seed 7"):
        ex.policy_folder("tuned", 7)
    with pytest.raises(ValueError, match="seed"):
        ex.policy_folder("tuned", -1)


def test_labels_one_per_label_and_by_policy_keep_policies_apart():
    specs = [*ex.study_policies(), ex.mpc(planner.fast()), ex.stand()]
    assert ex.labels(specs) == ["RL", "MPC", "stand"]
    assert [(s.label, s.policy_seed) for s in ex.one_per_label(specs)] == [("RL", 0), ("MPC", None), ("stand", None)]
    keyed = ex.by_policy(specs)
    assert list(keyed) == [("RL", 0), ("RL", 1), ("RL", 2), "MPC", "stand"]
    assert keyed[("RL", 1)] is specs[1]
    with pytest.raises(ValueError, match="two controllers have the key"):
        ex.by_policy([ex.ppo(), ex.ppo()])


def test_per_policy_table_splits_the_rl_rows_by_training_seed():
    trials = pd.DataFrame({"controller": ["RL"] * 4 + ["MPC"] * 2, "policy_seed": [0, 0, 1, 1, None, None],
                           "x": [1.0, 3.0, 10.0, 14.0, 100.0, 200.0]})
    table = ex.per_policy_table(trials, ["x"])
    assert list(table.index) == [("RL", 0), ("RL", 1)]
    assert table.loc[("RL", 1), "x"].startswith("12 ± 2.83 (n=2")
    with pytest.raises(ValueError, match="policy_seed"):
        ex.per_policy_table(trials.drop(columns="policy_seed"), ["x"])
    with pytest.raises(ValueError, match="no trial"):
        ex.per_policy_table(trials[trials["controller"] == "MPC"], ["x"])


def test_summary_table_order_with_a_repeated_label_lists_each_group_once():
    trials = pd.DataFrame({"controller": ["RL", "RL", "MPC"], "x": [1.0, 2.0, 3.0]})
    table = ex.summary_table(trials, ["x"], order={"controller": ["RL", "RL", "MPC"]})
    assert list(table.index) == ["RL", "MPC"] and list(table["n"]) == [2, 1]


# ---------------------------------------------------------------- scenarios
def test_push_time_is_seeded_on_the_grid_and_in_range():
    times = [ex.push_time(s, earliest_s=4.0, spread_s=2.0) for s in range(20)]
    assert times == [ex.push_time(s) for s in range(20)]
    assert all(4.0 <= t <= 6.0 for t in times) and len(set(times)) > 10
    assert all(abs(t * 100 - round(t * 100)) < 1e-9 for t in times)
    assert ex.push_time(3, earliest_s=0.5, spread_s=0.0) == 0.5


@pytest.mark.parametrize("direction", list(runner.PUSH_DIRECTIONS))
def test_push_scenario_watches_after_the_push(direction):
    sc = ex.push_scenario(2, direction, force_n=150.0, duration_s=0.0, earliest_s=0.5, spread_s=0.2,
                          after_push_s=0.8)
    (push,) = sc.pushes
    assert push.magnitude_n == pytest.approx(150.0) and push.duration_s == 0.2
    assert sc.duration_s == pytest.approx(push.end_s + 0.8)
    assert ex.push_direction(push.force_n) == direction
    # Logged every physics step, so that power and torque are not sampled at control instants only.
    assert sc.log_dt_s == ex.STUDY_LOG_DT_S == sc.model.timestep_s == ex.walk_scenario(0).log_dt_s
    # The same seed gives every controller the same push.
    assert ex.push_scenario(2, direction, duration_s=0.0, earliest_s=0.5, spread_s=0.2).pushes[0].start_s == \
        push.start_s


def test_a_zero_push_is_one_trial_whatever_its_direction():
    keys = {ex.trial_key(ex.stand(), ex.push_scenario(0, d, force_n=0.0)) for d in runner.PUSH_DIRECTIONS}
    assert len(keys) == 1


def test_push_scenario_rejects_bad_direction():
    with pytest.raises(ValueError, match="direction"):
        ex.push_scenario(0, "up")


# ---------------------------------------------------------------- summaries on synthetic trials
def _fake_traj(frame: pd.DataFrame, *, push=None, command=0.5, failure_time=None, mass=12.0) -> ex.Trajectory:
    n = len(frame)
    base = {"vx": 0.0, "vy": 0.0, "x": 0.0, "y": 0.0, "yaw": 0.0, "trunk_height": 0.25, "nonfoot_contact": False}
    for col, value in base.items():
        if col not in frame:
            frame[col] = value
    frame["failed"] = False if failure_time is None else frame["t"] >= failure_time
    sc = {"command_vx_mps": command, "pushes": [] if push is None else [dataclasses.asdict(push)],
          "scene": {"name": "flat"}}
    meta = {"scenario": sc, "seed": 0, "label": "fake", "controller": {"controller": "fake"},
            "failed": failure_time is not None, "failure_time_s": failure_time,
            "failure_reason": None if failure_time is None else "non-foot ground contact", "model_mass_kg": mass,
            "realtime_factor": 1.0}
    assert len(frame) == n
    return ex.Trajectory(frame=frame, meta=meta)


def test_push_summary_of_a_known_velocity_bump():
    t = np.round(np.arange(0, 6.0, 0.02), 2)
    push = runner.push_along("+y", force_n=150.0, start_s=2.0, duration_s=0.2)
    vy = np.where((t >= 2.0) & (t < 2.5), 0.4, 0.0)  # 0.4 m/s sideways for half a second
    traj = _fake_traj(pd.DataFrame({"t": t, "vy": vy, "y": np.cumsum(vy) * 0.02}), push=push)
    out = ex.push_summary(traj, smooth_s=0.0, band_mps=0.1)
    assert out["direction"] == "+y" and out["push_axis"] == "y" and out["force_n"] == pytest.approx(150.0)
    assert out["velocity_overshoot_mps"] == pytest.approx(0.4)
    # Back inside the band at t = 2.5 s, 0.3 s after the push ends at 2.2 s.
    assert out["settling_time_s"] == pytest.approx(0.3)
    assert out["position_deviation_m"] == pytest.approx(0.2, abs=0.01)
    assert out["vx_overshoot_mps"] == 0.0 and out["recovered"] and not out["failed_after_push"]


def test_push_summary_cuts_the_window_to_the_data_and_flags_failures():
    t = np.round(np.arange(0, 1.5, 0.02), 2)
    push = runner.push_along("-x", force_n=300.0, start_s=0.5, duration_s=0.2)
    vx = np.where(t >= 0.5, -1.0, 0.5)
    traj = _fake_traj(pd.DataFrame({"t": t, "vx": vx, "x": np.cumsum(vx) * 0.02}), push=push, failure_time=0.9)
    out = ex.push_summary(traj, smooth_s=0.0)
    assert out["direction"] == "-x" and out["settling_time_s"] == np.inf
    assert out["failed_after_push"] and not out["recovered"]


@pytest.mark.parametrize("after, meets", [(0.5, True), (0.3, False)])
def test_push_bar_is_measured_against_the_command(after, meets):
    # Walks at 0.5 m/s, stops during a +x push, then walks on at `after` m/s from t = 3.0 s.
    t = np.round(np.arange(0, 6.0, 0.02), 2)
    push = runner.push_along("+x", force_n=150.0, start_s=2.0, duration_s=0.2)
    vx = np.where(t < 2.0, 0.5, np.where(t < 3.0, 0.0, after))
    traj = _fake_traj(pd.DataFrame({"t": t, "vx": vx, "x": np.cumsum(vx) * 0.02}), push=push)
    out = ex.push_summary(traj, smooth_s=0.0)
    assert out["meets_push_bar"] is meets
    if meets:
        assert out["vx_back_to_command_s"] == pytest.approx(0.8)
    else:
        assert out["vx_back_to_command_s"] == np.inf


def test_push_definitions_are_the_metric_docstring_verbatim():
    text = ex.push_definitions()
    assert "**overshoot**" in text and "**settling time**" in text
    assert text.splitlines()[0] in metrics.push_response.__doc__


def _fall_frame(back_at=None, walks=True):
    t = np.round(np.arange(0, 8.0, 0.02), 2)
    down = (t >= 2.0) & (t < (back_at if back_at is not None else 99))
    return pd.DataFrame({"t": t, "nonfoot_contact": down, "trunk_height": np.where(down, 0.08, 0.25),
                         "vx": np.where(down | (not walks), 0.0, 0.5)})


def test_recovery_summary_of_a_fall_and_a_recovery():
    push = runner.push_along("-x", force_n=600.0, start_s=1.8, duration_s=0.2)
    traj = _fake_traj(_fall_frame(back_at=3.0), push=push, failure_time=2.0)
    out = ex.recovery_summary(traj)
    assert out["fell"] and out["back_on_feet_s"] == pytest.approx(3.0) and out["time_to_stand_s"] == pytest.approx(1.0)
    assert out["resumed_walking"] and out["recovered_from_fall"]


@pytest.mark.parametrize("back_at, walks", [(None, True), (3.0, False)], ids=["stays-down", "stands-still"])
def test_recovery_summary_without_recovery(back_at, walks):
    push = runner.push_along("-x", force_n=600.0, start_s=1.8, duration_s=0.2)
    out = ex.recovery_summary(_fake_traj(_fall_frame(back_at, walks), push=push, failure_time=2.0))
    assert out["fell"] and not out["resumed_walking"] and not out["recovered_from_fall"]
    assert np.isnan(out["back_on_feet_s"]) == (back_at is None)


@pytest.mark.parametrize("down_until, resumes", [(7.1, True), (8.1, False), (7.75, False)],
                         ids=["stands-and-walks", "still-down-at-the-end", "too-little-time-left"])
def test_recovery_summary_judges_walking_after_a_late_fall(down_until, resumes):
    # Walks through the push, falls at 7.0 s, inside the last 2 s of the trial, and stands up at `down_until`.
    t = np.round(np.arange(0, 8.0, 0.02), 2)
    down = (t >= 7.0) & (t < down_until)
    frame = pd.DataFrame({"t": t, "nonfoot_contact": down, "trunk_height": np.where(down, 0.08, 0.25),
                          "vx": np.where(down, 0.0, 0.5)})
    push = runner.push_along("-x", force_n=600.0, start_s=1.8, duration_s=0.2)
    out = ex.recovery_summary(_fake_traj(frame, push=push, failure_time=7.0))
    assert out["fell"] and out["resumed_walking"] is resumes and out["recovered_from_fall"] is resumes
    if resumes:
        assert out["resume_window_start_s"] == pytest.approx(7.1) and out["final_vx_mps"] == pytest.approx(0.5)


def test_joint_usage_of_a_knee_only_gait():
    t = np.arange(0, 1.0, 0.02)
    frame = pd.DataFrame({"t": t})
    for leg in ("FL", "FR", "RL", "RR"):
        for part in ("hip", "thigh", "calf"):
            active = part == "calf"
            frame[f"tau_{leg}_{part}"] = 2.0 * np.sin(6 * t) if active else 0.0
            frame[f"q_{leg}_{part}"] = np.sin(6 * t) if active else 0.3
    out = metrics.joint_usage(frame)
    assert out["knee_torque_share"] == pytest.approx(1.0) and out["knee_motion_share"] == pytest.approx(1.0)
    assert out["rms_torque_hip_nm"] == 0.0 and out["motion_std_abduction_rad"] == pytest.approx(0.0, abs=1e-12)


def test_cot_summary_matches_the_metric_and_is_nan_without_motion(cache):
    traj = ex.run_cached(ex.stand(), _short(duration_s=0.4))
    out = ex.cot_summary(traj)
    assert np.isnan(out["cot_paper"])  # standing still: no distance, no cost of transport
    t = np.arange(0, 2.0, 0.02)
    frame = pd.DataFrame({"t": t, "x": 0.5 * t, "y": 0.0, "tau_FL_calf": 2.0, "dq_FL_calf": np.where(t < 1, 3.0, -3.0)})
    out = ex.cot_summary(_fake_traj(frame, mass=12.5))
    assert out["cot_paper"] == pytest.approx(metrics.trajectory_cost_of_transport(frame))
    assert out["cot_model_mass"] == pytest.approx(out["cot_paper"] * 12.0 / 12.5)
    assert out["cot_abs"] == pytest.approx(2 * out["cot_paper"])


def test_walk_summary_reports_yaw_drift_and_skips_short_trials(cache):
    traj = ex.run_cached(ex.stand(), _short(duration_s=0.6))
    assert ex.walk_summary(traj, after_s=1.0) == {}
    out = ex.walk_summary(traj, after_s=0.2)
    assert {"mean_vx_mps", "vy_variance", "yaw_drift_deg", "final_y_m", "rms_torque_knee_nm"} <= set(out)


def test_timeseries_aligns_to_the_push(cache):
    sc = ex.push_scenario(0, "+y", force_n=20.0, duration_s=0.0, earliest_s=0.2, spread_s=0.0, after_push_s=0.2)
    long = ex.timeseries([ex.run_cached(ex.stand(), sc)], ["vy"], align_to_push=True)
    assert set(long["direction"]) == {"+y"} and long["t_from_push_s"].iloc[0] == pytest.approx(-0.2)
    assert list(long.columns[:3]) == ["controller", "seed", "scene"]


# ---------------------------------------------------------------- searches with a fake simulator
@pytest.fixture
def threshold_robot(monkeypatch):
    """run_cached replaced by a robot that falls, 0.3 s after the push, iff the push exceeds a threshold."""
    state = {"threshold_n": 333.0, "calls": []}

    def fake(spec, scenario, **kw):
        push = scenario.pushes[0]
        state["calls"].append(push.magnitude_n)
        falls = push.magnitude_n > state["threshold_n"]
        t = np.round(np.arange(0, scenario.duration_s + 1e-9, 0.02), 2)
        frame = pd.DataFrame({"t": t})
        return _fake_traj(frame, push=push, failure_time=push.start_s + 0.3 if falls else None)

    monkeypatch.setattr(ex.trials, "run_cached", fake)
    return state


def test_max_push_force_bisects_to_the_threshold(threshold_robot):
    out = ex.max_push_force(ex.stand(), "+x", lo_n=0.0, hi_n=1000.0, tol_n=10.0, earliest_s=0.5, spread_s=0.0,
                            after_push_s=0.5)
    assert 323.0 <= out["max_force_n"] <= 333.0 < out["min_failed_force_n"] <= out["max_force_n"] + 10.0
    assert out["n_probes"] == len(out["probes"]) == len(threshold_robot["calls"])
    assert all(p["survived"] == (p["force_n"] <= 333.0) for p in out["probes"])


def test_max_push_force_edges(threshold_robot):
    threshold_robot["threshold_n"] = 5000.0
    assert ex.max_push_force(ex.stand(), "-y", hi_n=800.0)["max_force_n"] == 800.0
    threshold_robot["threshold_n"] = -1.0
    out = ex.max_push_force(ex.stand(), "-y", hi_n=800.0)
    assert np.isnan(out["max_force_n"]) and out["n_probes"] == 1


def test_max_push_force_respects_max_probes(threshold_robot):
    out = ex.max_push_force(ex.stand(), "+y", hi_n=1000.0, tol_n=0.001, max_probes=5)
    assert out["n_probes"] == 5


def test_max_push_sweep_is_tidy(threshold_robot):
    results, probes = ex.max_push_sweep([ex.stand("A"), ex.stand("B")], ["+x", "-x"], [0, 1], progress=False,
                                        hi_n=600.0, tol_n=300.0)
    assert len(results) == 8 and set(results["controller"]) == {"A", "B"}
    assert {"controller", "direction", "seed", "probe", "force_n", "survived"} <= set(probes.columns)
    assert (results["max_force_n"] == 300.0).all()


def test_first_failing_push_stops_at_the_first_failure(threshold_robot):
    sc, traj = ex.first_failing_push(ex.stand(), "-x", [800.0, 200.0, 400.0], earliest_s=0.5, spread_s=0.0,
                                     after_push_s=1.0)
    assert threshold_robot["calls"] == [200.0, 400.0] and traj.failed and sc.pushes[0].magnitude_n == 400.0
    with pytest.raises(ValueError, match="forces_n"):
        ex.first_failing_push(ex.stand(), "-x", [])


def test_max_push_force_rejects_bad_arguments():
    with pytest.raises(ValueError, match="direction"):
        ex.max_push_force(ex.stand(), "z")
    with pytest.raises(ValueError, match="hi_n"):
        ex.max_push_force(ex.stand(), "+x", lo_n=100.0, hi_n=50.0)


# ---------------------------------------------------------------- results tables
def test_results_path_full_mode_is_the_committed_folder(monkeypatch):
    monkeypatch.delenv("GO1STUDY_FAST", raising=False)
    assert ex.results_path("push_x") == RESULTS_DIR / "push_x.csv"


def test_results_path_fast_mode_never_touches_shipped_results(cache, monkeypatch):
    monkeypatch.setenv("GO1STUDY_FAST", "1")
    path = ex.results_path("push_x")
    assert path == cache / "fast" / "results" / "push_x.csv"
    assert RESULTS_DIR not in path.parents


@pytest.mark.parametrize("name", ["", "Push", "../x", "a b", 3])
def test_results_path_rejects_bad_names(name):
    with pytest.raises(ValueError, match="results table name"):
        ex.results_path(name)


def test_write_and_read_results_roundtrip_with_a_record(cache, monkeypatch):
    monkeypatch.setenv("GO1STUDY_FAST", "1")
    table = pd.DataFrame({"controller": ["RL", "MPC"], "seed": [0, 0], "vy_variance": [0.001, 0.05]})
    path = ex.write_results("standardized_task", table, config={"seeds": [0]})
    pd.testing.assert_frame_equal(ex.read_results("standardized_task"), table)
    meta = json.loads(path.with_suffix(".meta.json").read_text())
    assert meta["fast_mode"] is True and meta["rows"] == 2 and meta["config"] == {"seeds": [0]}
    assert meta["notebook"] == "07_standardized_task" and "git_commit" in meta
    assert ex.read_results_record("standardized_task") == meta and ex.read_results_record("terrain") is None


def test_write_results_records_the_config_and_its_provenance(cache, monkeypatch):
    monkeypatch.setenv("GO1STUDY_FAST", "1")
    cfg = ex.WalkStudyConfig.fast()
    path = ex.write_results("standardized_task", pd.DataFrame({"a": [1]}), config=cfg, controllers=[ex.stand()])
    meta = json.loads(path.with_suffix(".meta.json").read_text())
    assert meta["config_class"] == "WalkStudyConfig" and meta["config"]["seeds"] == list(cfg.seeds) == [100]
    assert meta["config"]["duration_s"] == cfg.duration_s and meta["controllers"][0]["kind"] == "stand"
    assert {"git_commit", "git_dirty"} <= set(meta) and meta == {**meta, **ex.git_state()}
    assert meta["python_version"].count(".") == 2 and meta["mujoco_version"] and meta["package_version"]
    assert meta["written_at"].endswith("+00:00")


def test_write_results_records_policy_folders_relative_to_the_checkout(cache, monkeypatch, tmp_path):
    monkeypatch.setenv("GO1STUDY_FAST", "1")
    inside = ex.ppo(REPO_ROOT / "data" / "policies" / "ppo_long")
    outside = ex.ppo(tmp_path / "ppo_mine")
    path = ex.write_results("standardized_task", pd.DataFrame({"a": [1]}), controllers=[inside, outside, ex.stand()])
    dirs = [c["policy_dir"] for c in json.loads(path.with_suffix(".meta.json").read_text())["controllers"]]
    assert dirs == ["data/policies/ppo_long", str(tmp_path / "ppo_mine"), None]


def test_git_state_sees_a_dirty_tree(tmp_path, monkeypatch):
    import subprocess

    repo = tmp_path / "repo"
    repo.mkdir()
    run = lambda *a: subprocess.run(["git", "-C", str(repo), *a], check=True, capture_output=True)  # noqa: E731
    run("init", "-q")
    (repo / "f.txt").write_text("one")
    run("add", "f.txt")
    run("-c", "user.name=t", "-c", "user.email=t@t", "commit", "-q", "-m", "one")
    monkeypatch.setattr(ex.results, "REPO_ROOT", repo)
    assert ex.git_state()["git_dirty"] is False
    (repo / "f.txt").write_text("two")
    assert ex.git_state()["git_dirty"] is True


def test_write_results_is_atomic(cache, monkeypatch):
    monkeypatch.setenv("GO1STUDY_FAST", "1")
    old = pd.DataFrame({"a": [1, 2]})
    path = ex.write_results("terrain", old)

    def broken(self, fh, *a, **kw):
        fh.write("a\n1\n")  # a partial write, then a crash
        raise RuntimeError("crash while writing")

    monkeypatch.setattr(pd.DataFrame, "to_csv", broken)
    with pytest.raises(RuntimeError, match="crash"):
        ex.write_results("terrain", pd.DataFrame({"a": [3, 4, 5]}))
    monkeypatch.undo()
    monkeypatch.setenv("GO1STUDY_FAST", "1")
    monkeypatch.setenv("GO1STUDY_CACHE", str(cache))
    assert sorted(p.name for p in path.parent.iterdir()) == ["terrain.csv", "terrain.meta.json"]
    pd.testing.assert_frame_equal(pd.read_csv(path), old)


def test_missing_results_say_which_notebook_makes_them(cache, monkeypatch):
    monkeypatch.setenv("GO1STUDY_FAST", "1")
    with pytest.raises(FileNotFoundError, match="09_max_push"):
        ex.read_results("max_push")
    assert all(v is None for v in ex.load_results().values())


# ---------------------------------------------------------------- the paper's claims
def test_fmt_mean_std():
    assert ex.fmt_mean_std([]) == "—"
    assert ex.fmt_mean_std([0.5]) == "0.5 (n=1)"
    assert ex.fmt_mean_std([1.0, 3.0]) == "2 ± 1.41 (n=2)"
    assert ex.fmt_mean_std([1.0, 3.0, np.inf]) == "2 ± 1.41 (n=3; 1 ∞)"
    assert ex.fmt_mean_std([np.inf]) == "∞ (n=1)"


def test_push_aligned_removes_the_pre_push_trend_and_plots(cache):
    t = np.round(np.arange(0, 4.0, 0.02), 2)
    push = runner.push_along("+x", force_n=150.0, start_s=2.0, duration_s=0.2)
    x = 0.5 * t + np.where(t >= 2.0, 0.1, 0.0)  # walks at 0.5 m/s, jumps 0.1 m forward at the push
    traj = _fake_traj(pd.DataFrame({"t": t, "x": x, "vx": 0.5}), push=push)
    aligned = ex.push_aligned([traj])
    assert aligned.loc[aligned["t_from_push_s"] < 0, "deviation_m"].abs().max() < 1e-9
    assert aligned.loc[aligned["t_from_push_s"] > 0, "deviation_m"].to_numpy() == pytest.approx(0.1)
    import matplotlib

    matplotlib.use("Agg")
    fig = ex.plot_push_response(aligned, directions=["+x", "-x"], paper_deviation={"+x": {"RL": 0.4}})
    assert len(fig.axes) == 4 and all(ax.get_xlabel() and ax.get_ylabel() for ax in fig.axes)


def test_summary_table_orders_groups_and_rl_minus_mpc():
    trials = pd.DataFrame({"controller": ["MPC", "RL", "MPC", "RL"], "direction": ["-x", "-x", "+x", "+x"],
                           "settling_time_s": [1.0, 1.5, 0.8, np.inf]})
    table = ex.summary_table(trials, ["settling_time_s"], by=["direction", "controller"],
                             order={"direction": ["+x", "-x"], "controller": ["RL", "MPC"]})
    assert list(table.index) == [("+x", "RL"), ("+x", "MPC"), ("-x", "RL"), ("-x", "MPC")]
    assert table.loc[("+x", "RL"), "settling_time_s"] == "∞ (n=1)" and (table["n"] == 1).all()
    diff = ex.rl_minus_mpc(trials, "settling_time_s")
    assert diff["-x"] == pytest.approx(0.5) and np.isnan(diff["+x"])
    with pytest.raises(ValueError, match="lacks columns"):
        ex.summary_table(trials, ["cot"])


def test_monotonicity_violations():
    probes = pd.DataFrame({"controller": ["A"] * 3 + ["B"] * 3, "direction": "+x", "seed": 0,
                           "force_n": [0.0, 600.0, 300.0, 0.0, 600.0, 300.0],
                           "survived": [True, False, True, True, True, False]})
    bad = ex.monotonicity_violations(probes)
    assert list(bad["controller"]) == ["B"] and bad["survived_at_n"].iloc[0] == 600.0
    assert ex.monotonicity_violations(probes[probes["controller"] == "A"]).empty


def test_monotonicity_violations_keep_each_trained_policy_s_search_apart():
    # Policy 0 fails at 300 N, policy 1 survives 600 N: two monotone searches, not one broken one.
    probes = pd.DataFrame({"controller": "RL", "policy_seed": [0, 0, 1, 1], "direction": "+x", "seed": 100,
                           "force_n": [0.0, 300.0, 0.0, 600.0], "survived": [True, False, True, True]})
    assert ex.monotonicity_violations(probes).empty
    assert len(ex.monotonicity_violations(probes.drop(columns="policy_seed"))) == 1


def test_cumulative_energy_ends_at_the_metric_energy():
    t = np.arange(0, 2.0, 0.02)
    frame = pd.DataFrame({"t": t, "x": 0.5 * t, "y": 0.0, "tau_FL_calf": 2.0, "dq_FL_calf": np.where(t < 1, 3.0, -3.0)})
    energy = metrics.cumulative_energy(frame)
    expected = metrics.mechanical_energy(frame[["tau_FL_calf"]], frame[["dq_FL_calf"]], 0.02)
    assert energy["energy_j"].iloc[-1] == pytest.approx(expected) and energy["distance_m"].iloc[-1] == pytest.approx(
        0.5 * t[-1])
    assert metrics.cumulative_energy(frame, positive_only=False)["energy_j"].iloc[-1] == pytest.approx(2 * expected)


def test_recovery_definitions_are_the_docstring_verbatim():
    text = ex.recovery_definitions()
    assert text.startswith("* **fell**") and "**resumed walking**" in text and "Returns" not in text


def test_joint_usage_summary_starts_at_the_push(cache):
    sc = ex.push_scenario(0, "+x", force_n=20.0, duration_s=0.0, earliest_s=0.2, spread_s=0.0, after_push_s=0.2)
    out = ex.joint_usage_summary(ex.run_cached(ex.stand(), sc))
    assert out["window_start_s"] == 0.2 and 0.0 <= out["knee_torque_share"] <= 1.0
    walk = ex.run_cached(ex.stand(), _short(duration_s=0.4))
    assert ex.joint_usage_summary(walk, after_s=0.1)["window_start_s"] == 0.1


def test_push_study_runs_every_trial_and_counts_the_bar(cache, monkeypatch):
    monkeypatch.setenv("GO1STUDY_FAST", "1")  # results go under the cache, not data/results
    cfg = ex.PushStudyConfig(seeds=(100, 101), directions=("+x", "-x", "+y"),
                             push=ex.PushTrialConfig(force_n=40.0, earliest_s=0.3, spread_s=0.1, after_push_s=0.3))
    study = ex.push_study([ex.stand()], cfg, progress=False)
    assert len(study.scenarios) == 6 and len(study.trials) == 6 and len(study.trajectories) == 6
    assert set(study.paths) == {"x", "y"} and all(cache in p.parents for p in study.paths.values())
    assert set(ex.read_results("push_x")["direction"]) == {"+x", "-x"} and len(ex.read_results("push_y")) == 2
    assert ex.read_results_record("push_y")["config"]["push"]["force_n"] == 40.0
    # Standing still never gets back to 0.5 m/s: no trial meets the bar, every one is counted.
    table = ex.push_table(study.trials, ["+y", "+x", "-x"], ["stand"])
    assert [d for d, _ in table.index] == ["+y", "+x", "-x"]
    assert list(table["meets the push bar"]) == [0, 0, 0]
    assert list(table["n"]) == [2, 2, 2]


# ---------------------------------------------------------------- experiment configs
CONFIG_CLASSES = [ex.PushTrialConfig, ex.VideoConfig, ex.WalkStudyConfig, ex.PushStudyConfig, ex.MaxPushConfig,
                  ex.CotConfig, ex.TerrainConfig, ex.RecoveryConfig]


@pytest.mark.parametrize("cls", CONFIG_CLASSES, ids=lambda c: c.__name__)
def test_configs_have_paper_and_fast_presets_picked_by_fast_mode(cls, monkeypatch):
    paper, fast = cls.paper(), cls.fast()
    assert paper == cls() and fast != paper
    with pytest.raises(dataclasses.FrozenInstanceError):
        paper.__setattr__(dataclasses.fields(cls)[0].name, None)
    monkeypatch.setenv("GO1STUDY_FAST", "1")
    assert cls.study() == fast
    monkeypatch.delenv("GO1STUDY_FAST")
    assert cls.study() == paper


@pytest.mark.parametrize("cls", sorted(set(ex.CONFIGS.values()), key=lambda c: c.__name__), ids=lambda c: c.__name__)
def test_experiment_configs_run_on_evaluation_seeds(cls):
    from go1study import seeds

    for cfg in (cls.paper(), cls.fast()):
        found = [v for f in dataclasses.fields(cfg) for v in _seeds_of(getattr(cfg, f.name), f.name)]
        assert found and all(seeds.is_evaluation_seed(s) for s in found), (cls.__name__, found)


def _seeds_of(value, name):
    if dataclasses.is_dataclass(value):
        return [s for f in dataclasses.fields(value) for s in _seeds_of(getattr(value, f.name), f.name)]
    return list(value) if name == "seeds" else []


def test_function_defaults_come_from_the_configs():
    import inspect

    push = ex.PushTrialConfig()
    scenario = inspect.signature(ex.push_scenario).parameters
    for name in ("force_n", "duration_push_s", "earliest_s", "spread_s", "after_push_s"):
        assert scenario[name].default == getattr(push, name), name
    search = inspect.signature(ex.max_push_force).parameters
    for name, value in ex.MaxPushConfig().search_kwargs().items():
        assert search[name].default == value, name
    assert ex.PushStudyConfig().band_mps == ex.PUSH_RESPONSE["band"]
    assert ex.push_scenario(0, "+x", duration_s=0.0).duration_s == pytest.approx(
        ex.push_time(0) + push.duration_push_s + push.after_push_s)


@pytest.mark.parametrize("cls, field, value, match", [
    (ex.PushStudyConfig, "seeds", (), "PushStudyConfig.seeds"),
    (ex.PushStudyConfig, "directions", "+x", "PushStudyConfig.directions"),
    (ex.PushStudyConfig, "directions", ("up",), "PushStudyConfig.directions"),
    (ex.MaxPushConfig, "hi_n", 0.0, "MaxPushConfig.hi_n"),
    (ex.WalkStudyConfig, "warmup_s", 30.0, "WalkStudyConfig.warmup_s"),
    (ex.RecoveryConfig, "fall_direction", "z", "RecoveryConfig.fall_direction"),
    (ex.PushTrialConfig, "after_push_s", 0.0, "PushTrialConfig.after_push_s"),
    (ex.VideoConfig, "width", 4, "VideoConfig.width"),
])
def test_configs_reject_bad_values_naming_the_field(cls, field, value, match):
    with pytest.raises(ValueError, match=match):
        cls(**{field: value})


def test_terrain_scenes_and_max_push_search_follow_their_fields():
    cfg = ex.TerrainConfig(slippery_friction=0.15)
    assert cfg.scenes()["slippery"].foot_friction == 0.15 and set(cfg.scenes()) == {"flat", "slippery", "uneven"}
    assert ex.MaxPushConfig(tol_n=5.0).search_kwargs()["tol_n"] == 5.0
