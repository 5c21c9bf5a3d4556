"""The one interface between motion primitives and a kinematic solver.

A solver turns motor targets (the paper's output: coordinates of objects, section 5) into joint
positions, one differential step at a time. The damped-least-squares solver (``dls.py``) and the
QP controller (``qp.py``) both implement it, so the demonstrations and the child's imitation do
not care which runs.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass, field

import numpy as np


@dataclass
class Targets:
    """What one step aims at; ``None`` leaves that task out. All in the robot's base frame.

    hand_position: (3,) [m] target of the controlled hand frame's origin.
    hand_rotation: (3, 3) target orientation of the hand frame (shaping the hand).
    gaze_point: (3,) [m] point the eye frame's optical axis should pass through.
    hand_axis: (3,) direction the hand frame's +X axis (out of the palm) should point along, the
    turn about it left free (a 2-D orientation task: "palm facing down" is (0, 0, -1)); not
    together with hand_rotation.
    """

    hand_position: np.ndarray | None = None
    hand_rotation: np.ndarray | None = None
    gaze_point: np.ndarray | None = None
    hand_axis: np.ndarray | None = None


@dataclass
class StepResult:
    """Outcome of one step: the next configuration and the remaining task errors."""

    q: np.ndarray  # (nq,) [rad] next configuration, inside the joint limits
    dq: np.ndarray  # (nv,) [rad] / [s] joint velocity applied over the step
    position_error: float = float("nan")  # [m] |hand - target| after the step
    rotation_error: float = float("nan")  # [rad] angle between hand and target rotations
    gaze_error: float = float("nan")  # [rad] angle between optical axis and the gaze point
    info: dict = field(default_factory=dict)


class KinematicSolver(ABC):
    """Differential IK on one robot for one hand frame and/or one eye frame.

    ``controlled_joints`` names the joints this solver may move; all others keep their value.
    """

    @abstractmethod
    def step(self, q: np.ndarray, targets: Targets, dt: float) -> StepResult:
        """One control step of duration ``dt`` [s] from configuration ``q`` towards ``targets``."""
