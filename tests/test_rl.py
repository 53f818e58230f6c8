"""PPO: config validation, presets, a tiny training run and its folder, the runner adapter, the shipped policy."""

from __future__ import annotations

import dataclasses
import json
import re
import shutil
import subprocess
import sys

import numpy as np
import pandas as pd
import pytest

from go1study import paths, rl, runner, seeds, training
from go1study import env as go1env
from go1study import model as go1

#: A training run of a few hundred steps: 2 envs × 64 steps per rollout, 2 rollouts.
TINY = dataclasses.replace(rl.tuned(), total_timesteps=256, n_envs=2, n_steps=64, batch_size=64, n_epochs=1)
POLICY_FILES = ("model.zip", "vecnormalize.pkl", "config.json", "meta.json", "learning_curve.csv")


@pytest.fixture(scope="module")
def tiny_policy(tmp_path_factory):
    return rl.train(TINY, tmp_path_factory.mktemp("tiny_policy"), progress=False)


def test_tiny_training_writes_a_self_describing_folder(tiny_policy):
    for name in POLICY_FILES:
        assert (tiny_policy / name).is_file(), name
    meta = json.loads((tiny_policy / "meta.json").read_text())
    assert meta["seed"] == TINY.seed
    assert meta["total_timesteps"] >= TINY.total_timesteps
    assert meta["wall_time_s"] > 0 and meta["steps_per_s"] > 0
    # The wall time splits into the rollouts and the policy updates between them.
    assert meta["rollout_wall_s"] > 0 and meta["update_wall_s"] > 0
    assert meta["rollout_wall_s"] + meta["update_wall_s"] == pytest.approx(meta["wall_time_s"], rel=0.05)
    for key in ("package_version", "git_commit", "sb3_version", "torch_version", "mujoco_version"):
        assert meta[key], key
    curve = pd.read_csv(tiny_policy / "learning_curve.csv")
    assert list(curve.columns) == ["timesteps", "wall_s", "ep_reward_mean", "ep_length_mean", "episodes"]
    assert len(curve) == 2  # one row per rollout
    assert curve["timesteps"].is_monotonic_increasing


def test_load_config_round_trips(tiny_policy):
    assert rl.load_config(tiny_policy) == TINY


def test_update_threads_apply_to_the_updates_only(tmp_path, monkeypatch):
    import torch
    from stable_baselines3 import PPO

    seen = []
    original = PPO.train
    monkeypatch.setattr(PPO, "train", lambda self: (seen.append(torch.get_num_threads()), original(self))[1])
    before = torch.get_num_threads()
    rl.train(dataclasses.replace(TINY, vec_env="dummy", rollouts="sb3", update_threads=2), tmp_path, progress=False)
    assert seen == [2, 2]  # one update per rollout, on two threads
    assert torch.get_num_threads() == TINY.torch_threads
    torch.set_num_threads(before)


def test_a_final_learning_rate_makes_the_updates_step_smaller_down_to_it(tmp_path, monkeypatch):
    from stable_baselines3 import PPO

    seen = []
    original = PPO.train
    monkeypatch.setattr(PPO, "train", lambda self: (original(self), seen.append(
        self.policy.optimizer.param_groups[0]["lr"]))[0])
    cfg = dataclasses.replace(TINY, vec_env="dummy", rollouts="sb3", learning_rate=1e-3, learning_rate_final=0.0,
                              total_timesteps=4 * TINY.n_envs * TINY.n_steps)
    rl.train(cfg, tmp_path, progress=False)
    assert seen == pytest.approx([7.5e-4, 5e-4, 2.5e-4, 0.0])  # set from the fraction left before each update
    assert rl.load_config(tmp_path).learning_rate_final == 0.0
    assert training.learning_rate_schedule(TINY) == TINY.learning_rate  # None: constant, as before


def test_annealed_is_heading_with_a_falling_step_size_and_late_candidates():
    cfg = rl.annealed()
    assert dataclasses.replace(cfg, learning_rate_final=None, checkpoint_timesteps=()) == rl.heading()
    assert cfg.learning_rate_final == 0.0 and cfg.total_timesteps == rl.tuned().total_timesteps
    assert cfg.checkpoint_timesteps[0] > cfg.total_timesteps // 2


def test_pushed_is_heading_under_harder_pushes_with_late_candidates():
    cfg, base = rl.pushed(), rl.heading()
    assert cfg.env.push.min_force_n == 150.0 > base.env.push.min_force_n
    assert cfg.env.push.max_force_n > base.env.push.max_force_n
    assert dataclasses.replace(cfg, env=base.env, checkpoint_timesteps=()) == base
    assert cfg.checkpoint_timesteps == rl.annealed().checkpoint_timesteps


def test_wideheading_is_wide_with_the_heading_penalty_and_late_candidates():
    cfg = rl.wideheading()
    assert cfg.env == rl.heading().env
    assert dataclasses.replace(cfg, env=rl.wide().env, checkpoint_timesteps=()) == rl.wide()
    assert cfg.checkpoint_timesteps == rl.LATE_CHECKPOINTS


def test_softheading_is_tuned_with_a_milder_heading_penalty_and_late_candidates():
    cfg, tuned = rl.softheading(), rl.tuned()
    assert rl.heading().env.reward.heading < cfg.env.reward.heading < tuned.env.reward.heading
    assert dataclasses.replace(cfg, env=tuned.env, checkpoint_timesteps=()) == tuned
    assert cfg.checkpoint_timesteps == rl.LATE_CHECKPOINTS


def test_fallpenalty_is_heading_with_a_costly_fall_and_late_candidates():
    cfg, base = rl.fallpenalty(), rl.heading()
    assert cfg.env.reward.termination == rl.FALL_PENALTY < 100 * base.env.reward.termination < 0
    assert dataclasses.replace(cfg, env=base.env, checkpoint_timesteps=()) == base
    assert cfg.checkpoint_timesteps == rl.LATE_CHECKPOINTS


def test_net256_is_heading_with_wider_layers_and_late_candidates():
    cfg, base = rl.net256(), rl.heading()
    assert cfg.net_arch == (256, 256) and base.net_arch == (128, 128)
    assert dataclasses.replace(cfg, net_arch=base.net_arch, checkpoint_timesteps=()) == base
    assert cfg.checkpoint_timesteps == rl.LATE_CHECKPOINTS


def test_chosen_is_heading_with_snapshots_before_the_end():
    cfg = rl.chosen()
    assert dataclasses.replace(cfg, checkpoint_timesteps=()) == rl.heading()
    assert len(cfg.checkpoint_timesteps) >= 3 and cfg.checkpoint_timesteps[-1] < cfg.total_timesteps


def test_long_is_chosen_trained_twice_as_long_with_later_candidates():
    cfg = rl.long()
    assert cfg.total_timesteps == 2 * rl.chosen().total_timesteps
    assert dataclasses.replace(cfg, total_timesteps=rl.chosen().total_timesteps,
                               checkpoint_timesteps=rl.chosen().checkpoint_timesteps) == rl.chosen()
    assert cfg.checkpoint_timesteps[0] > rl.chosen().total_timesteps


def test_wide_is_tuned_with_more_shorter_segments():
    wide, tuned = rl.wide(), rl.tuned()
    assert wide.n_envs * wide.n_steps == tuned.n_envs * tuned.n_steps  # the same samples per update
    assert wide.n_envs > tuned.n_envs and wide.update_threads == 0
    assert dataclasses.replace(wide, n_envs=tuned.n_envs, n_steps=tuned.n_steps, update_threads=None) == tuned


def test_ppo_controller_runs_through_the_runner(tiny_policy):
    ctl = rl.PPOController(tiny_policy)
    traj = runner.run(ctl, runner.Scenario(duration_s=0.3, seed=2))
    assert len(traj.frame) == 16
    assert np.isfinite(traj.frame.select_dtypes("number").to_numpy()).all()
    assert traj.meta["controller"]["controller"] == "ppo"
    # Targets stay inside home ± action scale: actions are clipped to [-1, 1].
    act = ctl.act(model=None, data=_data_at_home())
    assert np.all(np.abs(act - go1.HOME_JOINTS) <= TINY.env.action_scale_rad + 1e-9)


def _data_at_home():
    import mujoco

    m = go1.make_model("flat")
    d = mujoco.MjData(m)
    go1.reset_to_home(m, d)
    return d


def test_ppo_controller_is_deterministic(tiny_policy):
    a, b = (runner.run(rl.PPOController(tiny_policy), runner.Scenario(duration_s=0.2, seed=1)) for _ in range(2))
    pd.testing.assert_frame_equal(a.frame, b.frame)


def test_ppo_controller_rejects_another_timestep(tiny_policy):
    sc = runner.Scenario(duration_s=0.1, model=go1.ModelConfig(timestep_s=0.005), log_dt_s=0.02)
    with pytest.raises(ValueError, match="timestep"):
        runner.run(rl.PPOController(tiny_policy), sc)


def test_missing_policy_says_how_to_make_one(tmp_path):
    with pytest.raises(FileNotFoundError, match="python -m go1study.rl train"):
        rl.PPOController(tmp_path / "nothing")


def test_a_folder_trained_with_normalization_needs_its_statistics(tiny_policy, tmp_path):
    folder = tmp_path / "no_norm"
    shutil.copytree(tiny_policy, folder)
    (folder / "vecnormalize.pkl").unlink()
    with pytest.raises(FileNotFoundError, match=r"no_norm/vecnormalize\.pkl is missing.*normalize_obs"
                                                r".*python -m go1study.rl train --preset tuned --out"):
        rl.PPOController(folder)
    # Trained without observation normalization, the folder needs no statistics to act.
    cfg = json.loads((folder / "config.json").read_text())
    (folder / "config.json").write_text(json.dumps({**cfg, "normalize_obs": False, "normalize_reward": False}))
    assert rl.PPOController(folder).obs_mean is None


def test_the_shipped_policy_loads_and_acts():
    shipped = paths.POLICY_DIR / "ppo_longfall"
    for name in POLICY_FILES:
        assert (shipped / name).is_file(), f"{shipped / name} missing"
    ctl = rl.PPOController()
    assert ctl.policy_dir == shipped
    assert ctl.obs_mean is not None and ctl.obs_mean.shape == (go1env.OBS_DIM,)
    traj = runner.run(ctl, runner.Scenario(duration_s=0.5))
    assert not traj.failed
    # Trained for the whole run; the weights are the checkpoint the rule chose on tuning seeds.
    meta = json.loads((shipped / "meta.json").read_text())
    cfg = rl.load_config(shipped)
    assert meta["trained_timesteps"] >= cfg.total_timesteps
    assert meta["total_timesteps"] >= min(cfg.checkpoint_timesteps)
    chosen_on = meta["choice_seeds"]["push"] + meta["choice_seeds"]["walk"]
    assert meta["chosen_checkpoint"] and all(s in seeds.TUNING_SEEDS for s in chosen_on)


@pytest.mark.parametrize("recipe, preset", [("tuned", rl.tuned), ("long", rl.long), ("longfall", rl.longfall)])
def test_the_shipped_policies_were_trained_with_their_preset(recipe, preset):
    for seed in (0, 1, 2):
        name = f"ppo_{recipe}" if seed == 0 else f"ppo_{recipe}_s{seed}"
        assert rl.load_config(paths.POLICY_DIR / name) == dataclasses.replace(preset(), seed=seed), name


def test_cli_trains_a_preset(tmp_path):
    rl.main(["train", "--preset", "paper", "--timesteps", "128", "--out", str(tmp_path), "--seed", "3"])
    cfg = rl.load_config(tmp_path)
    assert cfg == dataclasses.replace(rl.paper(), total_timesteps=128, seed=3)
    assert json.loads((tmp_path / "meta.json").read_text())["seed"] == 3


def test_two_saves_into_one_folder_at_once_both_succeed_and_leave_no_temporary_files(tiny_policy, tmp_path):
    # Two notebooks may train the same config into the same cache folder at once.
    from concurrent.futures import ThreadPoolExecutor

    from stable_baselines3 import PPO

    model = PPO.load(str(tiny_policy / "model.zip"), device="cpu")
    venv = training.make_vec_env(TINY)
    try:
        with ThreadPoolExecutor(2) as pool:
            futures = [pool.submit(training.save_policy, tmp_path, model, venv, TINY, 1.0, pd.DataFrame({"a": [1]}))
                       for _ in range(4)]
            for f in futures:
                f.result()
    finally:
        venv.close()
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(POLICY_FILES)
    assert rl.load_config(tmp_path) == TINY
    assert rl.PPOController(tmp_path).obs_mean is not None


def test_training_leaves_the_distribution_checks_as_it_found_them(tmp_path):
    import torch

    before = torch.distributions.Distribution._validate_args
    rl.train(dataclasses.replace(TINY, total_timesteps=128), tmp_path, progress=False)
    assert torch.distributions.Distribution._validate_args == before


# --------------------------------------------------------------------------------------
# Presets and validation
# --------------------------------------------------------------------------------------
def test_paper_preset_is_the_papers_ppo():
    cfg = rl.paper()
    assert (cfg.learning_rate, cfg.n_steps, cfg.clip_range, cfg.total_timesteps) == (5.9e-4, 128, 0.2, 1_000_000)
    # Everything else is stable-baselines3's default.
    sb3 = {"batch_size": 64, "n_epochs": 10, "gamma": 0.99, "gae_lambda": 0.95, "ent_coef": 0.0, "vf_coef": 0.5,
           "max_grad_norm": 0.5, "net_arch": (64, 64), "log_std_init": 0.0, "n_envs": 1}
    assert {k: getattr(cfg, k) for k in sb3} == sb3


def test_heading_preset_is_tuned_with_a_stronger_heading_penalty_only():
    tuned, heading = rl.tuned(), rl.heading()
    assert heading.env.reward.heading == 20 * tuned.env.reward.heading < 0
    assert heading == dataclasses.replace(tuned, env=dataclasses.replace(
        tuned.env, reward=dataclasses.replace(tuned.env.reward, heading=heading.env.reward.heading)))


def test_tuned_preset_trains_with_pushes_on_many_envs():
    cfg = rl.tuned()
    assert cfg.n_envs >= 8 and cfg.vec_env == "batched"
    assert cfg.env.push.enabled and cfg.env.push.max_force_n >= 150.0
    assert cfg.batch_size <= cfg.n_steps * cfg.n_envs


@pytest.mark.parametrize("preset", sorted(rl.PRESETS))
def test_presets_are_ppo_configs(preset):
    assert isinstance(rl.PRESETS[preset](), rl.PPOConfig)


BAD = {
    "timesteps zero": ({"total_timesteps": 0}, ValueError, "total_timesteps"),
    "timesteps float": ({"total_timesteps": 1e6}, TypeError, "total_timesteps"),
    "n_envs zero": ({"n_envs": 0}, ValueError, "n_envs"),
    "vec_env unknown": ({"vec_env": "ray"}, ValueError, "vec_env"),
    "workers negative": ({"n_workers": -1}, ValueError, "n_workers"),
    "more workers than envs": ({"n_envs": 2, "n_workers": 3}, ValueError, "n_workers"),
    "learning rate zero": ({"learning_rate": 0.0}, ValueError, "learning_rate"),
    "final learning rate above the first": ({"learning_rate": 1e-4, "learning_rate_final": 1e-3}, ValueError,
                                            "learning_rate_final"),
    "final learning rate negative": ({"learning_rate_final": -1e-5}, ValueError, "learning_rate_final"),
    "n_steps one": ({"n_steps": 1}, ValueError, "n_steps"),
    "batch one": ({"batch_size": 1}, ValueError, "batch_size"),
    "epochs zero": ({"n_epochs": 0}, ValueError, "n_epochs"),
    "gamma above one": ({"gamma": 1.5}, ValueError, "gamma"),
    "gae lambda negative": ({"gae_lambda": -0.1}, ValueError, "gae_lambda"),
    "clip zero": ({"clip_range": 0.0}, ValueError, "clip_range"),
    "entropy negative": ({"ent_coef": -0.01}, ValueError, "ent_coef"),
    "seed negative": ({"seed": -1}, ValueError, "seed"),
    "threads zero": ({"torch_threads": 0}, ValueError, "torch_threads"),
    "update threads negative": ({"update_threads": -1}, ValueError, "update_threads"),
    "empty net": ({"net_arch": ()}, ValueError, "net_arch"),
    "net of floats": ({"net_arch": (64.0, 64)}, ValueError, "net_arch"),
    "env not a config": ({"env": "flat"}, TypeError, "env"),
    "checkpoint past the end": ({"total_timesteps": 1000, "checkpoint_timesteps": (500, 1000)}, ValueError,
                                "checkpoint_timesteps"),
    "checkpoints out of order": ({"checkpoint_timesteps": (2000, 1000)}, ValueError, "checkpoint_timesteps"),
    "checkpoints a list": ({"checkpoint_timesteps": [1000]}, ValueError, "checkpoint_timesteps"),
}


@pytest.mark.parametrize("fields, error, name", BAD.values(), ids=BAD.keys())
def test_bad_ppo_config_names_the_field(fields, error, name):
    with pytest.raises(error, match=rf"PPOConfig\.{name}"):
        rl.PPOConfig(**fields)


def test_train_rejects_a_non_config(tmp_path):
    with pytest.raises(TypeError, match="PPOConfig"):
        rl.train({"n_envs": 2}, tmp_path)


def test_bench_train_prints_the_ratio_last():
    out = subprocess.run([sys.executable, str(paths.REPO_ROOT / "benchmarks" / "bench_train.py"),
                          "--timesteps", "128", "--raw-steps", "32", "--n-envs", "2", "--n-steps", "64",
                          "--vec-env", "workers,batched", "--rollouts", "sb3,workers"],
                         capture_output=True, text=True, timeout=240, check=True)
    lines = [line.strip() for line in out.stdout.strip().splitlines()]
    assert re.fullmatch(r"ratio train/raw: \d+\.\d\d", lines[-1]), lines[-1]
    # One measurement per vectorized env and collection (workers collect only from the batched env),
    # side by side, then the speedup of each over the first.
    assert sum(line.startswith("raw vec-env steps/s") for line in lines) == 3
    assert sum(line.startswith("PPO training env steps/s") for line in lines) == 3
    assert any(re.fullmatch(r"training speedup tuned batched/tuned workers: \d+\.\d\d", line) for line in lines)
    assert any(re.fullmatch(r"training speedup tuned batched\+worker_rollouts/tuned workers: \d+\.\d\d", line)
               for line in lines)
    assert sum(bool(re.fullmatch(r"of its wall time: rollouts \d+\.\d s, policy updates \d+\.\d s", line))
               for line in lines) == 3


def test_bench_train_compares_presets_side_by_side():
    out = subprocess.run([sys.executable, str(paths.REPO_ROOT / "benchmarks" / "bench_train.py"),
                          "--timesteps", "128", "--raw-steps", "32", "--n-envs", "2", "--n-steps", "64",
                          "--vec-env", "batched", "--preset", "tuned,wide", "--rollouts", "sb3"],
                         capture_output=True, text=True, timeout=180, check=True)
    lines = [line.strip() for line in out.stdout.strip().splitlines()]
    assert [line.split(":")[0] for line in lines if line.startswith("preset ")] == ["preset tuned", "preset wide"]
    assert any("update threads 0" in line for line in lines if line.startswith("preset wide"))
    assert any(re.fullmatch(r"training speedup wide batched/tuned batched: \d+\.\d\d", line) for line in lines)


def test_bench_train_rejects_an_unknown_collection():
    out = subprocess.run([sys.executable, str(paths.REPO_ROOT / "benchmarks" / "bench_train.py"),
                          "--rollouts", "sb3,gpu"], capture_output=True, text=True, timeout=60)
    assert out.returncode != 0 and "'gpu'" in out.stderr and "sb3, workers" in out.stderr


def test_bench_train_rejects_an_unknown_vec_env():
    out = subprocess.run([sys.executable, str(paths.REPO_ROOT / "benchmarks" / "bench_train.py"),
                          "--vec-env", "dummy,ray"], capture_output=True, text=True, timeout=60)
    assert out.returncode != 0 and "'ray'" in out.stderr and "dummy, workers, batched, subproc" in out.stderr


def test_the_training_command_line_writes_a_policy(tmp_path):
    out = subprocess.run([sys.executable, "-m", "go1study.rl", "train", "--preset", "fast", "--timesteps", "512",
                          "--out", str(tmp_path / "p")], capture_output=True, text=True, timeout=180)
    assert out.returncode == 0, out.stderr[-2000:]
    assert rl.load_config(tmp_path / "p") == dataclasses.replace(rl.fast(), total_timesteps=512)


def test_the_training_command_line_saves_checkpoints_every_n_steps(tmp_path):
    out = subprocess.run([sys.executable, "-m", "go1study.rl", "train", "--preset", "fast", "--timesteps", "2048",
                          "--checkpoint-every", "512", "--no-choose", "--out", str(tmp_path / "p")],
                         capture_output=True, text=True, timeout=180)
    assert out.returncode == 0, out.stderr[-2000:]
    assert rl.load_config(tmp_path / "p").checkpoint_timesteps == (512, 1024, 1536)
    assert [d.name for d in training.checkpoint_dirs(tmp_path / "p")] == \
        ["step_000000512", "step_000001024", "step_000001536"]
    bad = subprocess.run([sys.executable, "-m", "go1study.rl", "train", "--preset", "fast", "--checkpoint-every", "0",
                          "--out", str(tmp_path / "q")], capture_output=True, text=True, timeout=180)
    assert bad.returncode != 0 and "--checkpoint-every must be a positive" in bad.stderr
