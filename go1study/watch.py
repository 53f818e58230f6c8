"""Watch a controller walk, live, in MuJoCo's viewer.

    python -m go1study.watch --controller rl --scene flat --push +y:150:4.0

The trial is a :class:`go1study.runner.ClosedLoop`, the loop :func:`go1study.runner.run` drives:
the same model, controller and push code, only shown in ``mujoco.viewer.launch_passive`` as it
runs. A push is drawn as in the videos (:func:`go1study.render.add_push_arrow`). The arrow keys
push the trunk by hand (Up ``+x``, Down ``-x``, Left ``+y``, Right ``-y``; ``--key-force-n`` for
``--key-push-s``), Space pauses. The simulation never runs ahead of the wall clock; a controller
slower than real time (the MPC on a laptop) runs as fast as it can, and the window shows the
real-time factor reached. The window needs a display; without one the command says so and exits.
"""

from __future__ import annotations

import argparse
import collections
import os
import queue
import sys
import threading
import time
from dataclasses import dataclass

import numpy as np

from go1study import model as go1
from go1study import runner
from go1study._validate import check_choice, check_int, check_positive

CONTROLLERS = ("rl", "mpc")
PLANNERS = ("tuned", "refined", "paper")
#: GLFW key codes of the arrow keys and the push direction each one gives.
KEY_DIRECTIONS = {265: "+x", 264: "-x", 263: "+y", 262: "-y"}  # Up, Down, Left, Right
KEY_SPACE = 32
#: How often the window is redrawn at most (Hz).
SYNC_HZ = 30.0


@dataclass(frozen=True)
class WatchConfig:
    """What to watch: the controller, the scene, the pushes and when to stop."""

    controller: str = "rl"
    """``rl`` (the shipped PPO policy) or ``mpc`` (predictive sampling)."""
    scene: str = "flat"
    """``flat``, ``slippery`` or ``uneven``."""
    pushes: tuple[runner.Push, ...] = ()
    """Scheduled pushes, as in a :class:`~go1study.runner.Scenario`."""
    duration_s: float = 60.0
    """Simulated length of the trial (s); the window closes at its end."""
    max_steps: int | None = None
    """Stop after this many steps of the closed loop (one control or log period each); None: no limit."""
    planner: str = "tuned"
    """MPC only: the planner preset, ``tuned``, ``refined`` or ``paper`` (:mod:`go1study.planner`)."""
    key_force_n: float = 150.0
    """Force of a push by hand (N)."""
    key_push_s: float = 0.2
    """Length of a push by hand (s), the paper's 0.2 s by default."""
    command_vx_mps: float = 0.5
    """Commanded forward velocity (m/s)."""
    seed: int = 0
    """Seed of the trial (initial joint perturbation, sampled actions)."""

    def __post_init__(self):
        check_choice("WatchConfig.controller", self.controller, CONTROLLERS)
        check_choice("WatchConfig.scene", self.scene, go1.SCENES)
        check_choice("WatchConfig.planner", self.planner, PLANNERS)
        check_positive("WatchConfig.duration_s", self.duration_s)
        check_positive("WatchConfig.key_force_n", self.key_force_n)
        check_positive("WatchConfig.key_push_s", self.key_push_s)
        if self.max_steps is not None:
            check_int("WatchConfig.max_steps", self.max_steps, min_value=1)

    def scenario(self) -> runner.Scenario:
        return runner.Scenario(scene=self.scene, duration_s=self.duration_s, pushes=tuple(self.pushes),
                               command_vx_mps=self.command_vx_mps, seed=self.seed)


def parse_push(text: str) -> runner.Push:
    """A push from ``DIRECTION:FORCE_N:START_S[:DURATION_S]``, for example ``+x:150:4.0``."""
    parts = text.split(":")
    if len(parts) not in (3, 4) or parts[0] not in runner.PUSH_DIRECTIONS:
        raise ValueError(f"--push must be DIRECTION:FORCE_N:START_S[:DURATION_S] with DIRECTION one of "
                         f"{list(runner.PUSH_DIRECTIONS)}, for example +x:150:4.0; got {text!r}")
    try:
        numbers = [float(p) for p in parts[1:]]
    except ValueError:
        raise ValueError(f"--push {text!r}: FORCE_N, START_S and DURATION_S must be numbers") from None
    kwargs = {"duration_s": numbers[2]} if len(numbers) == 3 else {}
    return runner.push_along(parts[0], force_n=numbers[0], start_s=numbers[1], **kwargs)


def make_controller(cfg: WatchConfig):
    """The controller the study runs under that name: the shipped PPO policy, or the planner preset."""
    if cfg.controller == "rl":
        from go1study.rl import PPOController

        return PPOController()
    from go1study import planner

    return planner.MPCController(getattr(planner, cfg.planner)())


def display_problem() -> str | None:
    """Why no viewer window can open here, or None when one can."""
    if not os.environ.get("DISPLAY") and not os.environ.get("WAYLAND_DISPLAY"):
        return ("no display: DISPLAY is not set. The live viewer opens a window; run it on a desktop, "
                "or under a virtual display (`xvfb-run -a python -m go1study.watch ...`). "
                "For a video without a display, see go1study.render.render_trajectory.")
    import glfw

    if not glfw.init():
        return f"no display: GLFW cannot open a window on DISPLAY={os.environ.get('DISPLAY', '')!r}."
    # The viewer opens its window on a thread of its own and would wait forever for one that
    # cannot be made: try an invisible one first.
    glfw.window_hint(glfw.VISIBLE, glfw.FALSE)
    window = glfw.create_window(64, 64, "go1study.watch", None, None)
    glfw.default_window_hints()
    if not window:
        return (f"no OpenGL window on DISPLAY={os.environ.get('DISPLAY', '')!r}: the display has no GLX "
                "(under Xvfb, install Mesa's drivers: apt-get install libgl1-mesa-dri).")
    glfw.destroy_window(window)
    return None


class _RealTimeFactor:
    """Simulated seconds per wall second over the last ``window_s`` of wall time."""

    def __init__(self, window_s: float = 2.0):
        self.window_s = window_s
        self.samples: collections.deque[tuple[float, float]] = collections.deque()

    def add(self, wall_s: float, sim_s: float) -> None:
        self.samples.append((wall_s, sim_s))
        while len(self.samples) > 2 and wall_s - self.samples[0][0] > self.window_s:
            self.samples.popleft()

    def value(self) -> float | None:
        if len(self.samples) < 2:
            return None
        (w0, s0), (w1, s1) = self.samples[0], self.samples[-1]
        return (s1 - s0) / (w1 - w0) if w1 > w0 else None


def _status_line(loop: runner.ClosedLoop, cfg: WatchConfig, rtf: float | None, paused: bool) -> str:
    force = loop.push_force_n
    controller = "rl" if cfg.controller == "rl" else f"mpc ({cfg.planner})"
    parts = [controller, cfg.scene, f"t {loop.time_s:.2f} s",
             "real-time factor " + ("-" if rtf is None else f"{rtf:.2f}x")]
    if force.any():
        parts.append(f"push {(force ** 2).sum() ** 0.5:.0f} N")
    if paused or loop.failed:
        parts.append("PAUSED" if paused else "fell")
    return "   ".join(parts)


def _help_texts(cfg: WatchConfig) -> list:
    import mujoco

    keys = (f"arrows: push {cfg.key_force_n:g} N (Up +x, Down -x, Left +y, Right -y)   space: pause   "
            "tab, shift+tab: panels")
    return [(None, mujoco.mjtGridPos.mjGRID_BOTTOMLEFT, keys, None)]


def _draw(viewer, loop: runner.ClosedLoop, status: str) -> None:
    """The push arrow as in the videos, and the status line as a label floating above the trunk.

    A label in the user scene is redrawn with every frame at no cost to the loop, where the
    viewer's ``set_texts`` waits for the next frame to be drawn (a second in software rendering).
    """
    import mujoco

    from go1study.render import add_push_arrow

    scn = viewer.user_scn
    scn.ngeom = 0
    trunk = loop.data.xipos[loop.layout.trunk_body]
    if loop.push_force_n.any():
        add_push_arrow(scn, trunk, loop.push_force_n)
    g = scn.geoms[scn.ngeom]
    # A label is drawn only with a visible geom: a 4 mm dot marks where the line starts.
    mujoco.mjv_initGeom(g, mujoco.mjtGeom.mjGEOM_SPHERE, np.full(3, 0.004), trunk + np.array([0.0, 0.0, 0.3]),
                        np.eye(3).ravel(), np.array([1.0, 0.2, 0.1, 1.0], dtype=np.float32))
    g.label = status[:99]  # mjvGeom.label holds 100 characters
    scn.ngeom += 1


def _follow(viewer, loop: runner.ClosedLoop) -> None:
    """Track the trunk from the front-left, as the videos' follow camera does."""
    import mujoco

    cam = viewer.cam
    cam.type = mujoco.mjtCamera.mjCAMERA_TRACKING
    cam.trackbodyid = loop.layout.trunk_body
    cam.distance, cam.azimuth, cam.elevation = 1.6, 110.0, -15.0


def watch(cfg: WatchConfig) -> runner.Trajectory:
    """Run the trial in the viewer until it ends, ``max_steps`` is reached or the window is closed."""
    import mujoco.viewer

    loop = runner.ClosedLoop(make_controller(cfg), cfg.scenario())
    keys: queue.SimpleQueue[int] = queue.SimpleQueue()
    # Called on the viewer's thread: hand the key over to this loop, which owns the simulation.
    with mujoco.viewer.launch_passive(loop.model, loop.data, key_callback=keys.put, show_left_ui=False,
                                      show_right_ui=False) as viewer:
        _follow(viewer, loop)
        viewer.set_texts(_help_texts(cfg))
        steps, walked_s = _drive(viewer, loop, cfg, keys)
    # Closing only asks the viewer's thread to stop: let it destroy its window before GLFW is
    # terminated at exit, or X reports a swap on a destroyed window.
    for thread in threading.enumerate():
        if thread is not threading.current_thread() and thread.daemon and thread.is_alive():
            thread.join(timeout=5.0)
    traj = loop.trajectory()
    fell = f"fell at {traj.failure_time_s:.2f} s ({traj.failure_reason})" if traj.failed else "did not fall"
    rtf = loop.time_s / walked_s if walked_s > 0 else float("inf")
    print(f"stopped at {loop.time_s:.2f} s simulated after {steps} steps; {fell}; real-time factor {rtf:.2f}",
          flush=True)
    return traj


def _drive(viewer, loop: runner.ClosedLoop, cfg: WatchConfig, keys: queue.SimpleQueue) -> tuple[int, float]:
    """Step, pace and redraw until the end; returns the steps taken and the wall time not paused (s)."""
    rtf = _RealTimeFactor()
    paused, steps, last_sync, opened, walked_s = False, 0, -1.0, False, 0.0
    wall0, sim0 = time.perf_counter(), loop.time_s
    while viewer.is_running() and not loop.done and (cfg.max_steps is None or steps < cfg.max_steps):
        while not keys.empty():
            key = keys.get()
            if key == KEY_SPACE:
                if not paused:
                    walked_s += time.perf_counter() - wall0
                paused = not paused
                wall0, sim0 = time.perf_counter(), loop.time_s
            elif key in KEY_DIRECTIONS and not paused:
                _push_by_hand(loop, cfg, KEY_DIRECTIONS[key])
        if not paused:
            loop.step()
            steps += 1
            # Never ahead of the wall clock; a slower controller just runs as fast as it can.
            ahead = (loop.time_s - sim0) - (time.perf_counter() - wall0)
            if ahead > 0:
                time.sleep(ahead)
            now = time.perf_counter()
            rtf.add(now, loop.time_s)
        else:
            time.sleep(1.0 / SYNC_HZ)
            now = time.perf_counter()
        if now - last_sync >= 1.0 / SYNC_HZ or loop.done:
            with viewer.lock():
                _draw(viewer, loop, _status_line(loop, cfg, rtf.value(), paused))
            viewer.sync()
            last_sync = now
            if not opened:
                print(f"viewer open: {cfg.controller} on {cfg.scene}", flush=True)
                opened = True
    if not paused:
        walked_s += time.perf_counter() - wall0
    return steps, walked_s


def _push_by_hand(loop: runner.ClosedLoop, cfg: WatchConfig, direction: str) -> None:
    start = loop.time_s
    if start + cfg.key_push_s > cfg.duration_s:
        return
    loop.add_push(runner.push_along(direction, force_n=cfg.key_force_n, start_s=round(start, 9),
                                    duration_s=cfg.key_push_s))
    print(f"push by hand: {direction} {cfg.key_force_n:g} N at {start:.2f} s", flush=True)


def _parser() -> argparse.ArgumentParser:
    d = WatchConfig()
    p = argparse.ArgumentParser(prog="python -m go1study.watch", description=__doc__.split("\n\n")[0],
                                epilog="Keys: arrows push the trunk by hand, space pauses. Needs a display.")
    p.add_argument("--controller", choices=CONTROLLERS, default=d.controller, help="rl (the shipped PPO policy) "
                   "or mpc (predictive sampling)")
    p.add_argument("--scene", choices=go1.SCENES, default=d.scene)
    p.add_argument("--push", action="append", default=[], metavar="DIR:FORCE_N:START_S[:DURATION_S]",
                   help="a scheduled push, for example +x:150:4.0 (repeatable; DIR is +x, -x, +y or -y)")
    p.add_argument("--duration-s", type=float, default=d.duration_s, help="simulated length of the trial (s)")
    p.add_argument("--max-steps", type=int, default=None, help="stop after this many closed-loop steps")
    p.add_argument("--planner", choices=PLANNERS, default=d.planner, help="the MPC's planner preset")
    p.add_argument("--key-force-n", type=float, default=d.key_force_n, help="force of a push by hand (N)")
    p.add_argument("--seed", type=int, default=d.seed)
    return p


def main(argv=None) -> int:
    args = _parser().parse_args(argv)
    try:
        cfg = WatchConfig(controller=args.controller, scene=args.scene,
                          pushes=tuple(parse_push(p) for p in args.push), duration_s=args.duration_s,
                          max_steps=args.max_steps, planner=args.planner, key_force_n=args.key_force_n,
                          seed=args.seed)
        cfg.scenario()  # pushes inside the trial, on the physics step
    except (TypeError, ValueError) as err:
        print(f"go1study.watch: {err}", file=sys.stderr)
        return 2
    problem = display_problem()
    if problem:
        print(f"go1study.watch: {problem}", file=sys.stderr)
        return 3
    watch(cfg)
    return 0


if __name__ == "__main__":
    sys.exit(main())
