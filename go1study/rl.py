"""PPO (stable-baselines3) for ``go1study/Go1Walk-v0``: its config and presets, loading, and the runner adapter.

Training itself is :mod:`go1study.training`; :func:`train` and ``python -m go1study.rl train`` call it.

Presets (:data:`PRESETS`): :func:`paper`, the paper's stated hyperparameters (every other field
stable-baselines3's default, listed explicitly); :func:`tuned` (a trot-clock reward, random pushes
during training, normalization) and its variants: :func:`wide` (more, shorter env segments),
:func:`heading` (a stronger heading penalty), :func:`chosen` (candidate checkpoints judged on tuning
seeds), :func:`long` (``chosen`` trained twice as long), :func:`longfall`, the study's recipe
(:data:`STUDY_RECIPE`: ``long`` with a costly fall), and :func:`randomized` (domain randomization).

A trained policy is a folder: ``model.zip`` (SB3), ``vecnormalize.pkl`` (the
observation statistics), ``config.json``, ``meta.json`` (seed, timesteps,
wall time, versions) and ``learning_curve.csv``.
"""

from __future__ import annotations

import dataclasses
import json
import pickle
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from go1study import env as go1env
from go1study import model as go1
from go1study._validate import check_choice, check_int, check_positive, check_real
from go1study.io import env_config_from_dict
from go1study.randomization import DomainRandomization


@dataclass(frozen=True)
class PPOConfig:
    """Everything that defines one PPO training run."""

    total_timesteps: int = 1_000_000
    """Environment steps to train for (all envs together)."""
    n_envs: int = 1
    """Parallel environments."""
    vec_env: str = "dummy"
    """``dummy`` (all envs in this process), ``workers`` (the envs split over ``n_workers``
    processes, :class:`go1study.vecenv.WorkerVecEnv`; the same numbers as ``dummy``), ``batched``
    (each process's share stepped together in C, :func:`go1study.batchenv.make`; the same env,
    numbers equal to solver tolerance) or ``subproc`` (one process each)."""
    n_workers: int = 0
    """Worker processes for ``vec_env="workers"`` or ``"batched"``; 0: one per CPU core (at most ``n_envs``)."""
    rollouts: str = "sb3"
    """Who collects each rollout: ``sb3`` (stable-baselines3's loop, asking the policy for every
    control step in the training process) or ``workers`` (each env worker runs the policy on its
    batched share, :mod:`go1study.sampling`; needs ``vec_env="batched"``)."""
    learning_rate: float = 3e-4
    """Adam step size at the start of training."""
    learning_rate_final: float | None = None
    """None: the step size stays ``learning_rate`` (so a longer run repeats a shorter one step for
    step). A number: it falls linearly from ``learning_rate`` to this at ``total_timesteps``."""
    n_steps: int = 2048
    """Steps per env per rollout."""
    batch_size: int = 64
    """Minibatch size of each gradient step."""
    n_epochs: int = 10
    """Passes over each rollout's samples."""
    gamma: float = 0.99
    """Discount factor of the return."""
    gae_lambda: float = 0.95
    """GAE's trade-off between bias and variance (1: Monte Carlo returns, 0: one-step TD)."""
    clip_range: float = 0.2
    """PPO's clip of the probability ratio, constant over training."""
    ent_coef: float = 0.0
    """Weight of the entropy bonus in the loss."""
    vf_coef: float = 0.5
    """Weight of the value-function loss in the loss."""
    max_grad_norm: float = 0.5
    """Gradients are clipped to this global norm."""
    net_arch: tuple[int, ...] = (64, 64)
    """Hidden layers of both the policy and the value network."""
    log_std_init: float = 0.0
    """Initial log standard deviation of the Gaussian policy's actions (in units of the action range)."""
    normalize_obs: bool = True
    """Running observation normalization (saved with the policy)."""
    normalize_reward: bool = False
    """Scale rewards by a running estimate of the return's spread (training only)."""
    seed: int = 0
    """Seed of the envs, the network initialization and the minibatch sampling."""
    torch_threads: int = 1
    """Torch CPU threads; 1 leaves the other core to the simulation."""
    update_threads: int | None = None
    """Torch threads during each policy update, while the envs wait (0: every core; None: ``torch_threads``)."""
    env: go1env.EnvConfig = field(default_factory=go1env.EnvConfig)
    """The environment trained on."""
    checkpoint_timesteps: tuple[int, ...] = ()
    """Timesteps after which a snapshot of the policy is saved, a policy folder each under the
    training folder's ``checkpoints/step_<N>`` (the first rollout that starts at or past each); the
    candidates of :mod:`go1study.checkpoints`. Empty: only the final policy."""

    def __post_init__(self):
        check_int("PPOConfig.total_timesteps", self.total_timesteps, min_value=1)
        check_int("PPOConfig.n_envs", self.n_envs, min_value=1, max_value=256)
        check_choice("PPOConfig.vec_env", self.vec_env, ("dummy", "workers", "batched", "subproc"))
        check_int("PPOConfig.n_workers", self.n_workers, min_value=0, max_value=self.n_envs)
        check_choice("PPOConfig.rollouts", self.rollouts, ("sb3", "workers"))
        if self.rollouts == "workers" and self.vec_env != "batched":
            raise ValueError(f"PPOConfig.rollouts='workers' runs the policy inside the batched env's workers, so it "
                             f"needs vec_env='batched', got vec_env={self.vec_env!r}; use rollouts='sb3' for "
                             f"{self.vec_env!r}")
        check_positive("PPOConfig.learning_rate", self.learning_rate)
        if self.learning_rate_final is not None:
            check_real("PPOConfig.learning_rate_final", self.learning_rate_final, min_value=0.0,
                       max_value=self.learning_rate)
        check_int("PPOConfig.n_steps", self.n_steps, min_value=2)
        check_int("PPOConfig.batch_size", self.batch_size, min_value=2)
        check_int("PPOConfig.n_epochs", self.n_epochs, min_value=1)
        check_real("PPOConfig.gamma", self.gamma, min_value=0.0, max_value=1.0)
        check_real("PPOConfig.gae_lambda", self.gae_lambda, min_value=0.0, max_value=1.0)
        check_positive("PPOConfig.clip_range", self.clip_range)
        check_real("PPOConfig.ent_coef", self.ent_coef, min_value=0.0)
        check_int("PPOConfig.seed", self.seed, min_value=0)
        check_int("PPOConfig.torch_threads", self.torch_threads, min_value=1)
        if self.update_threads is not None:
            check_int("PPOConfig.update_threads", self.update_threads, min_value=0)
        if not self.net_arch or not all(isinstance(n, int) and n > 0 for n in self.net_arch):
            raise ValueError(f"PPOConfig.net_arch must be a non-empty tuple of positive ints, got {self.net_arch!r}")
        if not isinstance(self.env, go1env.EnvConfig):
            raise TypeError(f"PPOConfig.env must be an EnvConfig, got {self.env!r}")
        steps = self.checkpoint_timesteps
        if not isinstance(steps, tuple) or not all(isinstance(n, int) and 0 < n < self.total_timesteps for n in steps) \
                or list(steps) != sorted(set(steps)):
            raise ValueError(f"PPOConfig.checkpoint_timesteps must be a tuple of increasing ints between 0 and "
                             f"total_timesteps={self.total_timesteps} (exclusive), got {steps!r}")


def paper() -> PPOConfig:
    """The paper's PPO: lr 5.9e-4, n_steps 128, clip 0.2, 1e6 steps; SB3 defaults otherwise.

    SB3 defaults kept: batch_size 64, n_epochs 10, gamma 0.99, gae_lambda 0.95,
    ent_coef 0.0, vf_coef 0.5, max_grad_norm 0.5, net_arch (64, 64), one env.
    Observation normalization stays on (rl-zoo3's usual setting for MuJoCo
    locomotion); the env is our default Go1Walk-v0.
    """
    return PPOConfig(total_timesteps=1_000_000, n_envs=1, learning_rate=5.9e-4, n_steps=128, clip_range=0.2)


def tuned() -> PPOConfig:
    """What walks here: 16 envs stepped on every core, larger rollouts and batches, training pushes
    of 100-200 N, 3.75 million steps, and a reward that pays for staying up, for the last cm/s of
    speed and for feet that load and unload on the trot schedule.

    On top of :func:`go1study.env.default_config`'s reward: an ``alive`` bonus of 1 per step, the
    narrow velocity kernel ``tracking_fine`` at weight 1 and the foot-load schedule
    ``contact_schedule`` at weight 2 (the MPC's ``contact_schedule`` residual as a reward). The envs
    run batched (:mod:`go1study.batchenv`: each core's share stepped together in C, the same env as
    ``Go1Walk-v0`` to the constraint solver's tolerance), and each core's worker runs the policy on
    its share for the rollout (``rollouts="workers"``, :mod:`go1study.sampling`). The variants
    tried (reward, pushes, length, seed): ``data/ablations/ppo_recipe.csv``.
    """
    env = go1env.default_config()
    reward = dataclasses.replace(env.reward, alive=1.0, tracking_fine=1.0, contact_schedule=2.0)
    return PPOConfig(
        total_timesteps=3_750_000,
        n_envs=16,
        vec_env="batched",
        rollouts="workers",
        learning_rate=3e-4,
        n_steps=256,
        batch_size=512,
        n_epochs=5,
        gamma=0.99,
        gae_lambda=0.95,
        clip_range=0.2,
        ent_coef=0.0,
        net_arch=(128, 128),
        log_std_init=-1.0,
        normalize_obs=True,
        normalize_reward=True,
        env=dataclasses.replace(env, reward=reward,
                                push=go1env.PushConfig(enabled=True, min_force_n=100.0, max_force_n=200.0)),
    )


def wide() -> PPOConfig:
    """:func:`tuned` with each 4,096-step rollout collected from 32 envs × 128 steps instead of 16 × 256,
    and the policy update on every core while the envs wait.

    The same samples per update, batches and epochs; the vectorized env's cost per call is paid for
    twice the envs at once, so training takes less wall time (measured side by side:
    ``benchmarks/bench_train.py --preset tuned,wide``). Shorter segments bootstrap the return from the value function
    more often. A variant, evaluated beside the study's recipe
    (``python -m go1study.experiments.policies``); the variants tried: ``data/ablations/ppo_recipe.csv``.
    """
    return dataclasses.replace(tuned(), n_envs=32, n_steps=128, update_threads=0)


def heading() -> PPOConfig:
    """:func:`tuned` with a heading penalty 20 times stronger (``reward.heading`` -20 on yaw²).

    At the default weight a walk that has turned by 5° loses about 0.1 % of its reward, and every
    policy of :func:`tuned` drifts by several degrees a minute; at -20 the same 5° costs about as
    much as 0.055 m/s of speed error in the narrow tracking kernel. A variant, evaluated beside the
    study's recipe (``python -m go1study.experiments.policies``).
    """
    return _with_reward(tuned(), heading=-20.0)


def _with_reward(cfg: PPOConfig, **weights) -> PPOConfig:
    """``cfg`` with these fields of its env's :class:`~go1study.env.RewardConfig` replaced."""
    return dataclasses.replace(cfg, env=dataclasses.replace(
        cfg.env, reward=dataclasses.replace(cfg.env.reward, **weights)))


def chosen() -> PPOConfig:
    """:func:`heading` with six candidate policies, of which the checkpoint rule picks one.

    Training saves the policy after 2.5, 2.75, 3, 3.25 and 3.5 million steps beside the final one,
    and :func:`go1study.checkpoints.choose` keeps the candidate that does best on walks and pushes of
    the tuning seeds, by a rule fixed before any of them was trained. Robustness to pushes swings by
    several falls in 40 from one checkpoint of a run to the next, so the last one is a draw too.
    """
    return dataclasses.replace(heading(), checkpoint_timesteps=CHOSEN_CHECKPOINTS)


#: The snapshots of :func:`chosen` (timesteps), beside the final policy.
CHOSEN_CHECKPOINTS = (2_500_000, 2_750_000, 3_000_000, 3_250_000, 3_500_000)


def long() -> PPOConfig:
    """:func:`chosen` trained twice as long, 7.5 million steps, a candidate every half million from
    4 million on, the same checkpoint rule.

    Twice :func:`tuned`'s training time. What it buys, per candidate and on both sets of seeds:
    ``data/ablations/ppo_checkpoints.csv``; each shipped policy on the bars' trials:
    ``data/results/rl_policies.csv``.
    """
    return dataclasses.replace(chosen(), total_timesteps=7_500_000,
                               checkpoint_timesteps=tuple(range(4_000_000, 7_500_000, 500_000)))


#: The snapshots (timesteps) the checkpoint rule judges beside the final policy in the screened variants.
LATE_CHECKPOINTS = (3_000_000, 3_250_000, 3_500_000)


def annealed() -> PPOConfig:
    """:func:`heading` with the step size falling linearly to zero over its 3.75 million steps, and
    the candidates :data:`LATE_CHECKPOINTS` for the checkpoint rule.

    With a constant step size a run's robustness to pushes swings by several falls in 40 from one
    candidate to the next (``data/ablations/ppo_checkpoints.csv``); a step size that shrinks to
    nothing lets the last updates settle instead of moving on. The length of :func:`tuned`, so it
    trains within the same time.
    """
    return dataclasses.replace(heading(), learning_rate_final=0.0, checkpoint_timesteps=LATE_CHECKPOINTS)


def pushed() -> PPOConfig:
    """:func:`heading` under harder pushes, 150-250 N instead of 100-200 N, and :data:`LATE_CHECKPOINTS`.

    The bars push with 150 N, the middle of :func:`tuned`'s training range; here it is the gentlest
    push the policy meets in training. The length of :func:`tuned`, so it trains within the same time.
    """
    cfg = heading()
    env = dataclasses.replace(cfg.env, push=dataclasses.replace(cfg.env.push, min_force_n=150.0, max_force_n=250.0))
    return dataclasses.replace(cfg, env=env, checkpoint_timesteps=LATE_CHECKPOINTS)


def wideheading() -> PPOConfig:
    """:func:`wide` (32 envs × 128 steps per rollout) with :func:`heading`'s heading penalty and the
    candidates :data:`LATE_CHECKPOINTS` for the checkpoint rule:
    ``wide``'s policies lost the fewest pushes of the recipes with three seeds, and drifted and
    missed the speed that the penalty and the rule's walks check."""
    return dataclasses.replace(wide(), env=heading().env, checkpoint_timesteps=LATE_CHECKPOINTS)


def softheading() -> PPOConfig:
    """:func:`tuned` with a heading penalty 5 times its default (-5 on yaw², where :func:`heading`
    has -20) and the candidates :data:`LATE_CHECKPOINTS` for the checkpoint rule: ``heading``'s
    policies drift under 2° but lost more pushes than ``tuned``'s, which drift about 6°."""
    return dataclasses.replace(_with_reward(tuned(), heading=-5.0), checkpoint_timesteps=LATE_CHECKPOINTS)


def fallpenalty() -> PPOConfig:
    """:func:`heading` with a fall costing 300 instead of 2 (``reward.termination``, about 60 steps'
    reward) and :data:`LATE_CHECKPOINTS`: at 2 a fall costs only the reward it forgoes, about 100
    steps' worth at a discount of 0.99, and every trained policy still fell after some pushes."""
    return dataclasses.replace(_with_reward(heading(), termination=FALL_PENALTY), checkpoint_timesteps=LATE_CHECKPOINTS)


#: :func:`fallpenalty`'s ``reward.termination``.
FALL_PENALTY = -300.0


def longfall() -> PPOConfig:
    """The study's recipe (:data:`STUDY_RECIPE`): :func:`long` with :func:`fallpenalty`'s fall cost,
    the two changes whose picks lost the fewest evaluation pushes, together."""
    return _with_reward(long(), termination=FALL_PENALTY)


def net256() -> PPOConfig:
    """:func:`heading` with two hidden layers of 256 units instead of 128 (policy and value function)
    and :data:`LATE_CHECKPOINTS`: each reward, push and schedule change tried left every training
    seed losing 1-7 of 40 pushes, and none of them changed the network's size."""
    return dataclasses.replace(heading(), net_arch=(256, 256), checkpoint_timesteps=LATE_CHECKPOINTS)


def obsnoise() -> PPOConfig:
    """:func:`heading` trained on noisy observations (``EnvConfig.obs_noise = 1``) and
    :data:`LATE_CHECKPOINTS`: the part of the usual legged-robot robustness recipe not yet tried."""
    cfg = heading()
    return dataclasses.replace(cfg, env=dataclasses.replace(cfg.env, obs_noise=1.0), checkpoint_timesteps=LATE_CHECKPOINTS)


def randomized() -> PPOConfig:
    """:func:`tuned` trained on randomized robots and grounds: the paper's proposed remedy for RL's
    weak generalization, a named extra controller beside the study's (flat-ground) recipe.

    Every episode draws foot friction, trunk mass and centre of mass, motor strength and servo
    gains, and (half of the episodes) a heightfield from seeds no trial walks on, with the ranges
    and reasons of :class:`go1study.randomization.DomainRandomization`. Each env draws into its own
    model, so the envs step as separate ``Go1Walk-v0`` envs on every core (``vec_env="workers"``).
    """
    cfg = tuned()
    env = dataclasses.replace(cfg.env, scene=go1.scene("uneven"), randomization=DomainRandomization(enabled=True))
    return dataclasses.replace(cfg, env=env, vec_env="workers", rollouts="sb3")


def fast() -> PPOConfig:
    """:func:`tuned` shrunk for smoke runs and fast mode: 2 envs in one process, 2 048 steps (seconds).
    It proves the training loop; it does not walk."""
    return dataclasses.replace(tuned(), total_timesteps=2048, n_envs=2, vec_env="dummy", rollouts="sb3", n_steps=256,
                               batch_size=256)


PRESETS = {f.__name__: f for f in (paper, tuned, wide, heading, chosen, long, annealed, pushed, wideheading,
                                   softheading, fallpenalty, longfall, net256, obsnoise, randomized, fast)}


def train(cfg: PPOConfig, out_dir: str | Path, *, progress: bool = True) -> Path:
    """Train PPO with ``cfg`` and save the policy folder to ``out_dir``: :func:`go1study.training.train`."""
    from go1study import training
    return training.train(cfg, out_dir, progress=progress)


def load_config(policy_dir: str | Path) -> PPOConfig:
    """The :class:`PPOConfig` a policy folder was trained with."""
    d = json.loads((Path(policy_dir) / POLICY_FILES["config"]).read_text())
    d["env"] = env_config_from_dict(d["env"])
    d["net_arch"] = tuple(d["net_arch"])
    d["checkpoint_timesteps"] = tuple(d.get("checkpoint_timesteps", ()))
    return PPOConfig(**d)


#: The files of a policy folder, by role: what :func:`train` writes and :class:`PPOController` reads.
POLICY_FILES = {"weights": "model.zip", "normalization": "vecnormalize.pkl", "config": "config.json",
                "meta": "meta.json", "curve": "learning_curve.csv", "evaluation": "evaluation.json"}
#: The roles whose files decide a loaded policy's actions (``evaluation.json`` picks mean or sampled actions).
POLICY_BEHAVIOUR_FILES = ("weights", "normalization", "config", "evaluation")


#: The preset of the study's RL, whose policies (one per training seed) every experiment runs:
#: ``data/policies/ppo_<recipe>`` and ``ppo_<recipe>_s<seed>``.
STUDY_RECIPE = "longfall"


def policy_folder_name(recipe: str = STUDY_RECIPE, seed: int = 0) -> str:
    """The name of a recipe's shipped policy folder for a training seed: ``ppo_<recipe>`` for seed 0,
    ``ppo_<recipe>_s<seed>`` otherwise."""
    return f"ppo_{recipe}" if seed == 0 else f"ppo_{recipe}_s{seed}"


def default_policy_dir() -> Path:
    """The shipped policy of the study's recipe with training seed 0, ``data/policies/ppo_longfall``."""
    from go1study.paths import POLICY_DIR

    return POLICY_DIR / policy_folder_name()


def policy_fingerprint(policy_dir: str | Path | None = None) -> str:
    """A hash of the files that decide a policy's actions; the folder's path when it has no weights."""
    import hashlib

    policy_dir = Path(policy_dir) if policy_dir is not None else default_policy_dir()
    files = [policy_dir / POLICY_FILES[role] for role in POLICY_BEHAVIOUR_FILES]
    if not files[0].is_file():
        return str(policy_dir)
    h = hashlib.sha256()
    for f in files:
        if f.is_file():
            h.update(f.name.encode())
            h.update(f.read_bytes())
    return h.hexdigest()[:16]


# --------------------------------------------------------------------------------------
# The runner adapter
# --------------------------------------------------------------------------------------
class PPOController:
    """Runs a trained policy through :func:`go1study.runner.run`.

    The observation is built by the env's own :class:`~go1study.env.Observer`
    from the runner's simulation, normalized with the saved statistics, and the
    action is applied as joint targets, exactly as in the env.

    Actions are either the policy's mean (``deterministic=True``) or drawn from
    its Gaussian, ``mean + std * noise``, with the noise seeded by the
    scenario's seed so that every trial is reproducible. ``None`` takes the
    choice recorded in the policy folder's ``evaluation.json`` (deterministic
    when there is none): a PPO policy can learn to rely on its own action noise.

    Args:
        policy_dir: a policy folder written by :func:`train` (default: the shipped one).
        deterministic: mean actions (True), seeded sampled actions (False), or the folder's choice (None).
    """

    name = "ppo"

    def __init__(self, policy_dir: str | Path | None = None, *, deterministic: bool | None = None):
        from stable_baselines3 import PPO

        policy_dir = Path(policy_dir) if policy_dir is not None else default_policy_dir()
        weights = policy_dir / POLICY_FILES["weights"]
        if not weights.is_file():
            raise FileNotFoundError(
                f"no trained policy at {policy_dir} ({weights.name} missing); train one with "
                f"`python -m go1study.rl train --preset tuned --out {policy_dir}` or run "
                f"notebooks/02_ppo_training.py with RETRAIN = True"
            )
        self.policy_dir = policy_dir
        self.config = load_config(policy_dir)
        self.model = PPO.load(str(weights), device="cpu")
        self.obs_mean = self.obs_var = None
        norm = policy_dir / POLICY_FILES["normalization"]
        if self.config.normalize_obs and not norm.is_file():
            raise FileNotFoundError(
                f"{norm} is missing, but {policy_dir / POLICY_FILES['config']} says the policy was trained with "
                f"observation normalization (normalize_obs=true): without those statistics it would act on "
                f"unnormalized observations. Restore vecnormalize.pkl from the training run, or retrain the "
                f"folder with `python -m go1study.rl train --preset tuned --out {policy_dir}`")
        if norm.is_file():
            with open(norm, "rb") as fh:
                vn = pickle.load(fh)
            if vn.norm_obs:
                self.obs_mean, self.obs_var = vn.obs_rms.mean.copy(), vn.obs_rms.var.copy()
                self.clip_obs, self.eps = vn.clip_obs, vn.epsilon
        env_cfg = self.config.env
        self.control_dt_s = env_cfg.control_dt_s
        self.action_scale = env_cfg.action_scale_rad
        self.cadence = env_cfg.reward.gait_cadence_hz
        self._observer = None
        self._last_action = np.zeros(12)
        self._command = np.zeros(3)
        if deterministic is None:
            evaluation = policy_dir / POLICY_FILES["evaluation"]
            deterministic = json.loads(evaluation.read_text()).get("deterministic", True) if evaluation.is_file() \
                else True
        if not isinstance(deterministic, bool):
            raise TypeError(f"deterministic must be a bool or None, got {deterministic!r}")
        self.deterministic = deterministic
        self._std = np.exp(self.model.policy.log_std.detach().cpu().numpy()) if hasattr(self.model.policy, "log_std") \
            else np.zeros(12)
        self._rng = np.random.default_rng(0)

    def reset(self, *, model, data, scenario) -> None:
        if abs(scenario.model.timestep_s - self.config.env.model.timestep_s) > 1e-12:
            raise ValueError(f"scenario.model.timestep_s={scenario.model.timestep_s} differs from the policy's "
                             f"training timestep {self.config.env.model.timestep_s}")
        self._observer = go1env.Observer(go1.Layout(model))
        self._last_action = np.zeros(12)
        self._command = np.array([scenario.command_vx_mps, 0.0, 0.0])
        self._rng = np.random.default_rng([scenario.seed, 0x5EED])

    def normalize(self, obs: np.ndarray) -> np.ndarray:
        if self.obs_mean is None:
            return obs
        return np.clip((obs - self.obs_mean) / np.sqrt(self.obs_var + self.eps), -self.clip_obs, self.clip_obs)

    def act(self, *, model, data) -> np.ndarray:
        phase = (data.time * self.cadence) % 1.0
        obs = self._observer(data, last_action=self._last_action, command=self._command, phase=phase)
        action, _ = self.model.predict(self.normalize(obs).astype(np.float32), deterministic=True)
        if not self.deterministic:
            action = action + self._std * self._rng.standard_normal(action.shape)
        action = np.clip(action, -1.0, 1.0)
        self._last_action = action.astype(np.float64)
        return go1.HOME_JOINTS + self.action_scale * self._last_action

    def describe(self) -> dict:
        return {"controller": self.name, "policy_dir": str(self.policy_dir), "control_dt_s": self.control_dt_s,
                "deterministic": self.deterministic}


def main(argv=None) -> None:
    """``python -m go1study.rl train --preset long --out DIR [...]``: :func:`go1study.training.main`."""
    from go1study import training
    training.main(argv)


if __name__ == "__main__":
    # Run the imported module's main, so that its PPOConfig is the one go1study.training checks for.
    from go1study.rl import main as _main

    _main()
