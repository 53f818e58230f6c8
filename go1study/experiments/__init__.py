"""The paper's experiments as thin compositions: a controller, a scenario, the runner, the metrics.

Notebooks 07 to 13 are built from this package, one module per concern:

* :mod:`~go1study.experiments.configs`: one frozen config per experiment, with ``paper()`` and
  ``fast()`` presets (``study()`` picks by fast mode);
* :mod:`~go1study.experiments.specs`: :class:`ControllerSpec` (serializable, so trials can be cached
  by it), :func:`ppo`, :func:`mpc`, :func:`stand`, :func:`study_planner`;
* :mod:`~go1study.experiments.roster`: :func:`study_controllers` (three trained policies and the MPC);
* :mod:`~go1study.experiments.scenarios`: :func:`walk_scenario`, :func:`push_scenario` (a push at a
  seed-dependent time, the same for every controller);
* :mod:`~go1study.experiments.trials`: :func:`run_cached`, :func:`run_many` and :func:`sweep` (batches
  through :mod:`go1study.executor`), every trial cached on
  disk by a hash of what decides it (:data:`TRIAL_CODE`);
* :mod:`~go1study.experiments.summaries`: one dict of numbers per trial (:func:`walk_summary`,
  :func:`push_summary`, :func:`cot_summary`, :func:`recovery_summary`);
* :mod:`~go1study.experiments.pushes` (:func:`push_study`) and :mod:`~go1study.experiments.maxpush`
  (:func:`max_push_force`, :func:`first_failing_push`);
* :mod:`~go1study.experiments.figures`: tidy time series, the push figure, videos;
* :mod:`~go1study.experiments.results` (tables with provenance), :mod:`~go1study.experiments.tables`;
* :mod:`~go1study.experiments.pushcurve`: the largest push as a survival curve (:func:`max_push_curve`);
* :mod:`~go1study.experiments.policies`: every shipped PPO policy (recipe × training seed) on the
  bars' trials of :mod:`go1study.reliability` (``data/results/rl_policies.csv``; a command,
  ``python -m go1study.experiments.policies``, so imported on its own, not re-exported);
* :mod:`~go1study.experiments.grounds`: every controller on the slippery floor and held-out
  heightfields, each pair put to a test (does domain randomization close the gap? notebook 11);
* :mod:`~go1study.experiments.claims`: :data:`PAPER`, :data:`CLAIMS`, :func:`claims_table` (each claim
  put to a named test), :func:`settling_sensitivity` and :func:`forest_plot`.

Every public name is re-exported here: ``experiments.run_cached(...)``.
"""

from go1study.experiments.specs import (
    CONTROLLER_KINDS,
    ControllerSpec,
    make_controller,
    mpc,
    ppo,
    stand,
    study_planner,
)
from go1study.experiments.roster import (
    STUDY_POLICY_SEEDS,
    by_policy,
    labels,
    one_per_label,
    policy_folder,
    study_controllers,
    study_policies,
)
from go1study.experiments.configs import (
    CONFIGS,
    PUSH_RESPONSE,
    CotConfig,
    MaxPushConfig,
    PushStudyConfig,
    PushTrialConfig,
    RecoveryConfig,
    TerrainConfig,
    VideoConfig,
    WalkStudyConfig,
)
from go1study.experiments.scenarios import (
    STUDY_LOG_DT_S,
    push_direction,
    push_scenario,
    push_time,
    trial_push,
    walk_scenario,
)
from go1study.experiments.summaries import (
    SETTLING_BANDS_MPS,
    cot_summary,
    joint_usage_summary,
    push_definitions,
    push_summary,
    recovery_definitions,
    recovery_summary,
    settling_band_column,
    walk_summary,
)
from go1study.experiments.trials import (
    TRIAL_CODE,
    TrialsFailed,
    code_fingerprint,
    progress_bar,
    release,
    run_cached,
    run_many,
    sweep,
    trial_key,
    trial_row,
    trials_dir,
)
from go1study.experiments.figures import (
    PALETTE,
    palette,
    plot_push_response,
    push_aligned,
    timeseries,
    trajectory_model,
    video,
)
from go1study.experiments.results import (
    RESULT_TABLES,
    git_state,
    load_results,
    provenance,
    read_results,
    read_results_record,
    results_dir,
    results_path,
    write_results,
)
from go1study.experiments.tables import fmt_mean_std, mean_std, per_policy_table, rl_minus_mpc, summary_table
from go1study.experiments.pushes import PushStudy, push_study, push_table, push_videos
from go1study.experiments.maxpush import (
    first_failing_push,
    max_push_force,
    max_push_sweep,
    monotonicity_violations,
)
from go1study.experiments.claims import (
    CLAIMS,
    DIFFERENCES,
    PAPER,
    VERDICTS,
    Claim,
    bar_problems,
    claims_table,
    evaluate_claim,
    forest_plot,
    settling_sensitivity,
)
from go1study.experiments.pushcurve import PushCurveConfig, max_push_curve
from go1study.metrics import cumulative_energy, joint_usage
from go1study.runner import PUSH_DIRECTIONS, Push, Scenario, Trajectory, push_along
