"""Offscreen video of a trajectory or a scene.

Frames are captured at the video rate (``fps``), not at every physics step:
the trajectory is replayed by setting the logged ``qpos`` at each frame time
and running forward kinematics. Show the result with
``mediapy.show_video(frames, fps=fps)``. Importing this module points mediapy
at the ffmpeg binary of ``imageio-ffmpeg`` when no ``ffmpeg`` is on the PATH.

With no GPU, MuJoCo renders in software (EGL on Mesa's llvmpipe): about 0.2 to
0.5 s per frame on a 2-core machine, whatever the size, so keep videos short.
"""

from __future__ import annotations

import shutil

from go1study._gl import configure_headless_gl

configure_headless_gl()

import mujoco  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

from go1study._validate import check_bool, check_int, check_positive  # noqa: E402

DEFAULT_CAMERA = "follow"


def configure_ffmpeg() -> str | None:
    """Give mediapy an ffmpeg: the one on the PATH, else the binary that ``imageio-ffmpeg`` ships.

    Returns:
        The ffmpeg path mediapy will use, or None when there is none.
    """
    import mediapy

    found = shutil.which("ffmpeg")
    if found is None:
        try:
            import imageio_ffmpeg

            found = imageio_ffmpeg.get_ffmpeg_exe()
        except (ImportError, RuntimeError):
            return None
        mediapy.set_ffmpeg(found)
    return found


configure_ffmpeg()
_QPOS_COLS = [f"qpos_{i}" for i in range(19)]
#: Distance (m) between the push arrow's tip and the trunk CoM it points at.
_ARROW_GAP_M = 0.22


def _check_model(model) -> None:
    if not isinstance(model, mujoco.MjModel):
        raise TypeError(f"model must be a mujoco.MjModel (go1study.model.make_model(...)), got {type(model).__name__}")


def _check_camera(camera, model: mujoco.MjModel) -> None:
    if isinstance(camera, bool) or not isinstance(camera, (str, int, np.integer)):
        raise TypeError(f"camera must be a camera name or id, got {camera!r}")
    names = [model.camera(i).name for i in range(model.ncam)]
    if isinstance(camera, str) and camera not in names:
        raise ValueError(f"camera must be one of {names} (or an id in -1..{model.ncam - 1}), got {camera!r}")
    if not isinstance(camera, str) and not -1 <= int(camera) < model.ncam:
        raise ValueError(f"camera id must be in -1..{model.ncam - 1} (-1 is the free camera), got {camera!r}")


def _check_size(width: int, height: int, model: mujoco.MjModel) -> None:
    check_int("width", width, min_value=16, max_value=int(model.vis.global_.offwidth))
    check_int("height", height, min_value=16, max_value=int(model.vis.global_.offheight))


def _scene_option() -> mujoco.MjvOption:
    opt = mujoco.MjvOption()
    opt.flags[mujoco.mjtVisFlag.mjVIS_CONTACTPOINT] = False
    return opt


def render_trajectory(model: mujoco.MjModel, frame: pd.DataFrame, *, fps: float = 30.0, width: int = 480,
                      height: int = 360, camera: str | int = DEFAULT_CAMERA, show_push: bool = True,
                      speed: float = 1.0) -> list[np.ndarray]:
    """Render a runner trajectory offscreen.

    Args:
        model: the model the trajectory was run on (``go1study.model.make_model(scenario.scene)``).
        frame: the trajectory frame (needs ``t`` and ``qpos_0..18``).
        fps: video frame rate; frames are sampled every ``speed / fps`` simulated seconds.
        width, height: image size in pixels.
        camera: camera name or id (``follow`` tracks the robot).
        show_push: draw an arrow on the trunk while a push is applied.
        speed: playback speed (1 = real time).

    Returns:
        A list of ``(height, width, 3)`` uint8 frames.
    """
    _check_model(model)
    fps = check_positive("fps", fps)
    speed = check_positive("speed", speed)
    _check_size(width, height, model)
    _check_camera(camera, model)
    check_bool("show_push", show_push)
    if not isinstance(frame, pd.DataFrame):
        raise TypeError(f"frame must be a pandas DataFrame (a runner Trajectory.frame), got {type(frame).__name__}")
    missing = [c for c in ["t", *_QPOS_COLS] if c not in frame.columns]
    if missing:
        raise ValueError(f"frame lacks columns {missing[:3]}...; pass a go1study.runner Trajectory.frame")
    if len(frame) == 0:
        raise ValueError("frame is empty: nothing to render")
    t = frame["t"].to_numpy()
    times = np.arange(t[0], t[-1] + 1e-9, speed / fps)
    rows = np.clip(np.searchsorted(t, times), 0, len(t) - 1)
    qpos = frame[_QPOS_COLS].to_numpy()
    push = frame[["push_fx", "push_fy", "push_fz"]].to_numpy() if "push_fx" in frame else None
    data = mujoco.MjData(model)
    trunk = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "trunk")
    frames = []
    opt = _scene_option()
    with mujoco.Renderer(model, height=height, width=width) as renderer:
        for r in rows:
            data.qpos[:19] = qpos[r]
            mujoco.mj_forward(model, data)
            renderer.update_scene(data, camera=camera, scene_option=opt)
            if show_push and push is not None and np.linalg.norm(push[r]) > 0:
                add_push_arrow(renderer.scene, data.xipos[trunk], push[r])
            frames.append(renderer.render().copy())
    return frames


def add_push_arrow(scn: mujoco.MjvScene, at: np.ndarray, force: np.ndarray) -> None:
    """Draw a push as the videos show it: a red arrow along ``force`` ending short of ``at`` (the CoM).

    Its length grows with the force, up to 300 N; the live viewer draws into its ``user_scn`` with it.
    """
    if scn.ngeom >= scn.maxgeom:
        return
    length = 0.15 + 0.35 * min(1.0, np.linalg.norm(force) / 300.0)
    unit = force / np.linalg.norm(force)
    # The arrow points at the CoM but stops short of it: the trunk (0.38 m long) would hide it.
    tip = at - _ARROW_GAP_M * unit
    tail = tip - length * unit
    g = scn.geoms[scn.ngeom]
    mujoco.mjv_initGeom(g, mujoco.mjtGeom.mjGEOM_ARROW, np.zeros(3), np.zeros(3), np.zeros(9),
                        np.array([1.0, 0.2, 0.1, 1.0], dtype=np.float32))
    mujoco.mjv_connector(g, mujoco.mjtGeom.mjGEOM_ARROW, 0.025, tail, tip)
    scn.ngeom += 1


def render_state(model: mujoco.MjModel, data: mujoco.MjData, *, width: int = 480, height: int = 360,
                 camera: str | int = DEFAULT_CAMERA) -> np.ndarray:
    """One image of the current state of ``data``."""
    _check_model(model)
    if not isinstance(data, mujoco.MjData):
        raise TypeError(f"data must be a mujoco.MjData, got {type(data).__name__}")
    _check_size(width, height, model)
    _check_camera(camera, model)
    with mujoco.Renderer(model, height=height, width=width) as renderer:
        renderer.update_scene(data, camera=camera, scene_option=_scene_option())
        return renderer.render().copy()
