"""Configuration of the kinematic controller (owner: control)."""

from __future__ import annotations

from dataclasses import dataclass

from ..configbase import param, validate


@dataclass
class ControlConfig:
    solver: str = param("qp", choices=("dls", "qp"), doc="kinematic solver behind the motion primitives")
    qp_backend: str = param("osqp", choices=("osqp", "daqp", "proxqp"), doc="QP solver used by the qp controller")
    damping: float = param(
        1e-6, lo=0.0, hi=10.0, unit="cost^2",
        doc="constant damping added to the IK Hessian (the small constant of Levenberg-Marquardt)",
    )
    lm_damping: float = param(
        1.0, lo=0.0, hi=100.0,
        doc="Levenberg-Marquardt damping: mu = lm_damping * |cost * gain * error|^2 + damping",
    )
    dt: float = param(0.01, lo=1e-4, hi=0.1, unit="s", doc="control step of solve_to")
    task_gain: float = param(1.0, lo=0.0, lo_open=True, hi=1.0, doc="fraction of the task error corrected per step")
    position_cost: float = param(1.0, lo=0.0, lo_open=True, unit="1/m", doc="cost of the hand position task")
    orientation_cost: float = param(0.5, lo=0.0, lo_open=True, unit="1/rad", doc="cost of the hand orientation task")
    gaze_cost: float = param(1.0, lo=0.0, lo_open=True, unit="1/rad", doc="cost of the gaze task")
    horizon_cost: float = param(
        0.0, lo=0.0, hi=10.0,
        doc="cost of the horizon task (QP): each eye's image horizontal kept level, the roll the gaze "
            "task leaves free (0: off, as for the caretaker, whose eyes render nothing; the child's arm "
            "sets imitation.horizon_cost; docs/control.md)",
    )
    posture_cost: float = param(
        1e-3, lo=0.0, hi=1.0, unit="1/rad", doc="cost of the posture regulariser (pulls towards mid-range)"
    )
    limit_gain: float = param(
        0.5, lo=0.0, lo_open=True, hi=1.0, doc="fraction of the distance to a position limit allowed per step"
    )
    max_joint_speed: float = param(
        3.0, lo=0.0, lo_open=True, hi=100.0, unit="rad/s",
        doc="cap on every joint's velocity limit (and the limit of joints whose URDF gives none)",
    )
    outside_limits: str = param(
        "recover", choices=("recover", "refuse"),
        doc="a start outside the joint limits: bring it back at bounded speed, or raise ControlError",
    )
    limit_tolerance: float = param(
        1e-6, lo=0.0, hi=0.1, unit="rad", doc="how far outside its limits a joint counts as inside"
    )
    active_set_iterations: int = param(
        4, lo=0, hi=100,
        doc="iterations of the exact warm-started active-set solve tried before the QP backend "
        "(0: every step through the backend)",
    )
    osqp_eps: float = param(1e-8, lo=1e-12, hi=1e-2, doc="OSQP absolute and relative tolerance")
    osqp_max_iter: int = param(1000, lo=10, hi=100000, doc="OSQP iteration limit per step")
    position_tolerance: float = param(1e-3, lo=0.0, lo_open=True, unit="m", doc="hand position counted as reached")
    rotation_tolerance: float = param(1e-2, lo=0.0, lo_open=True, unit="rad", doc="hand rotation counted as reached")
    gaze_tolerance: float = param(1e-2, lo=0.0, lo_open=True, unit="rad", doc="gaze counted as on the point")
    global_ik: bool = param(
        True, doc="solve_to first plans: simulates the reach and, if it would miss, picks another branch (global_ik.py)"
    )
    reference_cost: float = param(
        1.0, lo=0.0, lo_open=True, hi=10.0, unit="1/rad",
        doc="cost of the posture reference a planned reach heads for (replaces posture_cost then)",
    )
    branch_iterations: int = param(100, lo=1, hi=10000, doc="descent iterations per seed of the branch search")
    branch_trust_step: float = param(
        0.5, lo=0.0, lo_open=True, hi=10.0, unit="rad", doc="largest joint step of one iteration of a branch search descent"
    )
    branch_random_seeds: int = param(
        256, lo=0, hi=100000, doc="seeded random start configurations of the branch search"
    )
    branch_enough: int = param(
        6, lo=1, hi=1000, doc="the branch search stops once it has found this many distinct solutions"
    )
    branch_distinct: float = param(
        0.05, lo=0.0, hi=10.0, unit="rad", doc="branch search solutions closer than this in every joint count as one"
    )
    branch_budget: int = param(
        20000, lo=1, hi=10_000_000,
        doc="descent iterations of one branch search over all its seeds (bounds the time a plan can take)",
    )
    branch_candidates: int = param(3, lo=1, hi=100, doc="solutions of the branch search a plan simulates at most")
    branch_seed: int = param(0, lo=0, hi=2**31 - 1, doc="seed of the branch search's random starts")
    max_steps: int = param(200, lo=1, hi=1000000, doc="steps before solve_to reports a time-out")
    stall_steps: int = param(30, lo=2, hi=10000, doc="window over which solve_to looks for progress")
    stall_progress: float = param(
        1e-3, lo=0.0, hi=1.0, doc="relative error decrease over the window below which progress has stopped"
    )
    stall_speed: float = param(
        1e-2, lo=0.0, lo_open=True, unit="rad/s", doc="mean joint speed below which the arm has stopped"
    )

    def __post_init__(self) -> None:
        validate(self)  # built in code as from TOML: every field range-checked (ConfigError)
