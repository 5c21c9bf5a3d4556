"""Damped least squares (Levenberg-Marquardt) differential IK on Pinocchio.

Each step minimises, over the step ``Delta_q`` [rad] of the controlled joints, the same weighted
task objective as the QP controller (``qp.py``, tasks from ``tasks.py``)::

    sum_tasks |cost_i (J_i Delta_q - gain e_i)|^2 + posture_cost^2 |Delta_q - gain (q_mid - q)|^2
        + mu |Delta_q|^2,        mu = lm_damping * sum |cost_i gain e_i|^2 + damping

but in closed form, (sum J^T J + (w + mu) I) Delta_q = ..., and then clips ``Delta_q`` into the
box of joint position and velocity limits (``limits.py``) instead of constraining it. With the
Levenberg-Marquardt term the step shrinks far from the target, so an unreachable target settles
at the closest reachable point. Cheaper than a QP (one n x n solve, n <= 16 here).
"""

from __future__ import annotations

import math
from typing import Sequence

import numpy as np
import pinocchio as pin

from ..errors import ControlError
from .base import KinematicSolver, StepResult, Targets
from .config import ControlConfig
from .limits import step_box
from .robot_model import RobotModel
from .tasks import axis_task, gaze_task, orientation_task, position_task, rotation_angle, rotation_problem

_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


def _gaze(o: np.ndarray, R: np.ndarray, J6: np.ndarray, g: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The gaze task's error and Jacobian (``tasks.gaze_task``, optical axis +X of ``R``)."""
    e, J, _ = gaze_task(o, R, J6, g)
    return e, J


class DLSSolver(KinematicSolver):
    """DLS differential IK for one hand frame and/or eye frames of ``robot``.

    Same constructor as :class:`seriate.control.qp.QPController`: ``controlled_joints`` (the
    1-DOF joints this solver moves), ``hand_frame`` (driven by ``Targets.hand_position`` and
    ``hand_rotation``), ``eye_frames`` (optical axis +X turned to ``Targets.gaze_point``). All
    targets in the robot's base frame.
    """

    def __init__(
        self,
        robot: RobotModel,
        controlled_joints: Sequence[str],
        hand_frame: str | None = None,
        eye_frames: str | Sequence[str] = (),
        config: ControlConfig | None = None,
    ):
        self.robot = robot
        self.cfg = cfg = config if config is not None else ControlConfig()
        model = robot.model
        self._model, self._data = model, model.createData()
        names, iq, iv = robot.joint_indices(controlled_joints)
        self.controlled_joints = names
        self.n = len(names)
        self._iq, self._iv = iq, iv
        self.q_min = np.array(model.lowerPositionLimit)[self._iq]  # [rad]
        self.q_max = np.array(model.upperPositionLimit)[self._iq]  # [rad]
        v = np.array(model.velocityLimit)[self._iv]
        v = np.where(np.isfinite(v) & (v > 0.0), v, cfg.max_joint_speed)
        self.v_max = np.minimum(v, cfg.max_joint_speed)  # [rad] / [s]
        finite = np.isfinite(self.q_min) & np.isfinite(self.q_max)
        self.q_posture = np.where(finite, 0.5 * (np.nan_to_num(self.q_min) + np.nan_to_num(self.q_max)), 0.0)
        self.hand_frame = hand_frame
        self._hand_id = robot.frame_id(hand_frame) if hand_frame is not None else None
        eyes = (eye_frames,) if isinstance(eye_frames, str) else tuple(eye_frames)
        self.eye_frames = eyes
        self._eye_ids = tuple(robot.frame_id(e) for e in eyes)
        self._frames = ((self._hand_id,) if self._hand_id is not None else ()) + self._eye_ids
        self._lb, self._ub = np.empty(self.n), np.empty(self.n)

    def _kinematics(self, q: np.ndarray) -> dict[int, tuple[np.ndarray, np.ndarray, np.ndarray]]:
        """Position [m], rotation and 6 x n Jacobian (LOCAL_WORLD_ALIGNED) of the task frames.

        One pass of ``computeJointJacobians`` serves every frame (hand and eyes)."""
        m, d = self._model, self._data
        pin.computeJointJacobians(m, d, q)
        out = {}
        for fid in self._frames:
            M = pin.updateFramePlacement(m, d, fid)
            J = pin.getFrameJacobian(m, d, fid, _LWA)
            out[fid] = (M.translation.copy(), M.rotation.copy(), J[:, self._iv])
        return out

    def _check(self, q: np.ndarray, targets: Targets, dt: float) -> np.ndarray:
        q = np.asarray(q, dtype=float)
        if q.shape != (self._model.nq,) or not np.all(np.isfinite(q)):
            raise ControlError(f"configuration must be {self._model.nq} finite numbers, got shape {q.shape}")
        if not (dt > 0.0 and np.isfinite(dt)):
            raise ControlError(f"control step dt = {dt!r} s must be a positive number")
        if self._hand_id is None and (targets.hand_position is not None or targets.hand_rotation is not None
                                      or targets.hand_axis is not None):
            raise ControlError("a hand target was given but this solver has no hand frame")
        if not self._eye_ids and targets.gaze_point is not None:
            raise ControlError("a gaze point was given but this solver has no eye frame")
        for name, value, shape in (
            ("hand_position", targets.hand_position, (3,)),
            ("hand_rotation", targets.hand_rotation, (3, 3)),
            ("gaze_point", targets.gaze_point, (3,)),
        ):
            if value is not None and (np.shape(value) != shape or not np.all(np.isfinite(value))):
                raise ControlError(f"target {name} must be finite with shape {shape}, got {np.shape(value)}")
        ha = targets.hand_axis
        if ha is not None:
            if targets.hand_rotation is not None:
                raise ControlError("give hand_rotation or hand_axis, not both")
            if np.shape(ha) != (3,) or not np.all(np.isfinite(ha)) or abs(float(np.linalg.norm(ha)) - 1.0) > 1e-6:
                raise ControlError(f"target hand_axis must be a unit vector of 3 finite numbers, got {ha!r}")
        if targets.hand_rotation is not None and (why := rotation_problem(targets.hand_rotation)) is not None:
            raise ControlError(f"target hand_rotation is not a rotation matrix: {why}")
        return q

    def _tasks(self, q: np.ndarray, targets: Targets) -> list[tuple[float, np.ndarray, np.ndarray]]:
        cfg, tasks = self.cfg, []
        kin = self._kinematics(q)
        if self._hand_id is not None:
            p, R, J6 = kin[self._hand_id]
            if targets.hand_position is not None:
                tasks.append((cfg.position_cost, *position_task(p, J6, targets.hand_position)))
            if targets.hand_rotation is not None:
                tasks.append((cfg.orientation_cost, *orientation_task(R, J6, targets.hand_rotation)))
            if targets.hand_axis is not None:  # the palm's axis only, its turn about it free
                tasks.append((cfg.orientation_cost, *axis_task(R, J6, targets.hand_axis)[:2]))
        if targets.gaze_point is not None:
            for fid in self._eye_ids:
                tasks.append((cfg.gaze_cost, *_gaze(*kin[fid], targets.gaze_point)))
        return tasks

    def errors(self, q: np.ndarray, targets: Targets) -> tuple[float, float, float]:
        """Position [m], rotation [rad] and gaze [rad] errors at ``q`` (nan: task not active)."""
        m, d = self._model, self._data
        pin.forwardKinematics(m, d, np.asarray(q, dtype=float))
        pe = re = ge = float("nan")
        ha = targets.hand_axis
        if self._hand_id is not None and (targets.hand_position is not None or targets.hand_rotation is not None
                                          or ha is not None):
            M = pin.updateFramePlacement(m, d, self._hand_id)
            if targets.hand_position is not None:
                pe = float(np.linalg.norm(targets.hand_position - M.translation))
            if targets.hand_rotation is not None:
                re = rotation_angle(M.rotation, targets.hand_rotation)
            if ha is not None:
                re = math.acos(max(-1.0, min(1.0, float(M.rotation[:, 0] @ ha))))
        if targets.gaze_point is not None:
            ge = 0.0
            for fid in self._eye_ids:
                M = pin.updateFramePlacement(m, d, fid)
                r = targets.gaze_point - M.translation
                L = float(np.linalg.norm(r))
                if L > 1e-9:
                    ge = max(ge, math.acos(max(-1.0, min(1.0, float(M.rotation[:, 0] @ r) / L))))
        return pe, re, ge

    def step(self, q: np.ndarray, targets: Targets, dt: float) -> StepResult:
        """One step of ``dt`` [s] from ``q`` (nq,) towards ``targets``; see the module docstring."""
        cfg = self.cfg
        q = self._check(q, targets, dt)
        qc = q[self._iq]
        gain, mu = cfg.task_gain, cfg.damping
        H = np.zeros((self.n, self.n))
        c = np.zeros(self.n)
        for cost, e, J in self._tasks(q, targets):
            Jw = cost * J
            ew = (cost * gain) * e
            H += Jw.T @ Jw
            c += Jw.T @ ew
            mu += cfg.lm_damping * float(ew @ ew)
        w2 = cfg.posture_cost**2
        c += (w2 * gain) * (self.q_posture - qc)
        H.flat[:: self.n + 1] += w2 + mu
        try:
            dq = np.linalg.solve(H, c)
        except np.linalg.LinAlgError as exc:
            raise ControlError(f"damped least-squares step failed: {exc}") from None
        step_box(qc, self.q_min, self.q_max, self.v_max, dt, cfg.limit_gain, self._lb, self._ub)
        dq = np.clip(dq, self._lb, self._ub)
        q_next = q.copy()
        q_next[self._iq] = qc + dq
        pe, re, ge = self.errors(q_next, targets)
        return StepResult(q=q_next, dq=dq / dt, position_error=pe, rotation_error=re, gaze_error=ge,
                          info={"mu": mu})

    def settle(self, q: np.ndarray, targets: Targets, dt: float, steps: int) -> StepResult:
        """``steps`` steps towards fixed ``targets`` (offline, e.g. an initial posture)."""
        r = StepResult(q=np.asarray(q, dtype=float), dq=np.zeros(self.n))
        for _ in range(steps):
            r = self.step(r.q, targets, dt)
        return r
