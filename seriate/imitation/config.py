"""Configuration of retrieval (paper, 5.4.1 and 7) and of the child's imitation (owner: imitation).

These sections are not (yet) members of ``seriate.config.Config``; ``episode.run_episode`` takes
them as arguments and reads ``cfg.retrieval`` / ``cfg.imitation`` when the top-level
configuration has them.
"""

from __future__ import annotations

from dataclasses import dataclass

from ..configbase import param

MODELS = ("forward", "callback", "mcs")


@dataclass
class RetrievalConfig:
    """Eqs. 16, 17: activity during retrieval and satisfaction of precedence constraints."""

    model: str = param("mcs", choices=MODELS, doc="retrieval model (section 7); mcs completes the task")
    tau: float = param(
        0.9, lo=0.0, hi=1.0, hi_open=True,
        doc="memory decay tau_ii of a CA per retrieval tick (time constant -tick / ln tau: 0.95 s), eq. 16",
    )
    tick: float = param(0.1, lo=0.001, hi=1.0, unit="s", doc="the retrieval network's update step (eq. 16)")
    nest_wait: float = param(
        1.0, lo=0.0, hi=30.0, unit="s",
        doc="after a carry, the time within which its target state must be perceived (else the act failed)",
    )
    theta_p: float = param(0.8, lo=0.0, hi=1.0, doc="precedence satisfaction threshold theta_p, eq. 17")
    theta_w: float = param(
        0.05, lo=0.0, hi=1.0,
        doc="P_i = links with w_ji above theta_w (weights normalised by the strongest link of the structure)",
    )
    I: float = param(1.0, lo=0.0, lo_open=True, hi=1.0,
                     doc="smallest share of the precedence constraints needed to pass the threshold, eq. 17")
    theta_active: float = param(0.05, lo=0.0, hi=1.0, doc="a CA is active above this activity")
    w_floor: float = param(
        0.2, lo=0.0, hi=1.0,
        doc="weight of a link that construction order implies but learning left below theta_w (normalised)",
    )
    goal_noise: float = param(
        0.15, lo=0.0, hi=10.0,
        doc="spread of the retrieval strength of stored target states (call-back model), per unit strength",
    )
    idle_time: float = param(3.0, lo=0.0, hi=600.0, unit="s",
                             doc="time without an achievable goal before the child stops")
    max_attempts: int = param(2, lo=1, hi=10, doc="attempts at one goal before it is given up")
    # -- which cups: the goal's feature constraints and the external constraints of 6.1 and 7
    theta_recall: float = param(
        0.0, lo=0.0, hi=1.0,
        doc="mnemonic capacity: a stored target state whose CA activity at the end of the demonstration "
            "(eq. 14) is below this is silent and cannot be retrieved by the forward and call-back models "
            "(the MCS higher level stores target states)",
    )
    size_concept: float = param(
        1.0, lo=0.0, hi=1.0,
        doc="share of a goal's feature constraints that binds the cups it was learned on (their size, "
            "colour, shape: 6.2 'the size concept'); the rest binds only the number of cups of its target state",
    )
    w_goal: float = param(20.0, lo=0.0, hi=100.0, doc="weight of the goal's feature satisfaction in the choice of cups")
    w_saliency: float = param(1.0, lo=0.0, hi=100.0, doc="weight of the target cup's saliency V^SA (eqs. 4-9)")
    effort_scale: float = param(
        0.1, lo=0.001, hi=10.0, unit="m",
        doc="least effort: the choice loses 1 per this much reach (hand to cup) plus carry (cup to recipient)",
    )
    w_contiguity: float = param(
        1.0, lo=0.0, hi=100.0, doc="contiguity: cost of each nearer free cup the reach or the carry passes",
    )
    corridor: float = param(
        0.05, lo=0.0, hi=0.5, unit="m", doc="a free cup within this of a reach or carry path is passed",
    )
    choice_noise: float = param(0.3, lo=0.0, hi=10.0, doc="spread of the retrieval noise on each choice's score")


@dataclass
class ImitationConfig:
    """How the child acts: motion primitives of its own arm, timing, where its cups are."""

    # the QP controller (issue 12): its reaches used to stall 0.2-0.4 m short because the palm's
    # "level" was a full rotation target whose yaw the QP held; as the 2-D palm-axis task (docs/
    # control.md) 3 cups: QP 20/20 complete vs DLS 9/20 (seeds 300-319), 5 cups 10/12 vs 1/12 (300-311)
    solver: str = param("qp", choices=("dls", "qp"), doc="kinematic solver of the child's arm")
    orientation_cost: float = param(
        3.0, lo=0.0, lo_open=True, unit="1/rad",
        doc="cost of the hand orientation task of the child's arm (keeps a carried cup upright)",
    )
    horizon_cost: float = param(
        0.2, lo=0.0, hi=10.0,
        doc="cost of the horizon task of the child's controller (QP): its eye images, which the model "
            "sees, kept level while it reaches and gazes (0: off; docs/control.md)",
    )
    motor_gain: float = param(
        0.3, lo=0.0, lo_open=True, hi=1.0,
        doc="position gain of the joint servos in the imitation world (the child's arm holds a cup level)",
    )
    gaze_speed: float = param(
        0.25, lo=0.01, hi=10.0, unit="m/s",
        doc="fastest motion of the child's gaze point (its trunk turns for the gaze too: a jump jolts the hand)",
    )
    settle_time: float = param(0.5, lo=0.0, hi=5.0, unit="s", doc="longest wait for the hand to settle before a grasp")
    settle_angle: float = param(
        0.02, lo=0.0, hi=1.0, unit="rad", doc="the hand has settled when its rotation is this close to the commanded"
    )
    move_duration: float = param(1.4, lo=0.1, hi=10.0, unit="s", doc="duration of a reach or carry segment")
    hand_duration: float = param(0.6, lo=0.05, hi=10.0, unit="s", doc="duration of a short segment")
    segment_timeout: float = param(1.0, lo=0.0, hi=20.0, unit="s", doc="extra time a segment may take")
    put_down_distance: float = param(
        0.01, lo=0.0, hi=0.5, unit="m",
        doc="a carry that stops farther than this from above the recipient tries a detour, then puts the cup back"
            " where it was lifted (nudges free a cup lowered nearer than this onto a rim)",
    )
    detour: float = param(
        0.10, lo=0.0, hi=0.5, unit="m",
        doc="a carry that stalls goes on via a point this far in towards the body from halfway to the recipient",
    )
    reach_tolerance: float = param(0.012, lo=0.001, hi=0.2, unit="m", doc="palm this close counts as there")
    place_tolerance: float = param(
        0.003, lo=0.0005, hi=0.05, unit="m", doc="the carried cup this close above its seat before it is lowered"
    )
    grasp_reach: float = param(
        0.03, lo=0.0, hi=0.2, unit="m",
        doc="a grasp closes only if the palm is within the cup's rim radius plus this of its rim centre (physics)",
    )
    approach_height: float = param(0.06, lo=0.0, hi=0.5, unit="m", doc="palm above the rim before descending")
    grasp_height: float = param(0.008, lo=0.0, hi=0.1, unit="m", doc="palm above the perceived rim at grasp")
    carry_clearance: float = param(0.05, lo=0.0, hi=0.5, unit="m", doc="carried cup above every rim")
    release_clearance: float = param(0.004, lo=0.0, hi=0.1, unit="m", doc="carried cup above its seat at release")
    release_settle: float = param(0.3, lo=0.0, hi=5.0, unit="s", doc="time let run after a release")
    workspace_near: float = param(
        0.12, lo=0.0, hi=1.0, unit="m", doc="near edge of the child's cups area, ahead of the table centre (+X)"
    )
    workspace_depth: float = param(0.26, lo=0.05, hi=1.0, unit="m", doc="extent of the child's cups area along X")
    workspace_width: float = param(0.56, lo=0.05, hi=2.0, unit="m", doc="extent of the child's cups area along Y")
    lower_attempts: int = param(3, lo=1, hi=10, doc="tries at lowering a cup that is caught on a rim")
    caught_height: float = param(
        0.012, lo=0.0, hi=0.2, unit="m", doc="a lowered cup stopped this far above its seat is caught on a rim"
    )
    nudge: float = param(0.004, lo=0.0, hi=0.05, unit="m", doc="a caught cup is moved this far away from the touch")
    nudge_lift: float = param(0.006, lo=0.0, hi=0.05, unit="m", doc="and lifted this much before lowering again")
    ready_x: float = param(0.30, lo=-1.0, hi=1.0, unit="m", doc="world X of the hands' ready position")
    ready_side: float = param(0.15, lo=0.0, hi=1.0, unit="m", doc="|Y| of the hands' ready position")
    ready_height: float = param(0.13, lo=0.0, hi=1.0, unit="m", doc="height of the ready position above the table")
    max_time: float = param(180.0, lo=1.0, hi=3600.0, unit="s", doc="longest simulated time of one imitation")
    max_acts: int = param(12, lo=1, hi=100, doc="most combining acts the child attempts in one imitation")
