"""Pick a headless OpenGL backend before MuJoCo is imported.

MuJoCo reads ``MUJOCO_GL`` once, at import time. On a machine with no display
(CI, a remote kernel) the default GLFW backend cannot create a context, so we
default to EGL there. A value the user set is never overridden.
"""

from __future__ import annotations

import os


def configure_headless_gl() -> str | None:
    """Set ``MUJOCO_GL=egl`` when it is unset and no display is available.

    Returns:
        The value of ``MUJOCO_GL`` after the call (``None`` if left unset).
    """
    if "MUJOCO_GL" not in os.environ and not os.environ.get("DISPLAY"):
        os.environ["MUJOCO_GL"] = "egl"
        # PyOpenGL must agree with MuJoCo on the platform.
        os.environ.setdefault("PYOPENGL_PLATFORM", "egl")
    return os.environ.get("MUJOCO_GL")
