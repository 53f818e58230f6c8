"""Every public function rejects bad input with an error that names the field and the value.

Each case is ``(call, exception, pattern)``: the message must match ``pattern``,
which names the field and the offending value (and usually what is allowed).
"""

from __future__ import annotations

import math

import gymnasium as gym
import mujoco
import numpy as np
import pandas as pd
import pytest

from go1study import configdoc, metrics, render, runner
from go1study import env as go1env
from go1study import model as go1
from go1study.controllers import StandController
from tests.conftest import compiled

NAN, INF = math.nan, math.inf
P = runner.Push
S = runner.Scenario


def _frame() -> pd.DataFrame:
    t = np.arange(0.0, 1.0, 0.02)
    frame = pd.DataFrame(0.0, index=range(len(t)), columns=runner.COLUMNS)
    frame["t"] = t
    frame["qpos_2"] = 0.27
    frame["qpos_3"] = 1.0
    return frame


T = np.arange(0.0, 5.0, 0.01)
V = np.zeros_like(T)
TAU = np.ones((10, 12))

CASES = {
    # ---- scenes and the model
    "unknown scene": (lambda: go1.scene("icy"), ValueError, r"scene name must be one of .*'icy'"),
    "scene name not a string": (lambda: go1.scene(3), ValueError, r"scene name .* got 3"),
    "unknown scene field": (lambda: go1.scene("flat", colour="red"), ValueError, r"unknown field.*colour"),
    "negative friction": (lambda: go1.scene("slippery", foot_friction=-0.1), ValueError,
                          r"SceneConfig\.foot_friction must be > 0\.0, got -0\.1"),
    "zero friction": (lambda: go1.scene("flat", foot_friction=0.0), ValueError, r"foot_friction must be > 0\.0, got 0\.0"),
    "nan friction": (lambda: go1.scene("flat", foot_friction=NAN), ValueError, r"foot_friction must be finite, got nan"),
    "friction as text": (lambda: go1.scene("flat", foot_friction="low"), TypeError,
                         r"foot_friction must be a real number, got 'low'"),
    "negative amplitude": (lambda: go1.scene("uneven", terrain_amplitude_m=-0.01), ValueError,
                           r"terrain_amplitude_m must be >= 0\.0, got -0\.01"),
    "huge amplitude": (lambda: go1.scene("uneven", terrain_amplitude_m=2.0), ValueError,
                       r"terrain_amplitude_m must be <= 0\.3, got 2\.0"),
    "float seed": (lambda: go1.scene("uneven", terrain_seed=1.5), TypeError, r"terrain_seed must be an integer, got 1\.5"),
    "negative seed": (lambda: go1.scene("uneven", terrain_seed=-1), ValueError, r"terrain_seed must be >= 0, got -1"),
    "unknown SceneConfig name": (lambda: go1.SceneConfig(name="ice"), ValueError, r"SceneConfig\.name .*'ice'"),
    "zero timestep": (lambda: go1.ModelConfig(timestep_s=0.0), ValueError, r"ModelConfig\.timestep_s must be > 0\.0, got 0\.0"),
    "negative kp": (lambda: go1.ModelConfig(kp=-5.0), ValueError, r"ModelConfig\.kp must be > 0\.0, got -5\.0"),
    "negative kv": (lambda: go1.ModelConfig(kv=-1.0), ValueError, r"ModelConfig\.kv must be >= 0\.0, got -1\.0"),
    "infinite torque limit": (lambda: go1.ModelConfig(knee_torque_limit_nm=INF), ValueError,
                              r"knee_torque_limit_nm must be finite, got inf"),
    "zero solver iterations": (lambda: go1.ModelConfig(solver_iterations=0), ValueError,
                               r"solver_iterations must be >= 1, got 0"),
    "collision flag as text": (lambda: go1.ModelConfig(feet_only_collisions="yes"), TypeError,
                               r"feet_only_collisions must be a bool, got 'yes'"),
    "unknown friction cone": (lambda: go1.ModelConfig(friction_cone="square"), ValueError,
                              r"ModelConfig\.friction_cone must be one of \['elliptic', 'pyramidal'\], got 'square'"),
    "spec from a number": (lambda: go1.make_spec(42), TypeError, r"scene_cfg must be a SceneConfig .* got 42"),
    "model from unknown scene": (lambda: go1.make_model("icy"), ValueError, r"scene name .*'icy'"),
    "model config wrong type": (lambda: go1.make_model("flat", "fast"), TypeError, r"model_cfg must be a ModelConfig, got 'fast'"),
    "heightfield too small": (lambda: go1.fractal_heightfield(nrow=1, ncol=4, seed=0), ValueError, r"nrow must be >= 2, got 1"),
    # ---- pushes
    "nan force": (lambda: P(force_n=(NAN, 0.0, 0.0), start_s=1.0), ValueError, r"Push\.force_n must be finite, got \(nan"),
    "infinite force": (lambda: P(force_n=(0.0, INF, 0.0), start_s=1.0), ValueError, r"Push\.force_n must be finite, got .*inf"),
    "force as text": (lambda: P(force_n="big", start_s=1.0), TypeError, r"Push\.force_n must be a sequence of 3 numbers, got 'big'"),
    "force of two components": (lambda: P(force_n=(1.0, 2.0), start_s=1.0), ValueError, r"Push\.force_n must have shape \(3,\).*\(1\.0, 2\.0\)"),
    "scalar force": (lambda: P(force_n=100.0, start_s=1.0), TypeError, r"Push\.force_n .* got 100\.0"),
    "negative push start": (lambda: P(force_n=(1.0, 0.0, 0.0), start_s=-1.0), ValueError, r"Push\.start_s must be >= 0\.0, got -1\.0"),
    "zero push duration": (lambda: P(force_n=(1.0, 0.0, 0.0), start_s=1.0, duration_s=0.0), ValueError,
                           r"Push\.duration_s must be > 0\.0, got 0\.0"),
    "negative push duration": (lambda: P(force_n=(1.0, 0.0, 0.0), start_s=1.0, duration_s=-0.2), ValueError,
                               r"Push\.duration_s must be > 0\.0, got -0\.2"),
    "nan push start": (lambda: P(force_n=(1.0, 0.0, 0.0), start_s=NAN), ValueError, r"Push\.start_s must be finite, got nan"),
    "unknown push direction": (lambda: runner.push_along("up", force_n=10.0, start_s=1.0), ValueError,
                               r"direction must be one of .*'up'"),
    "negative push magnitude": (lambda: runner.push_along("+x", force_n=-5.0, start_s=1.0), ValueError,
                                r"force_n must be >= 0\.0, got -5\.0"),
    "nan push magnitude": (lambda: runner.push_along("+x", force_n=NAN, start_s=1.0), ValueError, r"force_n must be finite, got nan"),
    # ---- scenarios
    "zero duration": (lambda: S(duration_s=0.0), ValueError, r"Scenario\.duration_s must be > 0\.0, got 0\.0"),
    "negative duration": (lambda: S(duration_s=-3.0), ValueError, r"Scenario\.duration_s must be > 0\.0, got -3\.0"),
    "infinite duration": (lambda: S(duration_s=INF), ValueError, r"Scenario\.duration_s must be finite, got inf"),
    "duration as text": (lambda: S(duration_s="10"), TypeError, r"Scenario\.duration_s must be a real number, got '10'"),
    "scenario unknown scene": (lambda: S(scene="icy"), ValueError, r"scene name .*'icy'"),
    "scenario scene wrong type": (lambda: S(scene=3), TypeError, r"Scenario\.scene must be a SceneConfig .* got 3"),
    "scenario model wrong type": (lambda: S(model="default"), TypeError, r"Scenario\.model must be a ModelConfig, got 'default'"),
    "push after the episode": (lambda: S(duration_s=2.0, pushes=(P(force_n=(1.0, 0.0, 0.0), start_s=5.0),)), ValueError,
                               r"Scenario\.pushes\[0\] ends at 5\.2 s, after the trial's duration_s=2 s"),
    "push running past the end": (lambda: S(duration_s=2.0, pushes=(P(force_n=(1.0, 0.0, 0.0), start_s=1.9),)), ValueError,
                                  r"Scenario\.pushes\[0\] ends at 2\.1 s"),
    "push off the physics grid": (lambda: S(duration_s=2.0, pushes=(P(force_n=(1.0, 0.0, 0.0), start_s=1.005),)), ValueError,
                                  r"Scenario\.pushes\[0\]\.start_s must be a multiple of the physics step 0\.01 s, got 1\.005"),
    "push duration off the grid": (lambda: S(duration_s=2.0, pushes=(P(force_n=(1.0, 0.0, 0.0), start_s=1.0, duration_s=0.015),)),
                                   ValueError, r"Scenario\.pushes\[0\]\.duration_s must be a multiple .* got 0\.015"),
    "pushes not Push objects": (lambda: S(pushes=[(100.0, 0.0, 0.0)]), TypeError, r"Scenario\.pushes must be a tuple of Push, got \[\(100\.0"),
    "single push not in a tuple": (lambda: S(pushes=P(force_n=(1.0, 0.0, 0.0), start_s=1.0)), TypeError,
                                   r"Scenario\.pushes must be a tuple of Push, got Push\("),
    "negative scenario seed": (lambda: S(seed=-1), ValueError, r"Scenario\.seed must be >= 0, got -1"),
    "float scenario seed": (lambda: S(seed=1.5), TypeError, r"Scenario\.seed must be an integer, got 1\.5"),
    "log period off the grid": (lambda: S(log_dt_s=0.015), ValueError, r"Scenario\.log_dt_s must be a positive multiple .* got 0\.015"),
    "zero log period": (lambda: S(log_dt_s=0.0), ValueError, r"Scenario\.log_dt_s must be > 0\.0, got 0\.0"),
    "command too fast": (lambda: S(command_vx_mps=5.0), ValueError, r"Scenario\.command_vx_mps must be <= 2\.0, got 5\.0"),
    "stop flag as text": (lambda: S(stop_on_failure="no"), TypeError, r"Scenario\.stop_on_failure must be a bool, got 'no'"),
    # ---- the runner and controllers
    "scenario as a name": (lambda: runner.run(StandController(), "flat"), TypeError, r"scenario must be a Scenario, got 'flat'"),
    "controller without act": (lambda: runner.run(object(), S(duration_s=0.1)), TypeError,
                               r"controller must have control_dt_s, reset\(\) and act\(\); got <object"),
    "control period off the grid": (lambda: runner.run(StandController(control_dt_s=0.015), S(duration_s=0.1)), ValueError,
                                    r"controller\.control_dt_s must be a positive multiple .* got 0\.015"),
    "zero control period": (lambda: StandController(control_dt_s=0.0), ValueError, r"control_dt_s must be > 0\.0, got 0\.0"),
    # ---- metrics
    "zero distance": (lambda: metrics.cost_of_transport(TAU, TAU, 0.1, 0.0), ValueError, r"distance_m must be > 0\.0, got 0\.0"),
    "negative distance": (lambda: metrics.cost_of_transport(TAU, TAU, 0.1, -1.0), ValueError, r"distance_m must be > 0\.0, got -1\.0"),
    "zero mass": (lambda: metrics.cost_of_transport(TAU, TAU, 0.1, 1.0, mass_kg=0.0), ValueError, r"mass_kg must be > 0\.0, got 0\.0"),
    "nan gravity": (lambda: metrics.cost_of_transport(TAU, TAU, 0.1, 1.0, gravity=NAN), ValueError, r"gravity must be finite, got nan"),
    "zero sample period": (lambda: metrics.mechanical_energy(TAU, TAU, 0.0), ValueError, r"dt_s must be > 0\.0, got 0\.0"),
    "nan torque": (lambda: metrics.mechanical_energy(np.where(np.eye(10, 12) > 0, NAN, 1.0), TAU, 0.1), ValueError,
                   r"torque must contain only finite values, got nan at index \(0, 0\)"),
    "torque as text": (lambda: metrics.mechanical_energy("torque", TAU, 0.1), TypeError, r"torque must be an array of numbers, got 'torque'"),
    "torque of wrong shape": (lambda: metrics.mechanical_energy(TAU, TAU[:, :6], 0.1), ValueError,
                              r"torque and joint_vel must have the same shape, got \(10, 12\) and \(10, 6\)"),
    "1-d torque": (lambda: metrics.mechanical_energy(TAU[0], TAU[0], 0.1), ValueError, r"torque must be 2-dimensional, got shape \(12,\)"),
    "positive_only as text": (lambda: metrics.mechanical_energy(TAU, TAU, 0.1, positive_only="yes"), TypeError,
                              r"positive_only must be a bool, got 'yes'"),
    "push ends before it starts": (lambda: metrics.push_response(T, V, push_start_s=2.0, push_end_s=1.0), ValueError,
                                   r"push_end_s must be >= 2\.0, got 1\.0"),
    "zero band": (lambda: metrics.push_response(T, V, push_start_s=2.0, push_end_s=2.2, band=0.0), ValueError,
                  r"band must be > 0\.0, got 0\.0"),
    "negative window": (lambda: metrics.push_response(T, V, push_start_s=2.0, push_end_s=2.2, window_s=-1.0), ValueError,
                        r"window_s must be > 0\.0, got -1\.0"),
    "negative smoothing": (lambda: metrics.push_response(T, V, push_start_s=2.0, push_end_s=2.2, smooth_s=-0.1), ValueError,
                           r"smooth_s must be >= 0\.0, got -0\.1"),
    "nan reference": (lambda: metrics.push_response(T, V, push_start_s=2.0, push_end_s=2.2, reference=NAN), ValueError,
                      r"reference must be finite, got nan"),
    "push before any baseline": (lambda: metrics.push_response(T + 10.0, V, push_start_s=1.0, push_end_s=1.2), ValueError,
                                 r"no samples in the 1\.0 s before push_start_s=1\.0"),
    "signal lengths differ": (lambda: metrics.push_response(T, V[:-1], push_start_s=2.0, push_end_s=2.2), ValueError,
                              r"same length, got \{'t': 500, 'v': 499\}"),
    "negative after_s": (lambda: metrics.mean_forward_velocity(T, V, after_s=-1.0), ValueError, r"after_s must be >= 0\.0, got -1\.0"),
    "after_s past the data": (lambda: metrics.lateral_velocity_variance(T, V, after_s=100.0), ValueError,
                              r"no samples with t >= 100\.0 s"),
    "2-d velocity": (lambda: metrics.lateral_velocity_variance(T, np.zeros((500, 2))), ValueError,
                     r"vy must be 1-dimensional, got shape \(500, 2\)"),
    "inf velocity": (lambda: metrics.mean_forward_velocity(T, np.where(T > 3, INF, 0.0)), ValueError,
                     r"vx must contain only finite values, got inf at index 301"),
    "negative smoothing window": (lambda: metrics.trailing_mean(T, V, -1.0), ValueError, r"window_s must be >= 0\.0, got -1\.0"),
    "empty positions": (lambda: metrics.distance_travelled([], []), ValueError, r"must not be empty, got lengths \{'x': 0, 'y': 0\}"),
    "failure flags too short": (lambda: metrics.failure_time([0.0, 0.1], [True]), ValueError,
                                r"same length, got \{'t': 2, 'failed': 1\}"),
    "zero deviation window": (lambda: metrics.position_deviation(T, V, push_start_s=2.0, window_s=0.0), ValueError,
                              r"window_s must be > 0\.0, got 0\.0"),
    "summary of a non-frame": (lambda: metrics.summarize("frame"), TypeError, r"frame must be a pandas DataFrame .* got str"),
    "summary of a frame without columns": (lambda: metrics.summarize(pd.DataFrame({"t": [0.0]})), ValueError,
                                           r"frame lacks columns \['x', 'y'"),
    "CoT of a non-frame": (lambda: metrics.trajectory_cost_of_transport([1, 2]), TypeError, r"frame must be a pandas DataFrame .* got list"),
    # ---- rendering
    "zero fps": (lambda: render.render_trajectory(compiled("flat"), _frame(), fps=0.0), ValueError, r"fps must be > 0\.0, got 0\.0"),
    "nan fps": (lambda: render.render_trajectory(compiled("flat"), _frame(), fps=NAN), ValueError, r"fps must be finite, got nan"),
    "negative speed": (lambda: render.render_trajectory(compiled("flat"), _frame(), speed=-1.0), ValueError,
                       r"speed must be > 0\.0, got -1\.0"),
    "tiny width": (lambda: render.render_trajectory(compiled("flat"), _frame(), width=4), ValueError, r"width must be >= 16, got 4"),
    "state without data": (lambda: render.render_state(compiled("flat"), None), TypeError, r"data must be a mujoco\.MjData, got NoneType"),
    "huge height": (lambda: render.render_state(compiled("flat"), mujoco.MjData(compiled("flat")), height=99999), ValueError,
                    r"height must be <= 960, got 99999"),
    "width too large": (lambda: render.render_trajectory(compiled("flat"), _frame(), width=99999), ValueError,
                        r"width must be <= 1280, got 99999"),
    "height as text": (lambda: render.render_trajectory(compiled("flat"), _frame(), height="big"), TypeError,
                       r"height must be an integer, got 'big'"),
    "unknown camera": (lambda: render.render_trajectory(compiled("flat"), _frame(), camera="drone"), ValueError,
                       r"camera must be one of \[.*'follow'.*\] .* got 'drone'"),
    "camera id out of range": (lambda: render.render_trajectory(compiled("flat"), _frame(), camera=99), ValueError,
                               r"camera id must be in -1\.\.\d+ .* got 99"),
    "frame as text": (lambda: render.render_trajectory(compiled("flat"), "traj.csv"), TypeError,
                      r"frame must be a pandas DataFrame .* got str"),
    "frame without qpos": (lambda: render.render_trajectory(compiled("flat"), pd.DataFrame({"t": [0.0]})), ValueError,
                           r"frame lacks columns \['qpos_0'"),
    "model as a name": (lambda: render.render_trajectory("flat", _frame()), TypeError, r"model must be a mujoco\.MjModel .* got str"),
    # ---- the env's configuration
    "env control period off the grid": (lambda: go1env.EnvConfig(control_dt_s=0.015), ValueError,
                                        r"EnvConfig\.control_dt_s must be a positive multiple .* got 0\.015"),
    "env nan command": (lambda: go1env.EnvConfig(command_vx_mps=NAN), ValueError, r"EnvConfig\.command_vx_mps must be finite, got nan"),
    "env zero episode": (lambda: go1env.EnvConfig(episode_s=0.0), ValueError, r"EnvConfig\.episode_s must be > 0\.0, got 0\.0"),
    "env scene as a name": (lambda: gym.make("go1study/Go1Walk-v0", scene="icy"), TypeError, r"EnvConfig\.scene must be a SceneConfig .*'icy'"),
    "env render mode": (lambda: go1env.Go1WalkEnv(render_mode="human"), ValueError, r"render_mode must be None or 'rgb_array', got 'human'"),
    "env negative push force": (lambda: go1env.PushConfig(max_force_n=-1.0), ValueError, r"PushConfig\.max_force_n must be >= 0\.0, got -1\.0"),
    "env push ramp negative": (lambda: go1env.PushConfig(ramp_steps=-5), ValueError, r"PushConfig\.ramp_steps must be >= 0, got -5"),
    "env push floor above its ceiling": (lambda: go1env.PushConfig(max_force_n=100.0, min_force_n=150.0), ValueError,
                                         r"PushConfig\.min_force_n must be <= 100\.0, got 150\.0"),
    # ---- config tables
    "config table of a non-dataclass": (lambda: configdoc.field_docs(int), TypeError, r"cls must be a dataclass type, got <class 'int'>"),
}


@pytest.mark.parametrize("call, error, pattern", CASES.values(), ids=CASES.keys())
def test_bad_input_is_rejected_with_a_clear_message(call, error, pattern):
    with pytest.raises(error, match=pattern):
        call()
