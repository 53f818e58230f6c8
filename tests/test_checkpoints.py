"""The checkpoint rule: snapshots during training, the ranking, and the choice that ships one."""

from __future__ import annotations

import dataclasses
import json

import pandas as pd
import pytest

from go1study import checkpoints, rl, training

#: Three rollouts of 2 envs x 64 steps, snapshots after the first and the second.
TINY = dataclasses.replace(rl.tuned(), total_timesteps=384, n_envs=2, n_steps=64, batch_size=64, n_epochs=1,
                           checkpoint_timesteps=(128, 256))


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    return rl.train(TINY, tmp_path_factory.mktemp("run"), progress=False)


def test_training_saves_a_policy_folder_at_each_checkpoint(run):
    dirs = training.checkpoint_dirs(run)
    assert [json.loads((d / "meta.json").read_text())["total_timesteps"] for d in dirs] == [128, 256]
    for d in dirs:
        assert rl.load_config(d) == TINY
        rl.PPOController(d)  # each one loads and can act
    # Snapshots of a learning run differ from each other and from the final policy.
    weights = {(d / "model.zip").read_bytes() for d in [*dirs, run]}
    assert len(weights) == 3


def _scores(**cols):
    base = {"candidate": ["a", "b", "c"], "timesteps": [1, 2, 3], "walk_falls": [0, 0, 0],
            "walk_vx_min_mps": [0.5] * 3, "walk_vx_max_mps": [0.5] * 3, "heading_drift_deg": [0.5] * 3,
            "push_falls": [0, 0, 0],
            "push_missed": [0, 0, 0]}
    return pd.DataFrame({**base, **cols})


@pytest.mark.parametrize("cols, best", [
    ({}, "c"),  # all equal: the latest
    ({"push_falls": [0, 1, 1], "push_missed": [0, 1, 1]}, "a"),
    ({"push_falls": [1, 0, 0], "push_missed": [1, 5, 3]}, "a"),  # 1 fall (penalty 2) beats 3 misses
    ({"push_falls": [1, 0, 0], "push_missed": [1, 5, 2]}, "c"),  # and ties with 2 misses: fewer falls win
    ({"push_falls": [2, 0, 0], "push_missed": [10, 79, 30]}, "a"),  # few falls and many misses is no winner
    ({"push_falls": [0, 3, 3], "push_missed": [0, 3, 3], "walk_falls": [1, 0, 0]}, "c"),  # a walk fell
    ({"push_falls": [0, 3, 3], "push_missed": [0, 3, 3], "walk_vx_min_mps": [0.44, 0.5, 0.5]}, "c"),  # too slow
    ({"push_falls": [3, 0, 2], "push_missed": [3, 0, 2], "walk_vx_max_mps": [0.5, 0.56, 0.5]}, "c"),  # too fast
    ({"heading_drift_deg": [0.5, 2.9, 3.1]}, "b"),  # the latest turns too far
    ({"heading_drift_deg": [0.5, 3.0, -3.8]}, "a"),  # 3 deg is over the bar, in either direction
])
def test_rank_prefers_walks_in_the_band_then_fewer_pushes_missing_the_bar_then_later(cols, best):
    ranked = checkpoints.rank(_scores(**cols))
    assert ranked.loc[0, "candidate"] == best
    assert list(ranked["rank"]) == [1, 2, 3]


def test_the_choice_may_not_use_evaluation_seeds():
    with pytest.raises(ValueError, match=r"ChoiceConfig\.push_seeds.*tuning seeds"):
        checkpoints.ChoiceConfig(push_seeds=(0, 100))
    with pytest.raises(ValueError, match=r"ChoiceConfig\.walk_seeds"):
        checkpoints.ChoiceConfig(walk_seeds=())


def test_choose_ships_the_winner_and_records_every_candidate(run, tmp_path):
    import shutil

    folder = tmp_path / "run"
    shutil.copytree(run, folder)
    final_weights = (folder / "model.zip").read_bytes()
    ranked = checkpoints.choose(folder, checkpoints.ChoiceConfig.fast(), progress=False)
    # Three candidates: the two snapshots and the final policy, kept under checkpoints/ first.
    assert len(ranked) == 3 and ranked["chosen"].sum() == 1
    final = training.checkpoint_dir(folder, 384)
    assert (final / "model.zip").read_bytes() == final_weights
    winner = folder / "checkpoints" / ranked.loc[0, "candidate"]
    assert (folder / "model.zip").read_bytes() == (winner / "model.zip").read_bytes()
    assert (folder / "vecnormalize.pkl").read_bytes() == (winner / "vecnormalize.pkl").read_bytes()
    meta = json.loads((folder / "meta.json").read_text())
    assert meta["chosen_checkpoint"] == winner.name and meta["trained_timesteps"] == 384
    assert meta["total_timesteps"] == int(ranked.loc[0, "timesteps"])
    assert all(s < 100 for s in meta["choice_seeds"]["push"] + meta["choice_seeds"]["walk"])
    table = pd.read_csv(folder / checkpoints.CHOICE_FILE)
    assert list(table["candidate"]) == list(ranked["candidate"])
    assert (table["pushes_n"] == 4).all() and (table["walks_n"] == 1).all()
    # Idempotent: a second choice over the same candidates picks the same one.
    again = checkpoints.choose(folder, checkpoints.ChoiceConfig.fast(), progress=False)
    assert list(again["candidate"]) == list(ranked["candidate"])
    assert (folder / "model.zip").read_bytes() == (winner / "model.zip").read_bytes()


def test_choose_needs_a_training_folder(tmp_path):
    with pytest.raises(FileNotFoundError, match="--preset chosen"):
        checkpoints.choose(tmp_path)


def test_transfer_sets_each_candidates_evaluation_beside_its_tuning_scores(run, tmp_path):
    import shutil

    folder = tmp_path / "ppo_chosen_s0"
    shutil.copytree(run, folder)
    ranked = checkpoints.choose(folder, checkpoints.ChoiceConfig.fast(), progress=False)
    table = checkpoints.transfer([folder], n_seeds=1, progress=False)
    assert len(table) == len(ranked) == 3
    assert set(table["candidate"]) == set(ranked["candidate"])
    assert (table["recipe"] == "chosen").all() and (table["policy_seed"] == TINY.seed).all()
    assert table["chosen"].sum() == 1 and table["final"].sum() == 1
    assert table.loc[table["final"], "timesteps"].item() == 384
    assert (table["evaluation_pushes_n"] == 4).all() and (table["evaluation_walks_n"] == 1).all()
    assert (table["tuning_pushes_n"] == 4).all()
    path = checkpoints.write_transfer(table, [folder], path=tmp_path / "t.csv")
    assert pd.read_csv(path).shape == table.shape
    meta = json.loads(path.with_suffix(".meta.json").read_text())
    assert meta["runs"]["ppo_chosen_s0"]["meta"]["trained_timesteps"] == 384
    assert meta["runs"]["ppo_chosen_s0"]["config"]["checkpoint_timesteps"] == [128, 256]
    # Merging keeps the other runs' rows and records and replaces the run's own.
    other = table.assign(policy="ppo_other")
    checkpoints.write_transfer(other, [], path=path, merge=True)
    checkpoints.write_transfer(table, [folder], path=path, merge=True)
    merged = pd.read_csv(path)
    assert sorted(merged["policy"].unique()) == ["ppo_chosen_s0", "ppo_other"] and len(merged) == 2 * len(table)
    assert set(json.loads(path.with_suffix(".meta.json").read_text())["runs"]) == {"ppo_chosen_s0"}


def test_transfer_needs_a_chosen_folder(run):
    with pytest.raises(FileNotFoundError, match="checkpoints choose"):
        checkpoints.transfer([run], n_seeds=1)


def test_transfer_checks_every_folder_name_before_any_trial(run, tmp_path, monkeypatch):
    import shutil

    good, bad = tmp_path / "ppo_chosen", tmp_path / "chosen_s1"
    for folder in (good, bad):
        shutil.copytree(run, folder)
        (folder / checkpoints.CHOICE_FILE).write_text("candidate\n")

    def no_trials(*args, **kwargs):
        raise AssertionError("a trial ran before the folder names were checked")

    monkeypatch.setattr(checkpoints, "_tally", no_trials)
    with pytest.raises(ValueError, match=r"'chosen_s1' is not named ppo_<recipe>"):
        checkpoints.transfer([good, bad], n_seeds=1)


def _transfer_table(tuning, evaluation):
    n = len(tuning)
    return pd.DataFrame({"candidate": [f"c{i}" for i in range(n)], "policy_seed": [0] * n,
                         "timesteps": list(range(n)), "tuning_push_missed": tuning,
                         "tuning_push_falls": [0] * n, "tuning_pushes_n": [80] * n,
                         "evaluation_push_missed": evaluation, "evaluation_push_falls": [0] * n,
                         "evaluation_pushes_n": [40] * n})


def test_penalty_rates_are_per_push_with_falls_counted_twice():
    t = _transfer_table([8, 40], [4, 20])
    t.loc[0, "tuning_push_falls"] = 8
    rates = checkpoints.penalty_rates(t)
    assert list(rates["tuning_penalty_per_push"]) == [0.2, 0.5]
    assert list(rates["evaluation_penalty_per_push"]) == [0.1, 0.5]


def test_transfer_agreement_tells_a_ranking_that_carries_from_one_that_does_not():
    same = checkpoints.transfer_agreement(_transfer_table([1, 5, 9, 20, 30, 44, 60], [0, 3, 4, 11, 16, 20, 35]))
    assert same["rho"] == pytest.approx(1.0) and same["n"] == 7 and same["p_value"] < 0.01
    flipped = checkpoints.transfer_agreement(_transfer_table([1, 5, 9, 20, 30, 44, 60], [35, 20, 16, 11, 4, 3, 0]))
    assert flipped["rho"] == pytest.approx(-1.0)
    assert flipped["ci95_low"] <= flipped["rho"] <= flipped["ci95_high"]
    with pytest.raises(ValueError, match="at least 3 candidates"):
        checkpoints.transfer_agreement(_transfer_table([1, 2], [1, 2]))
    # The same candidate in two runs (a longer run repeats a shorter one) counts once.
    twice = _transfer_table([1, 5, 9, 20], [0, 3, 4, 11])
    assert checkpoints.transfer_agreement(pd.concat([twice, twice.iloc[:2]]))["n"] == 4


def test_transfer_agreement_compares_heading_drift_by_its_size_on_either_side():
    t = _transfer_table([1, 2, 3, 4, 5], [1, 2, 3, 4, 5])
    t["tuning_heading_drift_deg"] = [0.5, -1.0, 2.0, -3.0, 4.0]  # signs differ: the size is the drift
    t["evaluation_heading_drift_deg"] = [0.4, 1.1, -2.2, 2.9, 4.5]
    drift = checkpoints.transfer_agreement(t, measure="heading_drift")
    assert drift["rho"] == pytest.approx(1.0) and drift["measure"] == "heading_drift"
    t["evaluation_heading_drift_deg"] = [4.5, 2.9, 2.2, 1.1, 0.4]
    assert checkpoints.transfer_agreement(t, measure="heading_drift")["rho"] == pytest.approx(-1.0)
    with pytest.raises(ValueError, match=r"measure must be one of \['push_penalty', 'heading_drift'\], got 'vx'"):
        checkpoints.transfer_agreement(t, measure="vx")


def test_picks_applies_a_rule_to_each_run_of_the_transfer_table():
    t = _transfer_table([0, 0, 0], [0, 0, 0])
    t = pd.concat([t, t.assign(policy_seed=1)], ignore_index=True).assign(recipe="r")
    for side in ("tuning", "evaluation"):
        t[f"{side}_walk_falls"], t[f"{side}_walk_vx_min_mps"], t[f"{side}_walk_vx_max_mps"] = 0, 0.5, 0.5
    t["tuning_heading_drift_deg"] = [0.5, 1.0, 3.5, 0.5, 0.5, 0.5]
    gated = checkpoints.picks(t)
    assert list(gated["candidate"]) == ["c1", "c2"]  # seed 0's latest turns too far; seed 1 keeps its latest
    assert list(checkpoints.picks(t, drift_limit_deg=float("inf"))["candidate"]) == ["c2", "c2"]


def test_every_folder_of_a_run_records_the_commit_it_started_with(tmp_path, monkeypatch):
    import itertools

    from go1study import runner

    counter = itertools.count()
    monkeypatch.setattr(runner, "git_commit", lambda: f"commit{next(counter)}")
    out = rl.train(TINY, tmp_path / "run", progress=False)
    commits = {json.loads((d / "meta.json").read_text())["git_commit"] for d in [*training.checkpoint_dirs(out), out]}
    assert commits == {"commit0"}


def test_a_rewritten_table_does_not_record_its_own_write_as_a_dirty_checkout(tmp_path, monkeypatch):
    import subprocess

    from go1study.experiments import results

    repo = tmp_path / "repo"
    repo.mkdir()
    run = lambda *a: subprocess.run(["git", "-C", str(repo), *a], check=True, capture_output=True)  # noqa: E731
    table = pd.DataFrame({"policy": ["ppo_a"], "candidate": ["step_1"]})
    path = repo / "t.csv"
    table.to_csv(path, index=False)
    run("init", "-q")
    run("add", "t.csv")
    run("-c", "user.name=t", "-c", "user.email=t@t", "commit", "-q", "-m", "one")
    monkeypatch.setattr(results, "REPO_ROOT", repo)
    checkpoints.write_transfer(table.assign(candidate="step_2"), [], path=path)
    assert pd.read_csv(path)["candidate"].tolist() == ["step_2"]
    assert json.loads(path.with_suffix(".meta.json").read_text())["git_dirty"] is False
