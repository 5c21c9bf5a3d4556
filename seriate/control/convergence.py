"""When a sequence of IK steps is done, stuck on an unreachable target, or out of time.

Motion primitives step a solver in their own loop (one step per control tick of the simulation)
and feed each :class:`~seriate.control.base.StepResult` to a :class:`ConvergenceMonitor`, which
answers with a :class:`Status` once the motion has an outcome.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass
from enum import Enum

import numpy as np

from .base import StepResult


class Status(str, Enum):
    DONE = "done"  # every active task within its tolerance
    UNREACHABLE = "unreachable"  # error stopped decreasing and the joints stopped
    TIMED_OUT = "timed_out"  # max_steps without either


@dataclass
class Outcome:
    """How a motion ended; ``remaining`` [m] is the hand's distance to its target (nan: none)."""

    status: Status
    steps: int
    remaining: float
    rotation_error: float  # [rad]
    gaze_error: float  # [rad]
    q: np.ndarray  # (nq,) [rad] last configuration
    # [m] how near the plan's search got the hand to an unreachable target (nan: not searched);
    # ``remaining`` beside it says how far from that closest point the arm stopped
    closest: float = float("nan")

    def __str__(self) -> str:
        s = f"{self.status.value} after {self.steps} steps"
        if not math.isnan(self.remaining):
            s += f", hand {self.remaining * 1000:.2f} mm from its target"
            if self.status is Status.UNREACHABLE and not math.isnan(self.closest):
                s += f" (closest point found {self.closest * 1000:.2f} mm)"
        return s


def _scaled(value: float, tol: float) -> float:
    return 0.0 if math.isnan(value) else value / tol


class ConvergenceMonitor:
    """Watches step results; :meth:`update` returns an :class:`Outcome` once there is one.

    Done: position, rotation and gaze errors within their tolerances (nan = task not active).
    Unreachable: over the last ``stall_steps`` steps the error (each task's error over its
    tolerance, summed) fell by less than the fraction ``stall_progress`` while the mean joint
    speed stayed below ``stall_speed`` [rad/s]. Timed out: ``max_steps`` steps without either.
    """

    def __init__(
        self,
        position_tolerance: float,
        rotation_tolerance: float,
        gaze_tolerance: float,
        max_steps: int,
        stall_steps: int,
        stall_progress: float,
        stall_speed: float,
    ):
        self.tol = (position_tolerance, rotation_tolerance, gaze_tolerance)
        self.max_steps = max_steps
        self.stall_steps = stall_steps
        self.stall_progress = stall_progress
        self.stall_speed = stall_speed
        self.steps = 0
        self._errors: deque[float] = deque(maxlen=stall_steps + 1)
        self._speeds: deque[float] = deque(maxlen=stall_steps)

    @classmethod
    def from_config(cls, cfg, max_steps: int | None = None) -> "ConvergenceMonitor":
        return cls(
            cfg.position_tolerance, cfg.rotation_tolerance, cfg.gaze_tolerance,
            cfg.max_steps if max_steps is None else max_steps,
            cfg.stall_steps, cfg.stall_progress, cfg.stall_speed,
        )

    def update(self, r: StepResult) -> Outcome | None:
        self.steps += 1
        tp, tr, tg = self.tol
        errs = (_scaled(r.position_error, tp), _scaled(r.rotation_error, tr), _scaled(r.gaze_error, tg))
        status = None
        if max(errs) <= 1.0:
            status = Status.DONE
        else:
            self._errors.append(sum(errs))
            self._speeds.append(float(np.sqrt(np.mean(np.square(r.dq)))) if len(r.dq) else 0.0)
            if len(self._errors) > self.stall_steps:
                first, last = self._errors[0], self._errors[-1]
                stalled = first - last <= self.stall_progress * first
                if stalled and sum(self._speeds) / len(self._speeds) < self.stall_speed:
                    status = Status.UNREACHABLE
            if status is None and self.steps >= self.max_steps:
                status = Status.TIMED_OUT
        if status is None:
            return None
        return Outcome(status, self.steps, r.position_error, r.rotation_error, r.gaze_error, r.q)
