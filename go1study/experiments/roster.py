"""Which controllers the study compares: the RL side as several trained policies of one recipe,
the MPC side as the study's planner, and the helpers that keep policies sharing a label apart."""

from __future__ import annotations

from pathlib import Path

from go1study import planner as plannerlib
from go1study import rl
from go1study._validate import check_int
from go1study.experiments.specs import ControllerSpec, mpc, ppo, study_planner

#: The training seeds of the study's PPO recipe (:data:`go1study.rl.STUDY_RECIPE`, :func:`go1study.rl.longfall`)
#: whose policies are shipped (``data/policies/ppo_longfall``, ``_s1``, ``_s2``) and evaluated in
#: every experiment: the RL result is a property of the recipe, so it is measured over several draws of it.
STUDY_POLICY_SEEDS = (0, 1, 2)


def policy_folder(recipe: str = rl.STUDY_RECIPE, seed: int = 0) -> Path:
    """The shipped folder of a recipe's policy (default the study's) trained with ``seed``
    (:func:`go1study.rl.policy_folder_name`)."""
    from go1study.paths import POLICY_DIR

    check_int("seed", seed, min_value=0)
    folder = POLICY_DIR / rl.policy_folder_name(recipe, seed)
    if not (folder / rl.POLICY_FILES["weights"]).is_file():
        raise FileNotFoundError(f"no shipped policy for recipe={recipe!r}, seed={seed}: {folder} has no "
                                f"{rl.POLICY_FILES['weights']}; train it with `python -m go1study.rl train "
                                f"--preset {recipe} --seed {seed} --out {folder}`")
    return folder


def study_policies(seeds=STUDY_POLICY_SEEDS, label: str = "RL") -> list[ControllerSpec]:
    """The study's RL: one :func:`ppo` spec per shipped training seed of its recipe, all labelled
    ``label``; tables tell them apart by ``policy_seed``."""
    return [ppo(policy_folder(seed=int(s)), label=label) for s in seeds]


def study_controllers(planner: plannerlib.PlannerConfig | None = None) -> list[ControllerSpec]:
    """Both controllers of the comparison: :func:`study_policies`, then ``mpc(planner)`` (default
    :func:`study_planner`)."""
    return [*study_policies(), mpc(study_planner() if planner is None else planner)]


def labels(specs) -> list[str]:
    """The distinct labels of ``specs``, in order (several trained policies share one)."""
    return list(dict.fromkeys(s.label for s in specs))


def one_per_label(specs) -> list[ControllerSpec]:
    """The first spec of each label: for videos and examples, where one policy stands for its recipe."""
    first: dict = {}
    for s in specs:
        first.setdefault(s.label, s)
    return list(first.values())


def by_policy(specs) -> dict:
    """``specs`` keyed by label, or by ``(label, policy_seed)`` where several share a label (the
    form :func:`go1study.experiments.max_push_curve` takes)."""
    counts = {lab: sum(s.label == lab for s in specs) for lab in labels(specs)}
    out = {}
    for s in specs:
        key = s.label if counts[s.label] == 1 else (s.label, s.policy_seed)
        if key in out:
            raise ValueError(f"two controllers have the key {key!r}: give them distinct labels or policy seeds")
        out[key] = s
    return out
