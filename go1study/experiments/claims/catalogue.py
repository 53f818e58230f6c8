"""The paper's numbers and claims as data: :data:`PAPER`, :data:`DIFFERENCES` and :data:`CLAIMS`.

Each :class:`Claim` names a results table and column, the trials on each side, the paper's
direction and the test that decides it (a :data:`TESTS` key);
:func:`~go1study.experiments.claims.evaluate.evaluate_claim` puts it to that test.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

from go1study._validate import check_choice

#: The paper's numbers (PAPER_FACTS.md), for reference lines and the final table.
PAPER = {
    "vy_variance": {"RL": 0.0012, "MPC": 0.056},
    "command_vx_mps": 0.5,
    "push_force_n": 150.0,
    "push_duration_s": 0.2,
    "push_+x_deviation": {"RL": 0.4, "MPC": 0.65},
    "push_+x_settling_advantage_rl_s": 0.25,
    "push_-x_settling_disadvantage_rl_s": 0.3,
    "push_y_settling_advantage_rl_s": 0.33,
    "max_push_n": {"RL": {"+x": 520.0, "-x": 950.0, "+y": 210.0, "-y": 250.0},
                   "MPC": {"+x": 260.0, "-x": 330.0, "+y": 290.0, "-y": 340.0}},
    "cot": {"RL": 1.768, "MPC": 2.993},
    "cot_duration_s": 50.0,
}

#: What differs from the paper's setup, written beside every claim it bears on.
DIFFERENCES = {
    "control_rate": "RL acts at 50 Hz and the MPC replans at 100 Hz (the paper credits RL's lower cost of "
                    "transport to its higher control rate)",
    "torque_limits": "torque limits are the Go1's 23.7 N·m (abduction, hip) and 35.55 N·m (knee), against the "
                     "authors' ±33.5 N·m on every joint",
    "trot_clock": "both controllers are given a 2 Hz trot clock (the PPO observation and reward, the planner's gait "
                  "cost); the authors' MPC cost had no gait schedule",
    "training_pushes": "the PPO policy met random 100-200 N pushes during training",
    "mass": "the model weighs 12.74 kg against the paper's 12.0 kg (the paper's formula with 12.0 kg is used)",
}

#: The tests a claim can name.
TESTS = {"welch": "Welch t", "mann_whitney": "Mann-Whitney U", "settling": "log-rank",
         "one_sample": "one-sample t", "paired": "paired t", "falls": "Fisher exact",
         "proportion": "Fisher exact", "curve": "cluster bootstrap"}


@dataclass(frozen=True)
class Claim:
    """One checkable statement of the paper, as a comparison of two groups of trials (or one with a constant)."""

    id: str
    """Row id: the PAPER_FACTS.md claim number, with a letter where a claim has several parts."""
    experiment: str
    """What was run."""
    metric: str
    """The quantity compared, with units."""
    table: str
    """The results table (a :data:`RESULT_TABLES` name)."""
    column: str
    """The table's column holding the metric (for ``falls`` and ``proportion``: a boolean column)."""
    where: tuple = ()
    """``(column, value)`` filters shared by both sides."""
    expected: str = "<"
    """The paper's direction of ``lhs − rhs``: ``<`` (negative) or ``>``; ``none``: no trial falls (``falls``)."""
    test: str = "welch"
    """A :data:`TESTS` key."""
    lhs: tuple | None = None
    """Filters of the left side; None: ``where`` and controller RL."""
    rhs: tuple | float | None = None
    """Filters of the right side, a constant, or None: ``where`` and controller MPC."""
    minus: str | None = None
    """``paired`` only: the column subtracted from ``column`` within each trial."""
    responses_only: bool = False
    """Use only trials that did not fail (response metrics after a push)."""
    band_dependent: bool = False
    """A settling time: :func:`settling_sensitivity` recomputes it for other bands."""
    paper_rl: str = "—"
    """The paper's RL number or statement."""
    paper_mpc: str = "—"
    """The paper's MPC number or statement."""
    paper_says: str = ""
    """The paper's direction, in words."""
    differs: tuple[str, ...] = ()
    """Keys of :data:`DIFFERENCES` that bear on this claim."""
    ranking: str | None = None
    """``torque`` or ``motion``: also state each controller's joints in the order of that measure."""
    paper_diff: float | None = None
    """The paper's own difference ``lhs − rhs`` where it gives one (the reason says whether our interval holds it)."""

    def __post_init__(self):
        check_choice("Claim.test", self.test, TESTS)
        check_choice("Claim.expected", self.expected, ("<", ">", "none"))
        if (self.expected == "none") != (self.test == "falls"):
            raise ValueError(f"Claim {self.id}: expected='none' goes with test='falls' and only with it, "
                             f"got expected={self.expected!r}, test={self.test!r}")
        if (self.minus is None) == (self.test == "paired"):
            raise ValueError(f"Claim {self.id}: test='paired' needs minus= (and only it takes one)")
        if self.ranking is not None:
            check_choice("Claim.ranking", self.ranking, ("torque", "motion"))
        unknown = [k for k in self.differs if k not in DIFFERENCES]
        if unknown:
            raise ValueError(f"Claim {self.id}: differs holds {unknown}; allowed: {list(DIFFERENCES)}")


def _push_claims(d: str, table: str) -> list[Claim]:
    """Deviation or overshoot, settling time and falls of the 150 N push along ``d``."""
    name = d.replace("-", "−")
    axis = d[1]
    exp = f"{name} push, 150 N × 0.2 s"
    w = (("direction", d),)
    settle = dict(table=table, column="settling_time_s", where=w, test="settling", responses_only=True,
                  band_dependent=True, differs=("training_pushes",))
    falls = Claim("", exp, "falls after the push (k of n)", table, "failed_after_push", where=w, expected="none",
                  test="falls", paper_rl="recovers", paper_mpc="recovers", differs=("training_pushes",))
    if d == "+x":
        return [
            Claim("2a", exp, "x deviation from the pre-push trend (m)", table, "position_deviation_m", where=w,
                  responses_only=True, paper_rl="0.4", paper_mpc="0.65", paper_says="RL deviates less than MPC",
                  paper_diff=0.4 - 0.65,
                  differs=("training_pushes",)),
            Claim("2b", exp, "vx settling time (s)", expected="<", paper_rl="~0.25 s sooner than MPC", paper_diff=-0.25,
                  paper_says="RL settles about 0.25 s sooner than MPC", **settle),
            _replace(falls, id="2c", paper_says="both controllers return to 0.5 m/s"),
        ]
    if d == "-x":
        return [
            Claim("3a", exp, "x deviation from the pre-push trend (m)", table, "position_deviation_m", where=w,
                  expected=">", responses_only=True, paper_rl="slightly larger than MPC",
                  paper_says="RL deviates slightly more than MPC", differs=("training_pushes",)),
            Claim("3b", exp, "vx settling time (s)", expected=">", paper_rl="0.3 s longer than MPC", paper_diff=0.3,
                  paper_says="RL takes about 0.3 s longer than MPC to recover", **settle),
            _replace(falls, id="3c",
                     paper_rl="recovers (an 'almost failed state', its base 'barely touching the ground')",
                     paper_says="both controllers recover"),
        ]
    ids = {"-y": ("4a", "4b", "4c"), "+y": ("4d", "4e", "4f")}[d]
    similar = "" if d == "-y" else " (as for −y: 'similar behavior')"
    over = dict(table=table, column="velocity_overshoot_mps", where=w, responses_only=True,
                differs=("training_pushes",))
    return [
        Claim(ids[0], exp, f"v{axis} settling time (s)", expected="<", paper_rl="0.33 s shorter than MPC",
              paper_diff=-0.33 if d == "-y" else None,
              paper_says=f"RL recovers about 0.33 s sooner than MPC{similar}", **settle),
        Claim(f"{ids[1]}-i", exp, f"peak v{axis} deviation (m/s)", expected=">", paper_mpc="smaller deviation",
              paper_says=f"reading 'smaller deviation': MPC's v{axis} deviates less than RL's{similar}", **over),
        Claim(f"{ids[1]}-ii", exp, f"peak v{axis} deviation (m/s)", expected="<", paper_mpc="larger overshoot",
              paper_says=f"reading 'larger overshoot' (the +x paragraph's word for the deviation): MPC's v{axis} "
                         f"deviates more than RL's{similar}", **over),
        _replace(falls, id=ids[2], paper_says="both controllers recover"),
    ]



def _replace(claim: Claim, **changes) -> Claim:
    return dataclasses.replace(claim, **changes)


def _claims() -> tuple[Claim, ...]:
    mp = PAPER["max_push_n"]
    rl_slip = (("controller", "RL"), ("scene", "slippery"))
    rl_flat = (("controller", "RL"), ("scene", "flat"))
    rl_uneven = (("controller", "RL"), ("scene", "uneven"))
    rows = [Claim("1", "standardized task: +x at 0.5 m/s, flat", "vy variance (m²/s²)", "standardized_task",
                  "vy_variance", test="mann_whitney", paper_rl="0.0012", paper_mpc="0.056", paper_diff=0.0012 - 0.056,
                  paper_says="RL's lateral velocity varies less than MPC's", differs=("control_rate", "trot_clock"))]
    rows += _push_claims("+x", "push_x") + _push_claims("-x", "push_x")
    rows += _push_claims("-y", "push_y") + _push_claims("+y", "push_y")
    for letter, d in zip("abcd", ("+x", "-x", "+y", "-y")):
        bigger = mp["RL"][d] > mp["MPC"][d]
        rows.append(Claim(f"5{letter}", f"largest push along {d.replace('-', '−')}, 0.2 s",
                          "force at 50 % survival (N)", "max_push_curve", "survived", where=(("direction", d),),
                          expected=">" if bigger else "<", test="curve", paper_rl=f"{mp['RL'][d]:.0f}",
                          paper_mpc=f"{mp['MPC'][d]:.0f}", paper_diff=mp["RL"][d] - mp["MPC"][d],
                          paper_says=f"{'RL' if bigger else 'MPC'} withstands a larger push than "
                                     f"{'MPC' if bigger else 'RL'}",
                          differs=("torque_limits", "training_pushes")))
    rows += [
        Claim("6", "50 s walk, flat", "cost of transport, paper's formula (m = 12.0 kg, positive power)",
              "cost_of_transport", "cot_paper", paper_rl="1.768", paper_mpc="2.993", paper_diff=1.768 - 2.993,
              paper_says="RL spends less energy per distance than MPC",
              differs=("control_rate", "torque_limits", "mass")),
        Claim("7a", "slippery floor (RL trained on the standard floor)", "distance travelled (m)", "terrain",
              "distance_m", lhs=rl_slip, rhs=rl_flat, paper_rl="shorter than on flat", paper_mpc="not tested",
              paper_says="RL travels less far on the slippery floor than on the flat one",
              differs=("training_pushes",)),
        Claim("7b", "slippery floor", "mean vx after the start-up (m/s)", "terrain", "mean_vx_mps", lhs=rl_slip,
              rhs=PAPER["command_vx_mps"], test="one_sample", paper_rl="does not reach 0.5 m/s",
              paper_mpc="not tested", paper_says="RL walks slower than the 0.5 m/s command on the slippery floor"),
        Claim("8a", "uneven terrain", "distance travelled (m)", "terrain", "distance_m", lhs=rl_uneven, rhs=rl_slip,
              paper_rl="even shorter than on slippery", paper_mpc="not tested",
              paper_says="RL travels less far on uneven ground than on the slippery floor"),
        Claim("8b", "uneven terrain", "vy variance (m²/s²)", "terrain", "vy_variance", lhs=rl_uneven, rhs=rl_flat,
              expected=">", test="mann_whitney", paper_rl="x/y fluctuation (more than on flat)",
              paper_mpc="not tested", paper_says="RL's lateral velocity varies more on uneven ground than on flat"),
        Claim("9", "failure (trunk touches the ground) and recovery", "falls after which it walks again (k of n)",
              "failure_recovery", "resumed_walking", where=(("fell", True),), test="proportion",
              paper_rl="does not recover", paper_mpc="recovers, resumes walking",
              paper_says="after a fall, MPC stands up and walks on more often than RL",
              differs=("torque_limits", "trot_clock")),
        Claim("10a", "joint usage, standardized walk", "knee share of RMS torque (1/3 = balanced)", "joint_usage",
              "knee_torque_share", where=(("condition", "walk"),), expected=">", ranking="torque",
              paper_rl="knee-dominant",
              paper_mpc="balanced", paper_says="the knee carries a larger share of RL's torque than of MPC's",
              differs=("torque_limits",)),
        Claim("10b", "joint usage, standardized walk", "knee minus hip-flexion motion, std of the angle (rad)",
              "joint_usage", "motion_std_knee_rad", where=(("condition", "walk"),), minus="motion_std_hip_rad",
              lhs=(("condition", "walk"), ("controller", "RL")), rhs=0.0, expected=">", test="paired",
              ranking="motion",
              paper_rl="knee moves most", paper_mpc="balanced",
              paper_says="RL's knee moves with a larger amplitude than its hip flexion"),
        Claim("10c", "joint usage, standardized walk", "knee share of joint motion (1/3 = balanced)", "joint_usage",
              "knee_motion_share", where=(("condition", "walk"),), expected=">", ranking="motion",
              paper_rl="knee-dominant",
              paper_mpc="balanced", paper_says="the knee makes a larger share of RL's joint motion than of MPC's"),
    ]
    return tuple(rows)


CLAIMS = _claims()
