"""Offscreen rendering: frames at the video rate, the right size, not blank. Software GL is slow: keep it small."""

from __future__ import annotations

import os
import subprocess
import sys

import mujoco
import numpy as np
import pytest

from go1study import model as go1
from go1study import paths, render, runner
from go1study.controllers import StandController
from tests.conftest import compiled


@pytest.fixture(scope="module")
def pushed_trajectory():
    push = runner.Push(force_n=(150.0, 0.0, 0.0), start_s=0.2, duration_s=0.2)
    return runner.run(StandController(), runner.Scenario(duration_s=0.5, pushes=(push,)))


#: Imports go1study in a fresh interpreter and prints MUJOCO_GL as it was when ``mujoco`` was first imported.
_PROBE = """
import importlib.abc, os, sys
seen = []
class Probe(importlib.abc.MetaPathFinder):
    def find_spec(self, name, path=None, target=None):
        if name == "mujoco" and not seen:
            seen.append(os.environ.get("MUJOCO_GL", "<unset>"))
        return None
sys.meta_path.insert(0, Probe())
import go1study.render
print(seen[0] if seen else "<mujoco not imported>")
"""


def _gl_when_mujoco_loads(**env) -> str:
    clean = {k: v for k, v in os.environ.items() if k not in ("MUJOCO_GL", "DISPLAY", "PYOPENGL_PLATFORM")}
    out = subprocess.run([sys.executable, "-c", _PROBE], env={**clean, **env}, cwd=str(paths.REPO_ROOT),
                         capture_output=True, text=True, timeout=120, check=True)
    return out.stdout.strip().splitlines()[-1]


def test_headless_backend_is_chosen_before_mujoco_loads():
    assert _gl_when_mujoco_loads() == "egl"


@pytest.mark.parametrize("env, expected", [({"DISPLAY": ":0"}, "<unset>"), ({"MUJOCO_GL": "osmesa"}, "osmesa")],
                         ids=["display", "user-choice"])
def test_a_display_or_a_users_choice_is_left_alone(env, expected):
    assert _gl_when_mujoco_loads(**env) == expected


def test_trajectory_frames_at_the_video_rate(pushed_trajectory):
    frames = render.render_trajectory(compiled("flat"), pushed_trajectory.frame, fps=10, width=64, height=48)
    # 0.5 s at 10 fps: frames at 0.0, 0.1, ..., 0.5 s.
    assert len(frames) == 6
    for img in frames:
        assert img.shape == (48, 64, 3) and img.dtype == np.uint8
        assert img.std() > 5  # not blank
    # The push arrow (red) appears only while the push is on (0.2 s to 0.4 s).
    red = [int((img[..., 0].astype(int) - img[..., 1] > 60).sum()) for img in frames]
    assert red[2] > 0 and red[3] > 0
    assert red[0] == red[1] == red[5] == 0


def test_playback_speed_changes_the_frame_count(pushed_trajectory):
    frames = render.render_trajectory(compiled("flat"), pushed_trajectory.frame, fps=4, width=32, height=24,
                                      speed=2.0, show_push=False)
    assert len(frames) == 2  # every 0.5 s of simulated time


def test_render_state_of_every_scene(scene_name):
    model = compiled(scene_name)
    data = mujoco.MjData(model)
    go1.reset_to_home(model, data)
    img = render.render_state(model, data, width=48, height=32)
    assert img.shape == (32, 48, 3) and img.std() > 5
