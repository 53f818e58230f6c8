"""go1study: predictive-sampling MPC against PPO on a Unitree Go1 in MuJoCo.

Layout: ``model`` (Go1 and scenes), ``env`` (Gymnasium env), ``controllers``
(the controller protocol and a standing controller), ``runner`` (the one
closed loop with pushes, logging and failure detection), ``metrics``,
``render`` (offscreen video), ``planner`` (predictive sampling), ``rl`` (PPO),
``experiments`` (cached sweeps built from the pieces above).
"""

from go1study._gl import configure_headless_gl

configure_headless_gl()

__version__ = "0.1.0"

import gymnasium as _gym  # noqa: E402

if "go1study/Go1Walk-v0" not in _gym.registry:
    _gym.register(id="go1study/Go1Walk-v0", entry_point="go1study.env:Go1WalkEnv")
