"""Controllers as serializable specs, so that trials can be cached by them."""

from __future__ import annotations

import dataclasses
import json
from dataclasses import dataclass
from pathlib import Path

from go1study import fastmode, rl
from go1study import planner as plannerlib
from go1study._validate import check_choice
from go1study.io import config_to_dict

CONTROLLER_KINDS = ("ppo", "mpc", "stand")


@dataclass(frozen=True)
class ControllerSpec:
    """A serializable description of a controller, so trials can be cached by it."""

    kind: str
    """``ppo``, ``mpc`` or ``stand``."""
    planner: plannerlib.PlannerConfig | None = None
    """MPC: the planner settings (default :func:`go1study.planner.tuned`)."""
    policy_dir: str | None = None
    """PPO: a policy folder (default: the study's ``data/policies/ppo_long``)."""
    label: str = ""
    """Name in tables and plots (default: the kind)."""
    deterministic: bool | None = None
    """PPO: mean actions (True), seeded samples of the policy's Gaussian (False), or the policy
    folder's ``evaluation.json`` choice (None)."""

    def __post_init__(self):
        check_choice("ControllerSpec.kind", self.kind, CONTROLLER_KINDS)
        if self.deterministic is not None and not isinstance(self.deterministic, bool):
            raise TypeError(f"ControllerSpec.deterministic must be a bool or None, got {self.deterministic!r}")
        if self.kind == "mpc" and self.planner is None:
            object.__setattr__(self, "planner", plannerlib.tuned())
        if self.planner is not None and not isinstance(self.planner, plannerlib.PlannerConfig):
            raise TypeError(f"ControllerSpec.planner must be a go1study.planner.PlannerConfig, got {self.planner!r}")
        if not self.label:
            object.__setattr__(self, "label", self.kind)

    @property
    def resolved_policy_dir(self) -> Path:
        return Path(self.policy_dir) if self.policy_dir else rl.default_policy_dir()

    @property
    def policy_seed(self) -> int | None:
        """PPO: the training seed of the policy (its ``meta.json``), so tables say which draw of the
        recipe a row comes from; None for the other kinds or a folder without a meta record."""
        if self.kind != "ppo":
            return None
        meta = self.resolved_policy_dir / rl.POLICY_FILES["meta"]
        if not meta.is_file():
            return None
        seed = json.loads(meta.read_text()).get("seed")
        return None if seed is None else int(seed)

    def cache_key(self) -> dict:
        """What decides this controller's behaviour (the label does not)."""
        d = {"kind": self.kind}
        if self.kind == "mpc":
            # Threads change the speed, never the result: keep them out of the key.
            d["planner"] = config_to_dict(dataclasses.replace(self.planner, nthread=None))
        if self.kind == "ppo":
            d["policy"] = rl.policy_fingerprint(self.resolved_policy_dir)
            if self.deterministic is not None:  # None keeps the keys of trials cached before the field
                d["deterministic"] = self.deterministic
        return d


def mpc(planner: plannerlib.PlannerConfig | None = None, label: str = "MPC") -> ControllerSpec:
    """The predictive-sampling controller (default planner: :func:`go1study.planner.tuned`)."""
    return ControllerSpec("mpc", planner=planner, label=label)


def ppo(policy_dir: str | Path | None = None, label: str = "RL", *, deterministic: bool | None = None) -> ControllerSpec:
    """The PPO policy (default: the study's ``data/policies/ppo_long``, in its folder's action mode)."""
    return ControllerSpec("ppo", policy_dir=None if policy_dir is None else str(policy_dir), label=label,
                          deterministic=deterministic)


def stand(label: str = "stand") -> ControllerSpec:
    """The standing controller (holds the home pose): a baseline for tests."""
    return ControllerSpec("stand", label=label)


def study_planner() -> plannerlib.PlannerConfig:
    """The planner the study notebooks use: :func:`go1study.planner.study`, or :func:`go1study.planner.fast`
    in fast mode."""
    return fastmode.pick(plannerlib.study(), plannerlib.fast())


_CONTROLLERS: dict = {}


def make_controller(spec: ControllerSpec):
    """Build (or reuse) the controller object for ``spec``; MPC planners and PPO models are reused."""
    key = json.dumps(spec.cache_key(), sort_keys=True, default=str) + str(spec.planner.nthread if spec.planner else "")
    if key not in _CONTROLLERS:
        if spec.kind == "ppo":
            _CONTROLLERS[key] = rl.PPOController(spec.policy_dir, deterministic=spec.deterministic)
        elif spec.kind == "mpc":
            _CONTROLLERS[key] = plannerlib.MPCController(spec.planner)
        else:
            from go1study.controllers import StandController

            _CONTROLLERS[key] = StandController()
    return _CONTROLLERS[key]

