"""The ablation tables: committed, up to date with their records, and naming real config fields."""

from __future__ import annotations

import json
import subprocess

import pandas as pd
import pytest

from go1study import ablations, costs, planner, rl
from go1study.paths import REPO_ROOT

NAMES = sorted(ablations.TABLES)


@pytest.mark.parametrize("name", NAMES)
def test_committed_table_is_what_the_script_writes(name):
    committed = ablations.read(name)
    pd.testing.assert_frame_equal(committed, ablations.frame(name))
    meta = json.loads((ablations.ABLATION_DIR / f"{name}.meta.json").read_text())
    assert meta == ablations.meta(name)
    assert meta["rows"] == len(committed) > 0
    assert list(meta["columns"]) == list(committed.columns)
    assert "python -m go1study.ablations write" in meta["written_by"]


def test_write_and_read_round_trip(tmp_path):
    paths = ablations.write(tmp_path)
    assert sorted(p.name for p in paths) == sorted([f"{n}.csv" for n in NAMES] + [f"{n}.meta.json" for n in NAMES])
    for name in NAMES:
        pd.testing.assert_frame_equal(ablations.read(name, root=tmp_path), ablations.frame(name))


def test_missing_table_names_the_command(tmp_path):
    with pytest.raises(FileNotFoundError, match="python -m go1study.ablations write"):
        ablations.read("planner", root=tmp_path)
    with pytest.raises(ValueError, match="ppo_recipe"):
        ablations.read("ppo")


@pytest.mark.parametrize("name", NAMES)
def test_every_row_says_how_and_where_it_was_measured(name):
    df = ablations.frame(name)
    assert (df["source"].str.len() > 20).all()
    assert df["commit"].str.fullmatch(r"[0-9a-f]{12}").all()
    assert df["chosen"].sum() >= 1
    assert (df.loc[df["chosen"], "changed_fields"] == "").all()
    counted = df[["walks_n", "push_n"]].notna().any(axis=1) | (df["notes"] != "")
    assert counted.all(), df.loc[~counted, "variant"].tolist()
    for n, k in [("walks_n", "walk_falls"), ("push_n", "push_falls"), ("push_n", "push_met_bar")]:
        both = df[n].notna() & df[k].notna()
        assert (df.loc[both, k] <= df.loc[both, n]).all()


def test_row_commits_are_in_the_history():
    shallow = subprocess.run(["git", "-C", str(REPO_ROOT), "rev-parse", "--is-shallow-repository"],
                             capture_output=True, text=True)
    if shallow.returncode != 0 or shallow.stdout.strip() != "false":
        pytest.skip("needs the full git history (not a git checkout, or a shallow clone)")
    commits = {c for name in NAMES for c in ablations.frame(name)["commit"]}
    for c in sorted(commits):
        ok = subprocess.run(["git", "-C", str(REPO_ROOT), "cat-file", "-e", f"{c}^{{commit}}"], capture_output=True)
        assert ok.returncode == 0, f"{c} is not a commit of this repository"


def _resolves(obj, path: str) -> bool:
    """Whether ``path`` (``a.b.c``) names a field of config ``obj``; ``cost.<term>.weight`` names a cost term."""
    parts = path.split(".")
    if parts[0] == "cost" and len(parts) == 3 and parts[2] == "weight":
        return parts[1] in costs.RESIDUALS
    for p in parts:
        if not hasattr(obj, p):
            return False
        obj = getattr(obj, p)
    return True


@pytest.mark.parametrize("name", NAMES)
def test_changed_fields_name_real_config_fields(name):
    base = {"ppo_recipe": rl.tuned()}.get(name, planner.tuned())
    for variant, changed in ablations.frame(name)[["variant", "changed_fields"]].itertuples(index=False):
        for item in filter(None, (s.strip() for s in changed.split(";"))):
            path, _, value = item.partition("=")
            assert value, f"{name}: {variant!r}: {item!r} is not field=value"
            assert _resolves(base, path), f"{name}: {variant!r}: {path!r} is not a config field"
