"""Predictive sampling: splines, the nominal candidate, noise limits, determinism, the runner adapter."""

from __future__ import annotations

import dataclasses
import re
import subprocess
import sys

import mujoco
import numpy as np
from mujoco import rollout as mj_rollout
import pytest

from go1study import costs
from go1study import model as go1
from go1study import paths, runner
from go1study import planner as plannerlib

#: A planner small enough for unit tests: a handful of candidates over a short horizon, one thread.
TINY = plannerlib.PlannerConfig(n_samples=4, horizon_s=0.05, n_knots=3, replan_period_s=0.02, control_dt_s=0.01,
                                nthread=1)


@pytest.fixture(scope="module")
def home_state():
    """A real-model simulation at the home pose, stepped a little so contacts are live."""
    model = go1.make_model("flat")
    data = mujoco.MjData(model)
    go1.reset_to_home(model, data)
    data.ctrl[:] = go1.HOME_JOINTS
    mujoco.mj_step(model, data, nstep=5)
    return model, data


def sampler(cfg=TINY, seed=0):
    return plannerlib.PredictiveSampler(cfg, go1.scene("flat"), seed=seed)


# --------------------------------------------------------------------------------------
# Splines
# --------------------------------------------------------------------------------------
KNOT_T = np.array([0.0, 0.1, 0.3, 0.4])
QUERY_T = np.linspace(0.0, 0.4, 41)


@pytest.mark.parametrize("kind", plannerlib.INTERPOLATIONS)
def test_every_spline_passes_through_its_knots(kind):
    values = np.array([[1.0, -2.0], [3.0, 0.5], [-1.0, 4.0], [2.0, 2.0]])
    np.testing.assert_allclose(plannerlib.interpolate(KNOT_T, values, KNOT_T, kind), values, atol=1e-12)


@pytest.mark.parametrize("kind", ["linear", "cubic"])
def test_linear_and_cubic_reproduce_a_linear_function(kind):
    # Finite-difference slopes of a line are exact, so the Hermite cubic is the line itself.
    values = (2.0 - 3.0 * KNOT_T)[:, None]
    out = plannerlib.interpolate(KNOT_T, values, QUERY_T, kind)
    np.testing.assert_allclose(out[:, 0], 2.0 - 3.0 * QUERY_T, atol=1e-12)


def test_linear_interpolates_between_knots_by_hand():
    values = np.array([0.0, 1.0, 5.0, 5.0])
    out = plannerlib.interpolate(KNOT_T, values, np.array([0.05, 0.2, 0.35]), "linear")
    np.testing.assert_allclose(out, [0.5, 3.0, 5.0])


def test_zero_order_holds_the_previous_knot():
    values = np.array([1.0, 2.0, 3.0, 4.0])
    out = plannerlib.interpolate(KNOT_T, values, np.array([0.0, 0.05, 0.0999, 0.1, 0.25, 0.39, 0.4]), "zero")
    np.testing.assert_allclose(out, [1.0, 1.0, 1.0, 2.0, 2.0, 3.0, 4.0])


@pytest.mark.parametrize("kind", plannerlib.INTERPOLATIONS)
def test_outside_the_knots_the_end_values_are_held(kind):
    values = np.array([1.0, 2.0, 0.0, 4.0])
    out = plannerlib.interpolate(KNOT_T, values, np.array([-1.0, 9.0]), kind)
    np.testing.assert_allclose(out, [1.0, 4.0])


@pytest.mark.parametrize("kind", plannerlib.INTERPOLATIONS)
def test_interpolation_matrix_matches_interpolate(kind):
    rng = np.random.default_rng(0)
    values = rng.normal(size=(len(KNOT_T), 12))
    W = plannerlib.interpolation_matrix(KNOT_T, QUERY_T, kind)
    assert W.shape == (len(QUERY_T), len(KNOT_T))
    np.testing.assert_allclose(W @ values, plannerlib.interpolate(KNOT_T, values, QUERY_T, kind), atol=1e-12)
    # A spline of a constant is that constant: every row sums to one.
    np.testing.assert_allclose(W.sum(axis=1), 1.0, atol=1e-12)


def test_single_knot_is_a_constant():
    out = plannerlib.interpolate(np.array([0.0]), np.array([[1.0, 2.0]]), QUERY_T, "cubic")
    np.testing.assert_allclose(out, np.tile([1.0, 2.0], (len(QUERY_T), 1)))


def test_unknown_interpolation_is_rejected():
    with pytest.raises(ValueError, match="kind"):
        plannerlib.interpolate(KNOT_T, KNOT_T, QUERY_T, "quintic")


# --------------------------------------------------------------------------------------
# The planner
# --------------------------------------------------------------------------------------
def test_planner_buffers_have_the_configured_shapes():
    ps = sampler()
    try:
        assert (ps.N, ps.H, ps.K) == (4, 5, 3)
        assert ps.ctrl.shape == (4, 5, 12)
        assert ps.W.shape == (5, 3)
        np.testing.assert_allclose(ps.sigma, np.tile(0.1 * 0.5 * (ps.hi - ps.lo), (3, 1)))
    finally:
        ps.close()


def test_without_first_knot_noise_every_candidate_starts_on_the_nominal(home_state):
    _, data = home_state
    ps = sampler(dataclasses.replace(TINY, n_samples=8, perturb_first_knot=False))
    try:
        ps.plan(data)
        cand = ps.rollout_candidates()
        np.testing.assert_allclose(cand["knots"][:, 0], np.broadcast_to(cand["knots"][0, 0], (8, 12)), atol=1e-12)
        np.testing.assert_allclose(cand["ctrl"][:, 0], np.broadcast_to(cand["ctrl"][0, 0], (8, 12)), atol=1e-12)
        assert not np.allclose(cand["knots"][:, 1], cand["knots"][0, 1])  # later knots still explore
    finally:
        ps.close()


def test_with_one_sample_the_plan_is_the_previous_plan_resampled(home_state):
    # n_samples=1 leaves only candidate 0: the new plan must be the old one evaluated at the new time.
    _, data = home_state
    ps = sampler(dataclasses.replace(TINY, n_samples=1))
    try:
        t_prev = float(data.time) - 0.02
        old = go1.HOME_JOINTS + np.array([[0.1], [-0.2], [0.05]]) * np.linspace(0.5, 1.0, 12)
        ps.plan_t0, ps.plan_knots = t_prev, old.copy()
        ps.plan(data)
        expected = plannerlib.interpolate(t_prev + ps.knot_offsets, old, data.time + ps.knot_offsets, "cubic")
        np.testing.assert_allclose(ps.plan_knots, expected, atol=1e-12)
        assert ps.plan_t0 == data.time
    finally:
        ps.close()


def test_candidate_zero_is_the_nominal_and_the_plan_never_gets_worse(home_state):
    _, data = home_state
    ps = sampler()
    try:
        ps.plan(data)
        first = ps.plan_knots.copy()
        ps.plan(data)  # same time: the resampled previous best is the previous best itself
        cand = ps.rollout_candidates()
        np.testing.assert_allclose(cand["knots"][0], first, atol=1e-12)
        assert ps.best_cost <= cand["costs"][0] + 1e-12
        assert ps.best_cost == pytest.approx(cand["costs"].min())
        assert cand["ctrl"].shape == (4, 5, 12) and cand["time"].shape == (4, 5)
    finally:
        ps.close()


def test_noise_is_clamped_to_the_control_range(home_state):
    _, data = home_state
    ps = sampler(dataclasses.replace(TINY, n_samples=16, exploration=2.0))
    try:
        ps.plan(data)
        knots = ps.rollout_candidates()["knots"]
        assert np.all(knots >= ps.lo - 1e-12) and np.all(knots <= ps.hi + 1e-12)
        # With a std as wide as the range, some knots must sit on a limit.
        assert np.isclose(knots, ps.lo).any() or np.isclose(knots, ps.hi).any()
    finally:
        ps.close()


def test_same_seed_same_plan_other_seed_other_plan(home_state):
    _, data = home_state
    plans = []
    for seed in (3, 3, 4):
        ps = sampler(seed=seed)
        try:
            ps.plan(data)
            ps.plan(data)
            plans.append(ps.rollout_candidates()["knots"])
        finally:
            ps.close()
    np.testing.assert_array_equal(plans[0], plans[1])
    assert not np.allclose(plans[0][1:], plans[2][1:])


def test_cross_entropy_refinement_keeps_the_best(home_state):
    _, data = home_state
    ps = sampler(dataclasses.replace(TINY, refine_iterations=2, n_elite=2))
    try:
        cost = ps.plan(data)
        assert np.isfinite(cost)
        assert cost <= ps.rollout_candidates()["costs"][0] + 1e-12  # candidate 0 of the last round is the best so far
    finally:
        ps.close()


def test_refinement_never_ends_worse_than_plain_sampling_from_the_same_draw(home_state):
    # Same seed, same state: the first round of both planners draws the same candidates, so the
    # refined planner starts from plain sampling's winner and can only keep or beat it.
    _, data = home_state
    plain, refined = sampler(dataclasses.replace(TINY, n_samples=6)), \
        sampler(dataclasses.replace(TINY, n_samples=6, refine_iterations=2, n_elite=2))
    try:
        c_plain, c_refined = plain.plan(data), refined.plan(data)
        assert np.isfinite(c_plain) and c_refined <= c_plain + 1e-12
    finally:
        plain.close()
        refined.close()


def test_refinement_rounds_roll_out_refine_samples_candidates(home_state):
    _, data = home_state
    ps = sampler(dataclasses.replace(TINY, n_samples=6, refine_iterations=1, refine_samples=3))
    try:
        calls = []
        roll = ps._rollout
        ps._rollout = lambda knots: calls.append(len(knots)) or roll(knots)
        cost = ps.plan(data)
        assert calls == [6, 3]
        last = ps.rollout_candidates()
        assert len(last["costs"]) == 3 and last["ctrl"].shape[0] == 3
        assert cost <= last["costs"][0] + 1e-12  # round 2's candidate 0 is round 1's winner
    finally:
        ps.close()


def test_planning_without_warmstart_is_the_same_physics(home_state):
    # The solver's starting point changes, not its solution: states agree to the solver tolerance.
    _, data = home_state
    cfg = dataclasses.replace(TINY, n_samples=3)
    warm, cold = sampler(cfg), sampler(dataclasses.replace(cfg, planning_warmstart=False))
    try:
        assert not warm.model.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_WARMSTART
        assert cold.model.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_WARMSTART
        c_warm, c_cold = warm.plan(data), cold.plan(data)
        np.testing.assert_allclose(cold.state_out, warm.state_out, atol=1e-4)
        assert c_cold == pytest.approx(c_warm, rel=1e-4)
    finally:
        warm.close()
        cold.close()


def test_refinement_on_demand_runs_from_a_cost_jump_for_the_hold_time():
    # The trigger alone, on a made-up cost trace: flat at 10, a jump to 50 at 1.0 s, flat again.
    cfg = dataclasses.replace(TINY, refine_iterations=1, refine_cost_ratio=2.0, refine_hold_s=0.1,
                              replan_period_s=0.01)
    ps = sampler(cfg)
    try:
        times = np.round(np.arange(0.0, 2.0, 0.01), 6)
        costs = np.where((times >= 1.0) & (times < 1.05), 50.0, 10.0)
        refined = np.array([ps._wants_extra_compute(t, c) for t, c in zip(times, costs)])
        assert not refined[times < 1.0].any()
        assert refined[(times >= 1.0) & (times < 1.14)].all()  # the jump, then 0.1 s of hold
        assert not refined[times >= 1.15].any()
        # A cost that never settles (nan, inf) refines too.
        assert ps._wants_extra_compute(3.0, np.inf)
        ps.reset()
        assert not ps._wants_extra_compute(0.0, 1e6)  # after a reset the first cost is the new baseline
    finally:
        ps.close()


def test_refinement_on_demand_counts_the_refined_replans(home_state):
    _, data = home_state
    always = sampler(dataclasses.replace(TINY, refine_iterations=1))
    never = sampler(dataclasses.replace(TINY, refine_iterations=1, refine_cost_ratio=1e9))
    try:
        for ps in (always, never):
            for _ in range(3):
                ps.plan(data)
        assert always.stats["extra_replans"] == 3 and always.stats["rollouts"] == 3 * 2 * TINY.n_samples
        assert never.stats["extra_replans"] == 0 and never.stats["rollouts"] == 3 * TINY.n_samples
        assert 0 < always.stats["plan_wall_max_s"] <= always.stats["plan_wall_s"]
    finally:
        always.close()
        never.close()


def test_rounds_on_demand_run_one_round_until_the_cost_jumps(home_state):
    # Compute on demand gates the further rounds as it gates the refinement: with a ratio no cost
    # reaches only the first round runs (and plans as a one-round planner, bit for bit).
    _, data = home_state
    two = dataclasses.replace(TINY, iterations=2)
    always, never = sampler(two), sampler(dataclasses.replace(two, refine_cost_ratio=1e9))
    one = sampler(dataclasses.replace(TINY, iterations=1))
    try:
        for _ in range(3):
            costs = [ps.plan(data) for ps in (always, never, one)]
        assert always.stats["extra_replans"] == 3 and always.stats["rollouts"] == 3 * 2 * TINY.n_samples
        assert never.stats["extra_replans"] == 0 and never.stats["rollouts"] == 3 * TINY.n_samples
        assert one.stats["extra_replans"] == 0
        np.testing.assert_array_equal(never.plan_knots, one.plan_knots)
        assert costs[1] == costs[2]
        # After a reset the first cost is the baseline; a cost far above it switches the rounds on.
        low = dataclasses.replace(two, refine_cost_ratio=2.0, refine_hold_s=0.05)
        ps = sampler(low)
        try:
            assert not ps._wants_extra_compute(0.0, 10.0)
            assert ps._wants_extra_compute(0.01, 25.0) and ps._wants_extra_compute(0.05, 10.0)
            assert not ps._wants_extra_compute(0.07, 10.0)
        finally:
            ps.close()
    finally:
        for ps in (always, never, one):
            ps.close()


def test_refined_preset_is_tuned_plus_one_cross_entropy_iteration_in_a_lighter_model():
    tuned, refined = plannerlib.tuned(), plannerlib.refined()
    assert refined.refine_iterations == 1
    assert not refined.planning_warmstart and not refined.planning_frictionloss
    assert dataclasses.replace(refined, refine_iterations=0, planning_warmstart=True,
                               planning_frictionloss=True) == tuned
    assert plannerlib.with_refinement(tuned) == refined
    # with_refinement touches only those three fields, whatever the base.
    small = dataclasses.replace(tuned, n_samples=8, horizon_s=0.1)
    assert dataclasses.replace(plannerlib.with_refinement(small), refine_iterations=0, planning_warmstart=True,
                               planning_frictionloss=True) == small


def test_antithetic_noise_comes_in_mirrored_pairs(home_state):
    _, data = home_state
    ps = sampler(dataclasses.replace(TINY, n_samples=5, antithetic=True, exploration=0.01))
    try:
        ps.plan(data)
        knots = ps.rollout_candidates()["knots"]
        # Candidates 1, 2 and 3, 4 are nominal + e and nominal - e (no clamping at this small std).
        np.testing.assert_allclose(knots[1] - knots[0], -(knots[3] - knots[0]), atol=1e-12)
        np.testing.assert_allclose(knots[2] - knots[0], -(knots[4] - knots[0]), atol=1e-12)
        assert not np.allclose(knots[1], knots[0])
    finally:
        ps.close()


def test_wide_exploration_widens_the_second_half_of_the_noisy_candidates(home_state):
    _, data = home_state
    ps = sampler(dataclasses.replace(TINY, n_samples=401, exploration=0.001, wide_exploration=0.01))
    try:
        ps.plan(data)
        knots = ps.rollout_candidates()["knots"]
        dev = knots[1:] - knots[0]  # 400 noisy candidates: 200 narrow, then 200 wide
        sigma = 0.5 * (ps.hi - ps.lo)
        narrow, wide = (dev[:200] / sigma).std(), (dev[200:] / sigma).std()
        assert narrow == pytest.approx(0.001, rel=0.1)
        assert wide == pytest.approx(0.01, rel=0.1)
    finally:
        ps.close()


def test_kept_elites_are_last_replans_runners_up_resampled(home_state):
    _, data = home_state
    ps = sampler(dataclasses.replace(TINY, n_samples=6, keep_elites=2))
    try:
        ps.plan(data)
        first = ps.rollout_candidates()
        order = [i for i in np.argsort(first["costs"]) if i != int(np.argmin(first["costs"]))][:2]
        ps.plan(data)  # same time: resampling is the identity
        knots = ps.rollout_candidates()["knots"]
        np.testing.assert_allclose(knots[1:3], first["knots"][order], atol=1e-12)
    finally:
        ps.close()


def test_mpc_controller_runs_through_the_runner_without_nan():
    ctl = plannerlib.MPCController(TINY)
    try:
        traj = runner.run(ctl, runner.Scenario(duration_s=0.1, seed=1))
    finally:
        ctl.close()
    f = traj.frame
    assert len(f) == 6
    assert np.isfinite(f.drop(columns=["t"]).select_dtypes("number").to_numpy()).all()
    assert traj.meta["controller"]["controller"] == "mpc"
    assert traj.meta["controller"]["replans"] == 5
    assert traj.meta["controller"]["plan_ms_mean"] > 0


@pytest.mark.parametrize("preset", sorted(plannerlib.PRESETS))
def test_presets_are_valid(preset):
    cfg = plannerlib.PRESETS[preset]()
    assert isinstance(cfg, plannerlib.PlannerConfig)
    assert cfg.horizon_steps >= 1


def test_paper_preset_matches_the_authors_settings():
    cfg = plannerlib.paper()
    assert (cfg.n_samples, cfg.horizon_s, cfg.planning_timestep_s, cfg.n_knots, cfg.interpolation, cfg.exploration) \
        == (10, 0.35, 0.01, 3, "cubic", 0.1)
    assert cfg.cost.name == "paper_task"


BAD_CONFIGS = {
    "n_samples zero": ({"n_samples": 0}, ValueError, "n_samples"),
    "n_samples float": ({"n_samples": 2.5}, TypeError, "n_samples"),
    "horizon negative": ({"horizon_s": -0.1}, ValueError, "horizon_s"),
    "horizon below the step": ({"horizon_s": 0.001}, ValueError, "horizon_s"),
    "planning step zero": ({"planning_timestep_s": 0.0}, ValueError, "planning_timestep_s"),
    "knots zero": ({"n_knots": 0}, ValueError, "n_knots"),
    "interpolation unknown": ({"interpolation": "spline"}, ValueError, "interpolation"),
    "exploration negative": ({"exploration": -0.1}, ValueError, "exploration"),
    "exploration string": ({"exploration": "0.1"}, TypeError, "exploration"),
    "replan period zero": ({"replan_period_s": 0.0}, ValueError, "replan_period_s"),
    "control dt nan": ({"control_dt_s": float("nan")}, ValueError, "control_dt_s"),
    "solver iterations zero": ({"solver_iterations": 0}, ValueError, "solver_iterations"),
    "nthread zero": ({"nthread": 0}, ValueError, "nthread"),
    "planning cone unknown": ({"planning_cone": "round"}, ValueError, "planning_cone"),
    "too many kept elites": ({"n_samples": 4, "keep_elites": 4}, ValueError, "keep_elites"),
    "antithetic as text": ({"antithetic": "yes"}, TypeError, "antithetic"),
    "first-knot flag as a number": ({"perturb_first_knot": 1}, TypeError, "perturb_first_knot"),
    "wide exploration negative": ({"wide_exploration": -0.2}, ValueError, "wide_exploration"),
    "refine negative": ({"refine_iterations": -1}, ValueError, "refine_iterations"),
    "n_elite zero": ({"n_elite": 0}, ValueError, "n_elite"),
    "refine samples above n_samples": ({"n_samples": 4, "refine_samples": 5}, ValueError, "refine_samples"),
    "refine samples one": ({"refine_samples": 1}, ValueError, "refine_samples"),
    "warmstart as a number": ({"planning_warmstart": 0}, TypeError, "planning_warmstart"),
    "refine cost ratio at 1": ({"refine_cost_ratio": 1.0}, ValueError, "refine_cost_ratio"),
    "refine cost ratio negative": ({"refine_cost_ratio": -2.0}, ValueError, "refine_cost_ratio"),
    "refine hold negative": ({"refine_hold_s": -0.1}, ValueError, "refine_hold_s"),
    "refine baseline zero": ({"refine_baseline_s": 0.0}, ValueError, "refine_baseline_s"),
    "frictionloss as text": ({"planning_frictionloss": "no"}, TypeError, "planning_frictionloss"),
    "cost not a Cost": ({"cost": "walking"}, TypeError, "cost"),
}


@pytest.mark.parametrize("fields, error, name", BAD_CONFIGS.values(), ids=BAD_CONFIGS.keys())
def test_bad_planner_config_names_the_field(fields, error, name):
    with pytest.raises(error, match=rf"PlannerConfig\.{name}"):
        plannerlib.PlannerConfig(**fields)


def test_dropping_joint_friction_is_the_planning_models_only():
    s = sampler(dataclasses.replace(TINY, planning_frictionloss=False))
    try:
        assert s.model.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_FRICTIONLOSS
        sim = go1.make_model("flat")
        assert not sim.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_FRICTIONLOSS
        assert (sim.dof_frictionloss[6:] > 0).all()  # the simulated joints keep their friction
    finally:
        s.close()


def test_planning_cone_is_the_planning_models_only():
    cfg = dataclasses.replace(TINY, planning_cone="pyramidal")
    s = sampler(cfg)
    try:
        assert s.model.opt.cone == mujoco.mjtCone.mjCONE_PYRAMIDAL
        assert go1.make_model("flat").opt.cone == mujoco.mjtCone.mjCONE_ELLIPTIC
    finally:
        s.close()


def test_planner_and_controller_reject_a_non_config():
    with pytest.raises(TypeError, match="PlannerConfig"):
        plannerlib.PredictiveSampler({"n_samples": 4}, go1.scene("flat"))
    with pytest.raises(TypeError, match="PlannerConfig"):
        plannerlib.MPCController("tuned")


def test_bench_planner_prints_the_ratio_last():
    out = subprocess.run([sys.executable, str(paths.REPO_ROOT / "benchmarks" / "bench_planner.py"),
                          "--replans", "2", "--samples", "4", "--horizon", "0.05"],
                         capture_output=True, text=True, timeout=120, check=True)
    lines = out.stdout.strip().splitlines()
    assert re.fullmatch(r"ratio planning/\(raw x threads\): \d+\.\d\d", lines[-1]), lines[-1]
    assert any(line.startswith("rollout fraction of planning time: ") for line in lines)
    assert any(line.startswith("planning simulated steps/s") for line in lines)
    assert any(line.startswith("raw single-thread mj_step steps/s") for line in lines)


# --------------------------------------------------------------------------------------
# Rounds of predictive sampling per replan (the compute MJPC spends between physics steps)
# --------------------------------------------------------------------------------------
def test_more_rounds_never_plan_worse_than_the_first_round(home_state):
    model, data = home_state
    one = sampler(dataclasses.replace(TINY, iterations=1), seed=3)
    three = sampler(dataclasses.replace(TINY, iterations=3), seed=3)
    c1, c3 = one.plan(data), three.plan(data)
    # The first round draws the same noise, so round one's winner is candidate 0 of round two.
    assert c3 <= c1
    assert three.stats["rollouts"] == 3 * TINY.n_samples
    assert one.stats["rollouts"] == TINY.n_samples


def test_later_rounds_keep_the_winner_as_candidate_zero(home_state):
    model, data = home_state
    one = sampler(dataclasses.replace(TINY, iterations=1), seed=5)
    two = sampler(dataclasses.replace(TINY, iterations=2), seed=5)
    one.plan(data)
    two.plan(data)
    # Round two's candidate 0 is round one's winner, rolled out again from the same state.
    np.testing.assert_array_equal(two.knots[0], one.plan_knots)
    assert float(two.last_costs[0]) == pytest.approx(one.best_cost, rel=1e-12)
    assert two.best_cost <= one.best_cost


def test_one_round_is_the_plain_planner_bit_for_bit(home_state):
    model, data = home_state
    a = sampler(TINY, seed=2)
    b = sampler(dataclasses.replace(TINY, iterations=1), seed=2)
    for _ in range(3):
        assert a.plan(data) == b.plan(data)
    np.testing.assert_array_equal(a.plan_knots, b.plan_knots)


def test_compute_counts_every_round():
    cfg = dataclasses.replace(TINY, iterations=3, refine_iterations=1)
    assert cfg.rollouts_per_replan == 4 * TINY.n_samples
    assert cfg.planning_steps_per_s == pytest.approx(4 * TINY.n_samples * cfg.horizon_steps / TINY.replan_period_s)


@pytest.mark.parametrize("iterations", [0, 65, 1.5])
def test_bad_iterations_name_the_field(iterations):
    with pytest.raises((ValueError, TypeError), match="PlannerConfig.iterations"):
        dataclasses.replace(TINY, iterations=iterations)


def test_the_outcome_does_not_depend_on_the_thread_count():
    # Planning happens in simulated time and every rollout is independent, so the trial is the
    # same whether one thread or two roll the candidates out.
    cfg = dataclasses.replace(plannerlib.study(), n_samples=8)  # the study's planner, two rounds a replan
    assert cfg.iterations == 2
    sc = runner.Scenario(duration_s=0.3, seed=4)
    frames = []
    for nthread in (1, 2):
        ctl = plannerlib.MPCController(dataclasses.replace(cfg, nthread=nthread))
        frames.append(runner.run(ctl, sc).frame)
        ctl.close()
    assert len(frames[0]) > 10
    np.testing.assert_array_equal(frames[0].to_numpy(float), frames[1].to_numpy(float))


def test_recording_changes_nothing_and_keeps_one_record_per_replan():
    cfg = dataclasses.replace(TINY, n_samples=6)
    sc = runner.Scenario(duration_s=0.2, seed=1)
    plain = runner.run(plannerlib.MPCController(cfg), sc).frame
    ctl = plannerlib.MPCController(cfg, record=True)
    recorded = runner.run(ctl, sc).frame
    np.testing.assert_array_equal(plain.to_numpy(float), recorded.to_numpy(float))
    rec = ctl.recorder.arrays()
    n = ctl.planner.stats["replans"]
    assert rec["time"].shape == (n,) and rec["predicted"].shape == (n, ctl.planner.H, 7)
    assert rec["qpos"].shape == (n, 19) and rec["ctrl"].shape == (n, 12)
    np.testing.assert_allclose(np.diff(rec["time"]), cfg.replan_period_s, atol=1e-9)


def test_goal_ramp_raises_the_velocity_goal_over_its_time():
    cfg = dataclasses.replace(TINY, n_samples=4, goal_ramp_s=0.1)
    ctl = plannerlib.MPCController(cfg)
    goals = []
    real_plan = None

    def spy(data):
        goals.append((float(data.time), ctl.planner.cost.params.goal_vx_mps))
        return real_plan(data)

    sc = runner.Scenario(duration_s=0.2, seed=1, command_vx_mps=0.5)
    loop = runner.ClosedLoop(ctl, sc)
    real_plan = ctl.planner.plan
    ctl.planner.plan = spy
    while not loop.done:
        loop.step()
    ctl.close()
    t, g = np.array(goals).T
    np.testing.assert_allclose(g, 0.5 * np.minimum(1.0, t / 0.1), atol=1e-9)
    assert g[0] == 0.0 and g[-1] == 0.5 and ((g > 0) & (g < 0.5)).sum() >= 5


def _goals_and_speeds(cfg, duration_s=0.3):
    """Run a short walk; per replan, the time, the velocity goal the planner used and the measured vx."""
    ctl = plannerlib.MPCController(cfg)
    rows = []
    loop = runner.ClosedLoop(ctl, runner.Scenario(duration_s=duration_s, seed=1, command_vx_mps=0.5))
    real_plan = ctl.planner.plan

    def spy(data):
        rows.append((float(data.time), ctl.planner.cost.params.goal_vx_mps, float(data.qvel[0])))
        return real_plan(data)

    ctl.planner.plan = spy
    while not loop.done:
        loop.step()
    ctl.close()
    return np.array(rows).T


def test_velocity_integral_adds_the_integrated_speed_error_to_the_goal():
    cfg = dataclasses.replace(TINY, velocity_integral_gain=2.0, velocity_integral_band_mps=1.0,
                              velocity_integral_limit_mps=0.3)
    t, goal, vx = _goals_and_speeds(cfg)
    offset, expected = 0.0, []
    for v in vx:
        offset = float(np.clip(offset + 2.0 * cfg.replan_period_s * (0.5 - v), -0.3, 0.3))
        expected.append(0.5 + offset)
    np.testing.assert_allclose(goal, expected, atol=1e-12)
    assert goal[-1] > 0.5 + 0.01  # the robot starts at rest: the offset has grown


def test_velocity_integral_holds_outside_its_band_and_within_its_limit():
    # From rest the speed error (0.5 m/s) is outside the default 0.2 m/s band: no wind-up.
    t, goal, vx = _goals_and_speeds(dataclasses.replace(TINY, velocity_integral_gain=5.0))
    assert np.all(np.abs(0.5 - vx) > 0.2) and np.all(goal == 0.5)
    # A large gain is stopped at the limit.
    cfg = dataclasses.replace(TINY, velocity_integral_gain=50.0, velocity_integral_band_mps=1.0,
                              velocity_integral_limit_mps=0.05)
    t, goal, vx = _goals_and_speeds(cfg)
    assert goal.max() == pytest.approx(0.55) and goal.min() >= 0.5


def test_no_velocity_integral_keeps_the_command_as_the_goal():
    t, goal, vx = _goals_and_speeds(TINY)
    assert np.all(goal == 0.5)


@pytest.mark.parametrize("field, value", [("velocity_integral_gain", -1.0), ("velocity_integral_band_mps", 0.0),
                                          ("velocity_integral_limit_mps", 3.0)])
def test_bad_velocity_integral_names_the_field(field, value):
    with pytest.raises(ValueError, match=f"PlannerConfig.{field}"):
        dataclasses.replace(TINY, **{field: value})


@pytest.mark.parametrize("ramp", [-0.5, 61.0])
def test_bad_goal_ramp_names_the_field(ramp):
    with pytest.raises(ValueError, match="PlannerConfig.goal_ramp_s"):
        dataclasses.replace(TINY, goal_ramp_s=ramp)


def test_the_study_cost_sees_a_calf_on_the_ground_that_the_clearance_terms_of_walking_miss():
    # The robot at home, 4 cm lower: every foot deep in the floor and the lower calves touching it.
    model = go1.make_model("flat")
    data = mujoco.MjData(model)
    go1.reset_to_home(model, data)
    data.qpos[2] -= 0.04
    mujoco.mj_forward(model, data)
    layout = go1.Layout(model)
    assert "calf" in (go1.non_foot_ground_contact(layout, data) or "")  # the simulation's failure
    mc = go1.ModelConfig()

    def term_costs(cost):
        batch = costs.RolloutBatch(time=np.zeros((1, 1)), qpos=data.qpos[None, None].copy(),
                                   qvel=data.qvel[None, None].copy(), ctrl=data.ctrl[None, None].copy(),
                                   sensordata=data.sensordata[None, None].copy(), layout=layout, params=cost.params,
                                   kp=mc.kp, kv=mc.kv, torque_limits=mc.torque_limits())
        return cost.breakdown(batch).set_index("term")["cost"]

    walking = term_costs(costs.walking())
    assert walking["knee_clearance"] == 0.0 and walking["shin_clearance"] == 0.0
    study = term_costs(plannerlib.study().cost)
    assert study["calf_clearance"] > 0.0


def test_the_lean_planning_model_is_the_same_physics_and_sensors_bit_for_bit(home_state):
    # The planning model drops the visual meshes and the accelerometer; rollouts must not notice.
    _, data = home_state
    s = sampler(dataclasses.replace(TINY, n_samples=3, horizon_s=0.1))
    try:
        assert s.model.ngeom < go1.make_model("flat", s.model_cfg).ngeom
        types = {int(t) for t in s.model.sensor_type}
        assert int(mujoco.mjtSensor.mjSENS_ACCELEROMETER) not in types
        s.plan(data)
        full = go1.make_model("flat", s.model_cfg)
        assert full.opt.disableflags == s.model.opt.disableflags
        lean_layout, full_layout = go1.Layout(s.model), go1.Layout(full)
        states = np.zeros_like(s.state_out)
        sens = np.zeros((*s.state_out.shape[:2], full.nsensordata))
        mj_rollout.rollout([full] * s.N, [mujoco.MjData(full)], s.init_state, s.ctrl, state=states, sensordata=sens,
                        nstep=s.H)
        np.testing.assert_array_equal(s.state_out, states)
        for name, sl in lean_layout.sensors.items():
            np.testing.assert_array_equal(s.sens_out[..., sl], sens[..., full_layout.sensor(name)], err_msg=name)
    finally:
        s.close()
