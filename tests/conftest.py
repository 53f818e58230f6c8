"""Shared fixtures. Compiled models are cached per scene: compiling the uneven scene costs ~0.2 s."""

from __future__ import annotations

import functools

import pytest

import go1study  # noqa: F401  (registers the env and picks a headless GL backend before mujoco loads)
from go1study import model as go1


@functools.cache
def compiled(scene_name: str):
    """The default model of a scene, compiled once per test session (treat as read-only)."""
    return go1.make_model(scene_name)


@pytest.fixture(params=go1.SCENES)
def scene_name(request) -> str:
    """Every scene by name: tests that take it run once per scene."""
    return request.param


@pytest.fixture
def in_tmp_dir(tmp_path, monkeypatch):
    """Run in a temporary folder: MuJoCo writes MUJOCO_LOG.TXT into the working directory on warnings."""
    monkeypatch.chdir(tmp_path)
    return tmp_path


def pytest_collection_modifyitems(config, items):
    """Under pytest-xdist (``make test`` runs ``-n auto --dist loadgroup``) every notebook goes to one
    worker, in the order given: the results notebook reads the tables the notebooks before it write."""
    for item in items:
        if item.path.suffix == ".ipynb":
            item.add_marker(pytest.mark.xdist_group("notebooks"))
