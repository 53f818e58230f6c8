"""The planners of the MPC's compute curve: the presets of :mod:`go1study.planner.config` and the
variants of them that the fall analysis pointed to, by the names of the curve's table
(``data/ablations/mpc_compute.csv``, written by ``python -m go1study.reliability curve``)."""

from __future__ import annotations

import dataclasses

from go1study import fastmode
from go1study.planner import config as plannerlib


#: Weight of ``stance_width`` in the ``_sw`` planners: that of the clearance terms, which also stand
#: for contacts the feet-only planning model cannot see.
STANCE_WIDTH_WEIGHT = 1000.0

#: Raibert's foot-placement gain: the capture time √(h/g) of the trunk at about 0.28 m (s).
RAIBERT_GAIN_S = 0.17


def _velocity_term(cost, weight: float, norm_param: float, norm: str = "smooth_abs"):
    """``cost`` with the velocity term's weight, norm and norm parameter replaced."""
    terms = tuple(dataclasses.replace(t, weight=weight, norm=norm, norm_param=norm_param)
                  if t.residual == "velocity" else t for t in cost.terms)
    return dataclasses.replace(cost, terms=terms)


def curve_planners(full: bool = False) -> dict[str, plannerlib.PlannerConfig]:
    """The planners of the compute curve: ``paper()`` and ``tuned()`` at several rounds per replan,
    and the changes the fall analysis pointed to: ``_allcoll`` plans with every collision of the
    simulation (the legs can hit each other), ``_exact`` also with its elliptic cone (the planning
    model is the simulation's), ``_fp20`` adds ``foot_placement`` (weight 20); after it, ``_v2``/``_v3``
    weigh the velocity term 2 or 3 times, ``_it2`` plans two rounds, ``_h4`` over 0.4 s, ``_tol8``
    frees the feet within 8 cm, ``_raibert`` shifts the feet's home by Raibert's rule
    (:data:`RAIBERT_GAIN_S`), ``_ramp1`` raises the velocity goal over the first second; ``_sw`` adds
    ``stance_width`` (weight :data:`STANCE_WIDTH_WEIGHT`: the left and right feet kept apart, where
    the feet-only planning model let them cross and strike each other), ``_hd3`` weighs the heading
    term 3 times; ``_cc`` adds ``calf_clearance`` (weight :data:`go1study.planner.config.CALF_CLEARANCE_WEIGHT`,
    3 cm: the lower calves kept off the terrain, where a foot sunk into the ground let a calf touch
    it unseen), ``_cc_v2`` also weighs the velocity term twice, ``_cc_sw`` adds ``stance_width``;
    ``_cc_cold_vi`` starts the planning solver cold (cheaper rollouts of the same physics) and adds
    integral action on the speed (gain 1/s): it is :func:`go1study.planner.oneround`. After it,
    ``_e10`` explores with 0.1 instead of 0.15, ``_nofl`` plans without the joints' dry friction,
    ``_v5`` weighs the velocity term 5 times, ``_v3`` 3 times (``_v3_e10`` also explores with 0.1;
    ``_v3_e10_it2``, two rounds a replan, is :func:`go1study.planner.study`, and its ``_n16`` has 16
    candidates a round, ``_rp2`` replans every 0.02 s, ``_dt15``/``_dt20`` plan with a step of 0.015
    or 0.02 s over the same horizon, ``_od2``/``_od15h1`` run the second round on demand,
    ``PlannerConfig.refine_cost_ratio`` 2 or 1.5 with a hold of 0.5 or 1 s), ``_v3p03`` 3 times
    with its ``smooth_abs`` norm sharpened to 0.03 m/s, ``_vq10`` makes it quadratic with weight 10
    (about the study's cost up to 0.1 m/s off the goal, 3 times it at 0.5 m/s); ``_sw`` and
    ``_raibert`` add ``stance_width`` or Raibert's rule (remedies of the legs' strikes after lateral
    pushes), ``_d60``/``_d65`` plan a trot whose feet stand 60 or 65 % of the cycle
    (``CostParams.duty_factor``: all four feet down between the swings, where pushes that met the
    walk on one foot or none fell most), ``_g300`` weighs the ``gait`` term twice."""
    paper, tuned = plannerlib.paper(), plannerlib.tuned()
    fp20 = tuned.cost.with_weight("foot_placement", 20.0)
    sw = fp20.with_weight("stance_width", STANCE_WIDTH_WEIGHT)
    sw_v3_hd3 = sw.with_weight("velocity", 3.0).with_weight("heading", 3.0)
    study = plannerlib.oneround()
    cc = study.cost  # fp20 with calf_clearance
    cc_v3 = cc.with_weight("velocity", 3.0)
    planners = {
        "paper": paper,
        "paper_it3": dataclasses.replace(paper, iterations=3),
        "paper_it10": dataclasses.replace(paper, iterations=10),
        "tuned": tuned,
        "tuned_it2": dataclasses.replace(tuned, iterations=2),
        "tuned_fp20": dataclasses.replace(tuned, cost=fp20),
        "tuned_fp20_tol8": dataclasses.replace(tuned, cost=fp20.with_params(foot_placement_tol_m=0.08)),
        "tuned_fp20_v2": dataclasses.replace(tuned, cost=fp20.with_weight("velocity", 2.0)),
        "tuned_fp20_v3": dataclasses.replace(tuned, cost=fp20.with_weight("velocity", 3.0)),
        "tuned_fp20_v3_it2": dataclasses.replace(tuned, iterations=2, cost=fp20.with_weight("velocity", 3.0)),
        "tuned_fp20_v3_h4": dataclasses.replace(tuned, horizon_s=0.4, cost=fp20.with_weight("velocity", 3.0)),
        "tuned_fp20_raibert": dataclasses.replace(tuned, cost=fp20.with_params(foot_placement_gain_s=RAIBERT_GAIN_S)),
        "tuned_fp20_ramp1": dataclasses.replace(tuned, goal_ramp_s=1.0, cost=fp20),
        "tuned_fp20_sw": dataclasses.replace(tuned, cost=sw),
        "tuned_fp20_cc": dataclasses.replace(tuned, cost=cc),
        "tuned_fp20_cc_v2": dataclasses.replace(tuned, cost=cc.with_weight("velocity", 2.0)),
        "tuned_fp20_cc_sw": dataclasses.replace(tuned, cost=cc.with_weight("stance_width", STANCE_WIDTH_WEIGHT)),
        "tuned_fp20_cc_cold_vi": study,
        "tuned_fp20_cc_cold_vi_e10": dataclasses.replace(study, exploration=0.1),
        "tuned_fp20_cc_cold_vi_nofl": dataclasses.replace(study, planning_frictionloss=False),
        "tuned_fp20_cc_cold_vi_v5": dataclasses.replace(study, cost=cc.with_weight("velocity", 5.0)),
        "tuned_fp20_cc_cold_vi_v3p03": dataclasses.replace(study, cost=_velocity_term(cc, 3.0, 0.03)),
        "tuned_fp20_cc_cold_vi_v3": dataclasses.replace(study, cost=cc_v3),
        "tuned_fp20_cc_cold_vi_v3_e10": dataclasses.replace(study, exploration=0.1, cost=cc_v3),
        "tuned_fp20_cc_cold_vi_v3_e10_it2": dataclasses.replace(study, exploration=0.1, iterations=2, cost=cc_v3),
        "tuned_fp20_cc_cold_vi_v3_e10_it2_n16": dataclasses.replace(
            study, exploration=0.1, iterations=2, n_samples=16, cost=cc_v3),
        "tuned_fp20_cc_cold_vi_v3_e10_it2_rp2": dataclasses.replace(
            study, exploration=0.1, iterations=2, replan_period_s=0.02, cost=cc_v3),
        "tuned_fp20_cc_cold_vi_v3_e10_it2_dt15": dataclasses.replace(
            study, exploration=0.1, iterations=2, planning_timestep_s=0.015, cost=cc_v3),
        "tuned_fp20_cc_cold_vi_v3_e10_it2_dt20": dataclasses.replace(
            study, exploration=0.1, iterations=2, planning_timestep_s=0.02, cost=cc_v3),
        "tuned_fp20_cc_cold_vi_v3_e10_it2_od2": dataclasses.replace(
            study, exploration=0.1, iterations=2, refine_cost_ratio=2.0, refine_hold_s=0.5, cost=cc_v3),
        "tuned_fp20_cc_cold_vi_v3_e10_it2_od15h1": dataclasses.replace(
            study, exploration=0.1, iterations=2, refine_cost_ratio=1.5, refine_hold_s=1.0, cost=cc_v3),
        "tuned_fp20_cc_cold_vi_vq10": dataclasses.replace(study, cost=_velocity_term(cc, 10.0, 0.1, "quadratic")),
        "tuned_fp20_cc_cold_vi_sw": dataclasses.replace(study, cost=cc.with_weight("stance_width", STANCE_WIDTH_WEIGHT)),
        "tuned_fp20_cc_cold_vi_raibert": dataclasses.replace(
            study, cost=cc.with_params(foot_placement_gain_s=RAIBERT_GAIN_S)),
        "tuned_fp20_cc_cold_vi_d60": dataclasses.replace(study, cost=cc.with_params(duty_factor=0.6)),
        "tuned_fp20_cc_cold_vi_d65": dataclasses.replace(study, cost=cc.with_params(duty_factor=0.65)),
        "tuned_fp20_cc_cold_vi_g300": dataclasses.replace(study, cost=cc.with_weight("gait", 300.0)),
        "tuned_fp20_sw_v3_hd3_ramp1": dataclasses.replace(tuned, goal_ramp_s=1.0, cost=sw_v3_hd3),
        "tuned_fp20_sw_v3_hd3_ramp1_h4": dataclasses.replace(tuned, goal_ramp_s=1.0, horizon_s=0.4, cost=sw_v3_hd3),
        "tuned_allcoll": dataclasses.replace(tuned, feet_only_collisions=False),
        "tuned_exact": dataclasses.replace(tuned, feet_only_collisions=False, planning_cone="elliptic"),
    }
    if full or not fastmode.is_fast():
        return planners
    # Fast mode (unless full): three of them, each with at most 8 candidates over at most 0.2 s.
    return {name: dataclasses.replace(planners[name], n_samples=min(planners[name].n_samples, 8),
                                      horizon_s=min(planners[name].horizon_s, 0.2))
            for name in ("paper", "tuned", "tuned_fp20")}
