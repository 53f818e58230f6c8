"""The live viewer: options, no-display message, and a real window under Xvfb with a screenshot of the robot."""

from __future__ import annotations

import os
import shutil
import struct
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from go1study import paths, runner, watch


def test_parse_push():
    p = watch.parse_push("+x:150:4.0")
    assert p == runner.push_along("+x", force_n=150.0, start_s=4.0)
    assert watch.parse_push("-y:80:1.5:0.1").duration_s == pytest.approx(0.1)
    for bad in ["+z:150:4", "+x:150", "+x:a:1", "+x:1:2:3:4"]:
        with pytest.raises(ValueError, match="push"):
            watch.parse_push(bad)


def test_config_names_the_bad_field():
    with pytest.raises(ValueError, match="WatchConfig.controller"):
        watch.WatchConfig(controller="ppo")
    with pytest.raises(ValueError, match="WatchConfig.scene"):
        watch.WatchConfig(scene="ice")
    with pytest.raises(ValueError, match="WatchConfig.max_steps"):
        watch.WatchConfig(max_steps=0)
    scenario = watch.WatchConfig(scene="uneven", duration_s=3.0, pushes=(watch.parse_push("+y:100:1"),)).scenario()
    assert scenario.scene.name == "uneven" and scenario.duration_s == 3.0 and len(scenario.pushes) == 1


def test_real_time_factor_over_a_window():
    rtf = watch._RealTimeFactor(window_s=1.0)
    assert rtf.value() is None
    for i in range(30):
        rtf.add(wall_s=0.1 * i, sim_s=0.05 * i)
    assert rtf.value() == pytest.approx(0.5)
    assert rtf.samples[-1][0] - rtf.samples[0][0] <= 1.0 + 1e-9


def _cli(args, env=None, timeout=120):
    return subprocess.run([sys.executable, "-m", "go1study.watch", *args], capture_output=True, text=True,
                          timeout=timeout, env=env, cwd=paths.REPO_ROOT)


def test_help_works_without_a_display():
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    out = _cli(["--help"], env=env)
    assert out.returncode == 0, out.stderr
    for option in ("--controller", "--scene", "--push", "--duration-s", "--max-steps"):
        assert option in out.stdout


def test_no_display_exits_with_a_message_that_says_so():
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    out = _cli(["--controller", "rl", "--scene", "flat", "--max-steps", "5"], env=env)
    assert out.returncode == 3
    assert "no display" in out.stderr and "xvfb-run" in out.stderr
    assert "Traceback" not in out.stderr


def test_bad_push_is_refused_before_anything_opens():
    out = _cli(["--push", "+x:150:99", "--duration-s", "5"])
    assert out.returncode == 2 and "duration_s" in out.stderr


def read_xwd(raw: bytes) -> np.ndarray:
    """An ``xwd`` dump (ZPixmap, 24 or 32 bits per pixel) as an RGB array."""
    header = struct.unpack(">25I", raw[:100])
    header_size, width, height = header[0], header[4], header[5]
    byte_order, bits_per_pixel, bytes_per_line, ncolors = header[7], header[11], header[12], header[19]
    assert bits_per_pixel in (24, 32), f"unexpected xwd depth {bits_per_pixel}"
    start = header_size + 12 * ncolors
    px = np.frombuffer(raw[start:start + bytes_per_line * height], dtype=np.uint8).reshape(height, bytes_per_line)
    px = px[:, : width * bits_per_pixel // 8].reshape(height, width, bits_per_pixel // 8)
    return px[..., [2, 1, 0]] if byte_order == 0 else px[..., -3:]


def _free_display() -> int:
    for n in range(71, 200):
        if not Path(f"/tmp/.X{n}-lock").exists() and not Path(f"/tmp/.X11-unix/X{n}").exists():
            return n
    pytest.skip("no free X display number")


@pytest.fixture()
def xvfb():
    exe = shutil.which("Xvfb")
    if exe is None:
        pytest.skip("Xvfb is missing: `apt-get install xvfb` to run the viewer test")
    n = _free_display()
    proc = subprocess.Popen([exe, f":{n}", "-screen", "0", "1024x640x24", "-nolisten", "tcp"],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 30
    while not Path(f"/tmp/.X11-unix/X{n}").exists():
        if proc.poll() is not None or time.monotonic() > deadline:
            proc.kill()
            pytest.skip(f"Xvfb did not start on :{n}")
        time.sleep(0.1)
    yield f":{n}"
    proc.terminate()
    proc.wait(timeout=10)


def _wait_for(proc, lines: list[str], text: str, timeout_s: float) -> bool:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        line = proc.stdout.readline()
        if line:
            lines.append(line)
            if text in line:
                return True
        elif proc.poll() is not None:
            return False
    return False


def _screenshot(display: str) -> np.ndarray:
    raw = subprocess.run(["xwd", "-root", "-silent", "-display", display], capture_output=True, timeout=30,
                         check=True).stdout
    return read_xwd(raw)


def _shows_the_robot(image: np.ndarray) -> bool:
    """A lit scene (thousands of shades) with the Go1 in it: its black body is a blob of dark grey.

    The root window around the viewer is pure black and the floor is blue-grey, so dark neutral
    pixels that are not pure black are the robot and its shadow.
    """
    px = image.reshape(-1, 3).astype(int)
    hi, lo = px.max(axis=1), px.min(axis=1)
    robot = (hi > 6) & (hi < 50) & (hi - lo <= 8)
    return len(np.unique(px, axis=0)) > 1000 and robot.mean() > 0.01


def test_viewer_opens_steps_and_shows_the_robot(xvfb):
    if shutil.which("xwd") is None:
        pytest.skip("xwd is missing: `apt-get install x11-apps` to take the viewer's screenshot")
    env = dict(os.environ, DISPLAY=xvfb, MUJOCO_GL="glfw")
    env.pop("WAYLAND_DISPLAY", None)
    # 1500 steps of the policy's 0.02 s: 30 s simulated, with a scheduled push at 0.5 s; long
    # enough that the viewer still runs when the key is pressed on a loaded machine.
    proc = subprocess.Popen([sys.executable, "-m", "go1study.watch", "--controller", "rl", "--scene", "flat",
                             "--push", "+y:150:0.5", "--duration-s", "30", "--max-steps", "1500"],
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, env=env,
                            cwd=paths.REPO_ROOT)
    lines: list[str] = []
    try:
        opened = _wait_for(proc, lines, "viewer open", 180)
        if not opened and proc.poll() == 3 and "no OpenGL window" in "".join(lines):
            pytest.skip("Xvfb runs without GLX here: `apt-get install libgl1-mesa-dri`")
        assert opened, "".join(lines)
        first = None
        for _ in range(30):  # the first frames may still be the loading screen
            time.sleep(1.0)
            first = _screenshot(xvfb)
            if _shows_the_robot(first):
                break
        assert _shows_the_robot(first), "the viewer's window does not show the robot"
        xdotool = shutil.which("xdotool")
        if xdotool:  # a push by hand: the Left arrow pushes along +y
            window = subprocess.run([xdotool, "search", "--name", "MuJoCo"], capture_output=True, text=True,
                                    env=env, timeout=30).stdout.split()
            if window:
                subprocess.run([xdotool, "windowfocus", window[0], "key", "Left"], env=env, timeout=30)
        time.sleep(3.0)
        later = _screenshot(xvfb)
        # It steps: the walk moves the robot between the two screenshots.
        assert (later != first).any(axis=-1).mean() > 0.01
        assert _wait_for(proc, lines, "stopped at", 300), "".join(lines)
        assert proc.wait(timeout=60) == 0, "".join(lines)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    output = "".join(lines)
    assert "stopped at 30.00 s simulated after 1500 steps" in output, output
    if xdotool and window:
        assert "push by hand: +y 150 N" in output, output
