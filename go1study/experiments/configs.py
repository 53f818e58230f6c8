"""One frozen config per experiment, each with a ``paper()`` preset (the full study) and a ``fast()``
preset (the same code on small settings); :func:`pick` chooses by ``GO1STUDY_FAST``.

Every default of the experiment functions comes from these classes, so that a notebook, a test and
a function called with no arguments agree. Notebooks pick a preset and override fields in plain
sight: ``dataclasses.replace(PushStudyConfig.paper(), force_n=200.0)``.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

from go1study import fastmode
from go1study import model as go1
from go1study import seeds as seedlib
from go1study._validate import check_choice, check_int, check_positive, check_real
from go1study.runner import PUSH_DIRECTIONS

#: Trial seeds of the full study and of fast mode: evaluation seeds (:mod:`go1study.seeds`), disjoint
#: from the tuning seeds 0-99 that chose the controllers.
EVALUATION_SEEDS = seedlib.evaluation_seeds(seedlib.N_EVALUATION_SEEDS)
FAST_SEEDS = seedlib.evaluation_seeds(1)
#: The push study's trial seeds: more of them, as its responses exclude the pushes that fell.
PUSH_SEEDS = seedlib.evaluation_seeds(seedlib.N_PUSH_SEEDS)

#: The push-response settings (the arguments of :func:`go1study.metrics.push_response`): settling band
#: (m/s), trailing-mean smoothing (s), window after the push (s) and pre-push baseline (s).
PUSH_RESPONSE = {"band": 0.1, "smooth_s": 0.2, "window_s": 2.0, "baseline_s": 1.0}


def _check_seeds(name: str, seeds) -> tuple[int, ...]:
    if isinstance(seeds, (str, bytes)) or not hasattr(seeds, "__iter__"):
        raise ValueError(f"{name} must be a sequence of seeds (ints >= 0), got {seeds!r}")
    seeds = tuple(check_int(f"{name}[]", s, min_value=0) for s in seeds)
    if not seeds:
        raise ValueError(f"{name} must hold at least one seed, got ()")
    return seeds


def _check_directions(name: str, directions) -> tuple[str, ...]:
    if isinstance(directions, str):
        raise ValueError(f"{name} must be a sequence of directions {tuple(PUSH_DIRECTIONS)}, "
                         f"got the string {directions!r}")
    out = tuple(check_choice(f"{name}[]", d, PUSH_DIRECTIONS) for d in directions)
    if not out:
        raise ValueError(f"{name} must hold at least one of {tuple(PUSH_DIRECTIONS)}, got ()")
    return out


class _Presets:
    """``paper()``, ``fast()`` and ``study()`` (the one of the two that fast mode picks)."""

    @classmethod
    def paper(cls):
        """The full study's settings."""
        return cls()

    @classmethod
    def fast(cls):
        """The same experiment on small settings (fast mode)."""
        return dataclasses.replace(cls(), **cls._FAST)

    @classmethod
    def study(cls):
        """:meth:`paper` in full mode, :meth:`fast` in fast mode."""
        return fastmode.pick(cls.paper(), cls.fast())

    _FAST: dict = {}


@dataclass(frozen=True)
class PushTrialConfig(_Presets):
    """The paper's push trial: a walk, then one push at a seed-dependent time."""

    force_n: float = 150.0
    """Push magnitude (N); the paper's recovery tests use 150 N."""
    duration_push_s: float = 0.2
    """How long the push lasts (s); the paper uses 0.2 s."""
    earliest_s: float = 4.0
    """The push starts uniformly in ``[earliest_s, earliest_s + spread_s]`` (s): after the start-up."""
    spread_s: float = 2.0
    """Width of the push-start window (s), so that pushes meet the gait in different phases."""
    after_push_s: float = 3.0
    """Simulated time kept after the push ends (s): the settling window (2 s) and some margin."""

    _FAST = {"earliest_s": 0.5, "spread_s": 0.2, "after_push_s": 0.8}

    def __post_init__(self):
        check_real("PushTrialConfig.force_n", self.force_n, min_value=0.0)
        check_positive("PushTrialConfig.duration_push_s", self.duration_push_s)
        check_real("PushTrialConfig.earliest_s", self.earliest_s, min_value=0.0)
        check_real("PushTrialConfig.spread_s", self.spread_s, min_value=0.0)
        check_positive("PushTrialConfig.after_push_s", self.after_push_s)

    def timing(self) -> dict:
        """The keyword arguments of :func:`~go1study.experiments.scenarios.push_scenario` but the force."""
        return {"duration_push_s": self.duration_push_s, "duration_s": 0.0, "earliest_s": self.earliest_s,
                "spread_s": self.spread_s, "after_push_s": self.after_push_s}

    def scenario(self, seed: int, direction: str, *, force_n: float | None = None, scene="flat"):
        """This push trial along ``direction`` for ``seed`` (:func:`~go1study.experiments.scenarios.push_scenario`);
        ``force_n`` overrides the config's force."""
        from go1study.experiments.scenarios import push_scenario

        return push_scenario(seed, direction, force_n=self.force_n if force_n is None else force_n, scene=scene,
                             **self.timing())


@dataclass(frozen=True)
class VideoConfig(_Presets):
    """Videos in the notebooks: software rendering costs about 0.3 s a frame on 2 cores."""

    fps: float = 20.0
    """Frames per simulated second."""
    width: int = 320
    """Frame width (pixels)."""
    height: int = 240
    """Frame height (pixels)."""
    duration_s: float = 6.0
    """Simulated seconds shown."""

    _FAST = {"fps": 5.0, "width": 96, "height": 72, "duration_s": 0.4}

    def __post_init__(self):
        check_positive("VideoConfig.fps", self.fps)
        check_int("VideoConfig.width", self.width, min_value=16)
        check_int("VideoConfig.height", self.height, min_value=16)
        check_positive("VideoConfig.duration_s", self.duration_s)

    @property
    def size(self) -> tuple[int, int]:
        """``(width, height)``."""
        return (self.width, self.height)


@dataclass(frozen=True)
class WalkStudyConfig(_Presets):
    """The standardized task: walk straight ahead at the command for a while, several seeds."""

    seeds: tuple[int, ...] = EVALUATION_SEEDS
    """Trial seeds (initial joint perturbation): evaluation seeds."""
    duration_s: float = 20.0
    """Length of each walk (simulated s)."""
    warmup_s: float = 2.0
    """Start-up left out of the statistics (s): the robot accelerates from standing."""
    command_vx_mps: float = 0.5
    """Commanded forward velocity (m/s), the paper's."""

    _FAST = {"seeds": FAST_SEEDS, "duration_s": 2.0, "warmup_s": 0.5}

    def __post_init__(self):
        object.__setattr__(self, "seeds", _check_seeds("WalkStudyConfig.seeds", self.seeds))
        check_positive("WalkStudyConfig.duration_s", self.duration_s)
        check_real("WalkStudyConfig.warmup_s", self.warmup_s, min_value=0.0, max_value=self.duration_s)
        check_real("WalkStudyConfig.command_vx_mps", self.command_vx_mps)


@dataclass(frozen=True)
class PushStudyConfig(_Presets):
    """The push experiment: every direction and seed, the paper's 150 N for 0.2 s."""

    seeds: tuple[int, ...] = PUSH_SEEDS
    """Trial seeds (evaluation seeds); each also picks the push time, the same for every controller."""
    directions: tuple[str, ...] = tuple(PUSH_DIRECTIONS)
    """Push directions (world frame)."""
    push: PushTrialConfig = field(default_factory=PushTrialConfig)
    """The push and its timing."""
    band_mps: float = PUSH_RESPONSE["band"]
    """Settling band (m/s) around the pre-push velocity."""

    _FAST = {"seeds": FAST_SEEDS, "push": PushTrialConfig.fast()}

    def __post_init__(self):
        object.__setattr__(self, "seeds", _check_seeds("PushStudyConfig.seeds", self.seeds))
        object.__setattr__(self, "directions", _check_directions("PushStudyConfig.directions", self.directions))
        if not isinstance(self.push, PushTrialConfig):
            raise ValueError(f"PushStudyConfig.push must be a PushTrialConfig, got {self.push!r}")
        check_positive("PushStudyConfig.band_mps", self.band_mps)


@dataclass(frozen=True)
class MaxPushConfig(_Presets):
    """The largest push survived, by bisection on the force, per direction and seed."""

    seeds: tuple[int, ...] = seedlib.evaluation_seeds(3)
    """Trial seeds (evaluation seeds): three, as each search runs about nine trials (the paper ran one)."""
    directions: tuple[str, ...] = tuple(PUSH_DIRECTIONS)
    """Push directions (world frame)."""
    push: PushTrialConfig = field(default_factory=lambda: PushTrialConfig(after_push_s=2.5))
    """Push timing (its ``force_n`` is what the bisection varies); 2.5 s after the push is long
    enough for a fall to happen."""
    lo_n: float = 0.0
    """Lower end of the bracket (N)."""
    hi_n: float = 1200.0
    """Upper end of the bracket (N), above the paper's largest limit (950 N)."""
    tol_n: float = 10.0
    """Bracket width at which the bisection stops (N)."""
    max_probes: int = 30
    """At most this many trials per search."""

    _FAST = {"seeds": FAST_SEEDS, "push": PushTrialConfig.fast(), "hi_n": 600.0, "tol_n": 300.0}

    def __post_init__(self):
        object.__setattr__(self, "seeds", _check_seeds("MaxPushConfig.seeds", self.seeds))
        object.__setattr__(self, "directions", _check_directions("MaxPushConfig.directions", self.directions))
        if not isinstance(self.push, PushTrialConfig):
            raise ValueError(f"MaxPushConfig.push must be a PushTrialConfig, got {self.push!r}")
        check_real("MaxPushConfig.lo_n", self.lo_n, min_value=0.0)
        check_real("MaxPushConfig.hi_n", self.hi_n, min_value=self.lo_n, strict_min=True)
        check_positive("MaxPushConfig.tol_n", self.tol_n)
        check_int("MaxPushConfig.max_probes", self.max_probes, min_value=2)

    def search_kwargs(self) -> dict:
        """The keyword arguments of :func:`~go1study.experiments.maxpush.max_push_force`."""
        p = self.push
        return {"lo_n": self.lo_n, "hi_n": self.hi_n, "tol_n": self.tol_n, "duration_push_s": p.duration_push_s,
                "earliest_s": p.earliest_s, "spread_s": p.spread_s, "after_push_s": p.after_push_s,
                "max_probes": self.max_probes}


@dataclass(frozen=True)
class CotConfig(_Presets):
    """Cost of transport: the paper's 50 s walk at 0.5 m/s on flat ground."""

    seeds: tuple[int, ...] = EVALUATION_SEEDS
    """Trial seeds (evaluation seeds)."""
    duration_s: float = 50.0
    """Length of each walk (simulated s), the paper's."""
    command_vx_mps: float = 0.5
    """Commanded forward velocity (m/s)."""
    after_s: float = 0.0
    """Energy and distance are counted from this time on (s); the paper uses the whole walk."""

    _FAST = {"seeds": FAST_SEEDS, "duration_s": 2.0}

    def __post_init__(self):
        object.__setattr__(self, "seeds", _check_seeds("CotConfig.seeds", self.seeds))
        check_positive("CotConfig.duration_s", self.duration_s)
        check_real("CotConfig.after_s", self.after_s, min_value=0.0, max_value=self.duration_s)


@dataclass(frozen=True)
class TerrainConfig(_Presets):
    """Walks on flat, slippery and uneven ground."""

    walk: WalkStudyConfig = field(default_factory=WalkStudyConfig)
    """Seeds, length and start-up of each walk."""
    slippery_friction: float = 0.2
    """Foot friction of the slippery floor (the authors used 0.1 to 0.3)."""
    terrain_amplitude_m: float = 0.05
    """Height of the uneven terrain's bumps, peak to valley (m)."""

    _FAST = {"walk": WalkStudyConfig.fast()}

    def __post_init__(self):
        if not isinstance(self.walk, WalkStudyConfig):
            raise ValueError(f"TerrainConfig.walk must be a WalkStudyConfig, got {self.walk!r}")
        check_positive("TerrainConfig.slippery_friction", self.slippery_friction)
        check_positive("TerrainConfig.terrain_amplitude_m", self.terrain_amplitude_m)

    def scenes(self) -> dict[str, go1.SceneConfig]:
        """The three grounds, by name."""
        return {"flat": go1.scene("flat"),
                "slippery": go1.scene("slippery", foot_friction=self.slippery_friction),
                "uneven": go1.scene("uneven", terrain_amplitude_m=self.terrain_amplitude_m)}


@dataclass(frozen=True)
class RecoveryConfig(_Presets):
    """Falls and recovery, and joint usage over the walks and pushes of the earlier notebooks."""

    seeds: tuple[int, ...] = EVALUATION_SEEDS
    """Trial seeds (evaluation seeds)."""
    fall_direction: str = "-x"
    """Direction of the pushes that make the robot fall (the paper's −x push nearly grounded RL at 150 N)."""
    fall_forces_n: tuple[float, ...] = (300.0, 450.0, 600.0, 800.0, 1000.0, 1300.0)
    """Forces tried in turn (N) until the robot fails."""
    fall: PushTrialConfig = field(default_factory=lambda: PushTrialConfig(after_push_s=8.0))
    """Timing of the fall pushes; ``after_push_s`` is how long the recovery is watched."""
    usage_walk: WalkStudyConfig = field(default_factory=WalkStudyConfig)
    """Joint usage over standardized walks (trials of notebook 07, so they come from the cache)."""
    usage_push: PushTrialConfig = field(default_factory=PushTrialConfig)
    """Joint usage over ±x pushes for ``seeds`` (trials of notebook 08)."""

    _FAST = {"seeds": FAST_SEEDS, "fall_forces_n": (400.0, 1000.0),
             "fall": dataclasses.replace(PushTrialConfig.fast(), after_push_s=1.0),
             "usage_walk": WalkStudyConfig.fast(), "usage_push": PushTrialConfig.fast()}

    def __post_init__(self):
        object.__setattr__(self, "seeds", _check_seeds("RecoveryConfig.seeds", self.seeds))
        check_choice("RecoveryConfig.fall_direction", self.fall_direction, PUSH_DIRECTIONS)
        forces = tuple(check_real("RecoveryConfig.fall_forces_n[]", f, min_value=0.0) for f in self.fall_forces_n)
        if not forces:
            raise ValueError("RecoveryConfig.fall_forces_n must hold at least one force (N), got ()")
        object.__setattr__(self, "fall_forces_n", forces)


#: Every experiment config, by the results table it writes.
CONFIGS = {"standardized_task": WalkStudyConfig, "push_x": PushStudyConfig, "push_y": PushStudyConfig,
           "max_push": MaxPushConfig, "cost_of_transport": CotConfig, "terrain": TerrainConfig,
           "failure_recovery": RecoveryConfig, "joint_usage": RecoveryConfig}
