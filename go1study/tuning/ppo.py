"""PPO tuned with Optuna, as the paper did through rl-zoo3: the search space, the objective, the study.

:func:`tune_ppo` samples a :class:`PPOSearchSpace` around :func:`go1study.rl.tuned`: each
trial trains with :func:`go1study.rl.train` for ``timesteps_per_trial`` steps and is scored
by a short evaluation through the shared runner (:func:`evaluate_policy`). The study lives
in an SQLite file (by default under ``go1study.paths.cache_dir()/optuna/``), so it resumes
after an interruption and several processes can work on one study at once.
"""

from __future__ import annotations

import dataclasses
import json
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import pandas as pd

from go1study import metrics, rl
from go1study._validate import check_int, check_positive, check_real
from go1study.io import config_to_dict
from go1study.paths import cache_dir

# --------------------------------------------------------------------------------------
# Optuna (optional)
# --------------------------------------------------------------------------------------
_INSTALL_HINT = "pip install -e '.[tune]'  (or `make venv`, which installs the tune extra)"


def require_optuna():
    """Import Optuna, or raise an ImportError that says how to install it."""
    try:
        import optuna
    except ImportError as exc:  # pragma: no cover - the test environment has the extra
        raise ImportError(f"PPO tuning needs Optuna, an optional extra of go1study: {_INSTALL_HINT}") from exc
    return optuna


def default_storage(study_name: str = "ppo") -> str:
    """The SQLite URL of a study's default storage: ``cache_dir()/optuna/<study_name>.sqlite3``."""
    path = cache_dir() / "optuna" / f"{study_name}.sqlite3"
    path.parent.mkdir(parents=True, exist_ok=True)
    return f"sqlite:///{path}"


def _storage_path(storage: str) -> Path | None:
    return Path(storage[len("sqlite:///"):]) if storage.startswith("sqlite:///") else None


# --------------------------------------------------------------------------------------
# PPO search space
# --------------------------------------------------------------------------------------
@dataclass(frozen=True)
class PPOSearchSpace:
    """Where :func:`tune_ppo` samples PPO hyperparameters; the rest of the config comes from ``base``.

    Pairs ``(low, high)`` are sampled log-uniformly (learning rate, entropy) or
    uniformly (log std); tuples of more values are categorical choices. The
    default ranges bracket :func:`go1study.rl.tuned`'s values.
    """

    learning_rate: tuple[float, float] = (1e-4, 1e-3)
    """Log-uniform range of the Adam step size."""
    n_steps: tuple[int, ...] = (128, 256, 512)
    """Steps per env per rollout (choices)."""
    batch_size: tuple[int, ...] = (256, 512, 1024, 2048)
    """Minibatch size (choices); clipped to the rollout size n_steps × n_envs."""
    n_epochs: tuple[int, ...] = (3, 5, 10)
    """Passes over each rollout (choices)."""
    clip_range: tuple[float, ...] = (0.1, 0.2, 0.3)
    """PPO clip range (choices)."""
    gamma: tuple[float, ...] = (0.98, 0.99, 0.995)
    """Discount factor (choices)."""
    gae_lambda: tuple[float, ...] = (0.9, 0.95, 0.98)
    """GAE lambda (choices)."""
    ent_coef: tuple[float, float] = (1e-8, 1e-2)
    """Log-uniform range of the entropy bonus."""
    log_std_init: tuple[float, float] = (-1.0, 0.0)
    """Uniform range of the policy's initial log standard deviation."""

    def __post_init__(self):
        for name in ("learning_rate", "ent_coef", "log_std_init"):
            value = getattr(self, name)
            if not (isinstance(value, tuple) and len(value) == 2):
                raise ValueError(f"PPOSearchSpace.{name} must be a (low, high) pair, got {value!r}")
            lo = check_real(f"PPOSearchSpace.{name}[0]", value[0])
            check_real(f"PPOSearchSpace.{name}[1]", value[1], min_value=lo)
        for name in ("learning_rate", "ent_coef"):
            check_positive(f"PPOSearchSpace.{name}[0]", getattr(self, name)[0])
        for name in ("n_steps", "batch_size", "n_epochs", "clip_range", "gamma", "gae_lambda"):
            value = getattr(self, name)
            if not (isinstance(value, tuple) and value):
                raise ValueError(f"PPOSearchSpace.{name} must be a non-empty tuple of choices, got {value!r}")
        for name, lo in (("n_steps", 2), ("batch_size", 2), ("n_epochs", 1)):
            for i, v in enumerate(getattr(self, name)):
                check_int(f"PPOSearchSpace.{name}[{i}]", v, min_value=lo)


def suggest_ppo_config(trial, base: rl.PPOConfig, space: PPOSearchSpace, *, timesteps: int) -> rl.PPOConfig:
    """The :class:`~go1study.rl.PPOConfig` an Optuna ``trial`` proposes: ``base`` with sampled fields.

    Args:
        trial: an ``optuna.Trial``.
        base: the config that supplies every field not in ``space`` (env, net, vectorization).
        space: the :class:`PPOSearchSpace`.
        timesteps: total_timesteps of the trial's training.
    """
    params = {
        "learning_rate": trial.suggest_float("learning_rate", *space.learning_rate, log=True),
        "n_steps": trial.suggest_categorical("n_steps", list(space.n_steps)),
        "batch_size": trial.suggest_categorical("batch_size", list(space.batch_size)),
        "n_epochs": trial.suggest_categorical("n_epochs", list(space.n_epochs)),
        "clip_range": trial.suggest_categorical("clip_range", list(space.clip_range)),
        "gamma": trial.suggest_categorical("gamma", list(space.gamma)),
        "gae_lambda": trial.suggest_categorical("gae_lambda", list(space.gae_lambda)),
        "ent_coef": trial.suggest_float("ent_coef", *space.ent_coef, log=True),
        "log_std_init": trial.suggest_float("log_std_init", *space.log_std_init),
    }
    return config_from_params(base, params, timesteps=timesteps)


def config_from_params(base: rl.PPOConfig, params: Mapping, *, timesteps: int | None = None) -> rl.PPOConfig:
    """``base`` with the fields of an Optuna trial's ``params`` (e.g. ``study.best_params``) replaced.

    The batch size is clipped to the rollout size (n_steps × n_envs), as SB3 needs.
    """
    unknown = sorted(set(params) - {f.name for f in dataclasses.fields(rl.PPOConfig)})
    if unknown:
        raise ValueError(f"params has keys that are not PPOConfig fields: {unknown}")
    cfg = dataclasses.replace(base, **params)
    rollout = cfg.n_steps * cfg.n_envs
    if cfg.batch_size > rollout:
        cfg = dataclasses.replace(cfg, batch_size=rollout)
    if timesteps is not None:
        cfg = dataclasses.replace(cfg, total_timesteps=timesteps)
    return cfg


# --------------------------------------------------------------------------------------
# Evaluating a policy (the tuning objective)
# --------------------------------------------------------------------------------------
def tracking_score(mean_vx_mps: float, command_vx_mps: float, survived_fraction: float) -> float:
    """The tuning objective of one episode, in [0, 1]: ``survived × max(0, 1 − |mean vx − cmd| / |cmd|)``.

    1 means the robot tracked the command exactly for the whole episode without
    falling; a fall at half time at best halves it; standing still scores 0.
    """
    scale = max(abs(command_vx_mps), 1e-6)
    return float(survived_fraction * max(0.0, 1.0 - abs(mean_vx_mps - command_vx_mps) / scale))


def evaluate_policy(policy_dir: str | Path, *, seeds: Sequence[int] = (0,), duration_s: float = 5.0,
                    after_s: float | None = None) -> pd.DataFrame:
    """Run a trained policy through the shared runner (flat scene, 0.5 m/s) and score each seed.

    Args:
        policy_dir: a policy folder written by :func:`go1study.rl.train`.
        seeds: scenario seeds (one episode each).
        duration_s: simulated length of each episode (s).
        after_s: skip this start-up time in the velocity mean (default: a quarter of the
            episode, at most 2 s).

    Returns:
        One row per seed: ``seed, mean_vx_mps, vy_variance, fell, failure_time_s,
        survived_fraction, score`` (see :func:`tracking_score`).
    """
    from go1study import experiments, runner
    from go1study.rl import PPOController

    check_positive("duration_s", duration_s)
    after = min(2.0, 0.25 * duration_s) if after_s is None else check_real("after_s", after_s, min_value=0.0)
    controller = PPOController(policy_dir)
    rows = []
    for seed in seeds:
        sc = experiments.walk_scenario(int(seed), duration_s=duration_s)
        traj = runner.run(controller, sc)
        f = traj.frame
        t = f["t"].to_numpy()
        survived = 1.0 if not traj.failed else float(traj.failure_time_s) / duration_s
        mean_vx = metrics.mean_forward_velocity(t, f["vx"], after_s=after)
        rows.append({"seed": int(seed), "mean_vx_mps": mean_vx,
                     "vy_variance": metrics.lateral_velocity_variance(t, f["vy"], after_s=after),
                     "fell": traj.failed, "failure_time_s": traj.failure_time_s, "survived_fraction": survived,
                     "score": tracking_score(mean_vx, sc.command_vx_mps, survived)})
    return pd.DataFrame(rows)


# --------------------------------------------------------------------------------------
# Training with a cache
# --------------------------------------------------------------------------------------
def trained_with(policy_dir: str | Path, cfg: rl.PPOConfig) -> bool:
    """True when ``policy_dir`` holds a complete policy trained with exactly ``cfg``."""
    d = Path(policy_dir)
    needed = [rl.POLICY_FILES[role] for role in ("weights", "config", "meta", "curve")]
    if not all((d / name).is_file() for name in needed):
        return False
    saved = json.loads((d / rl.POLICY_FILES["config"]).read_text())
    return saved == json.loads(json.dumps(config_to_dict(cfg)))


def ensure_trained(cfg: rl.PPOConfig, out_dir: str | Path, *, progress: bool = True) -> tuple[Path, bool]:
    """Train ``cfg`` into ``out_dir`` unless that folder already holds a policy trained with ``cfg``.

    Returns:
        ``(out_dir, trained_now)``: ``trained_now`` is False when the cached policy was reused.
    """
    out = Path(out_dir)
    if trained_with(out, cfg):
        return out, False
    return rl.train(cfg, out, progress=progress), True


# --------------------------------------------------------------------------------------
# The Optuna study
# --------------------------------------------------------------------------------------
def tune_ppo(n_trials: int, timesteps_per_trial: int, *, storage: str | None = None, study_name: str = "ppo",
             seed: int = 0, base: rl.PPOConfig | None = None, space: PPOSearchSpace | None = None,
             eval_seeds: Sequence[int] = (0,), eval_duration_s: float = 5.0, max_total_trials: int | None = None,
             trials_dir: str | Path | None = None, progress: bool = True):
    """Tune PPO with Optuna (TPE sampler); the study is stored in SQLite and resumes.

    Each trial samples a config (:func:`suggest_ppo_config`), trains it with
    :func:`go1study.rl.train` into ``trials_dir/trial_<number>`` and returns the
    mean :func:`tracking_score` of :func:`evaluate_policy` (to maximize). The
    evaluation numbers are stored as the trial's user attributes.

    Args:
        n_trials: trials to run in this call (added to those already in the study).
        timesteps_per_trial: training steps of each trial.
        storage: an Optuna storage URL; default :func:`default_storage` (an SQLite file in the cache).
        study_name: the study's name inside the storage (a new name starts a new study).
        seed: seed of the sampler (offset by the trials already in the study, so a resumed
            study draws new points) and of each trial's training (``seed + trial number``).
        base: the config the search starts from (default :func:`go1study.rl.tuned`).
        space: the :class:`PPOSearchSpace` (default ranges around ``tuned()``).
        eval_seeds, eval_duration_s: the evaluation of each trial (runner seeds, seconds each).
        max_total_trials: stop once the study holds this many finished trials (counting those
            of earlier runs and of other workers); ``n_trials`` still caps this call.
        trials_dir: where trial policies go (default: beside the SQLite file, or the cache).
        progress: show Optuna's progress bar.

    Returns:
        The ``optuna.Study``.
    """
    optuna = require_optuna()
    check_int("n_trials", n_trials, min_value=1)
    check_int("timesteps_per_trial", timesteps_per_trial, min_value=1)
    check_int("seed", seed, min_value=0)
    check_positive("eval_duration_s", eval_duration_s)
    if max_total_trials is not None:
        check_int("max_total_trials", max_total_trials, min_value=1)
    base = rl.tuned() if base is None else base
    if not isinstance(base, rl.PPOConfig):
        raise TypeError(f"base must be a PPOConfig (see go1study.rl.tuned()), got {base!r}")
    space = PPOSearchSpace() if space is None else space
    if not isinstance(space, PPOSearchSpace):
        raise TypeError(f"space must be a PPOSearchSpace, got {space!r}")
    storage = default_storage(study_name) if storage is None else storage
    if trials_dir is None:
        db = _storage_path(storage)
        trials_dir = (db.parent if db is not None else cache_dir() / "optuna") / f"{study_name}_trials"
    trials_dir = Path(trials_dir)

    # A busy SQLite file (another worker writing) waits instead of failing at once.
    rdb = optuna.storages.RDBStorage(storage, engine_kwargs={"connect_args": {"timeout": 60}}) \
        if storage.startswith("sqlite") else storage
    study = optuna.create_study(study_name=study_name, storage=rdb, direction="maximize", load_if_exists=True)
    # A resumed study must not replay the first run's random draws: offset the sampler's seed by
    # the trials already stored (workers sharing a study at once should pass different seeds).
    study.sampler = optuna.samplers.TPESampler(seed=seed + len(study.get_trials(deepcopy=False)))
    study.set_user_attr("timesteps_per_trial", timesteps_per_trial)
    study.set_user_attr("base_config", config_to_dict(base))

    def objective(trial):
        cfg = suggest_ppo_config(trial, base, space, timesteps=timesteps_per_trial)
        cfg = dataclasses.replace(cfg, seed=seed + trial.number)
        out = rl.train(cfg, trials_dir / f"trial_{trial.number:04d}", progress=False)
        ev = evaluate_policy(out, seeds=eval_seeds, duration_s=eval_duration_s)
        curve = pd.read_csv(out / rl.POLICY_FILES["curve"])
        trial.set_user_attr("policy_dir", str(out))
        trial.set_user_attr("effective_batch_size", cfg.batch_size)  # after clipping to the rollout size
        trial.set_user_attr("mean_vx_mps", float(ev["mean_vx_mps"].mean()))
        trial.set_user_attr("vy_variance", float(ev["vy_variance"].mean()))
        trial.set_user_attr("falls", int(ev["fell"].sum()))
        trial.set_user_attr("final_ep_reward_mean", float(curve["ep_reward_mean"].iloc[-1]) if len(curve) else None)
        return float(ev["score"].mean())

    finished = (optuna.trial.TrialState.COMPLETE, optuna.trial.TrialState.PRUNED, optuna.trial.TrialState.FAIL)
    callbacks = []
    if max_total_trials is not None:
        done = len(study.get_trials(deepcopy=False, states=finished))
        n_trials = min(n_trials, max_total_trials - done)
        if n_trials <= 0:
            return study
        callbacks.append(optuna.study.MaxTrialsCallback(max_total_trials, states=finished))
    study.optimize(objective, n_trials=n_trials, callbacks=callbacks, show_progress_bar=progress)
    return study


def trials_frame(study) -> pd.DataFrame:
    """The study's trials as a tidy frame: number, state, score, sampled params, evaluation numbers."""
    df = study.trials_dataframe(attrs=("number", "state", "value", "duration", "params", "user_attrs"))
    df.columns = [c.replace("params_", "").replace("user_attrs_", "") for c in df.columns]
    return df.rename(columns={"value": "score"})
