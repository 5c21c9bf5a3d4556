"""Differential inverse kinematics as a QP at every control step, on Pinocchio.

Each step solves, over the step ``Delta_q`` [rad] of the controlled joints::

    minimise   sum_tasks |cost_i (J_i Delta_q - gain e_i)|^2 + posture + mu |Delta_q|^2
    subject to lb <= Delta_q <= ub          (joint position and velocity limits, limits.py)

with tasks for the hand position, the hand orientation and the gaze of one or more eyes
(tasks.py) and Levenberg-Marquardt damping ``mu = lm_damping * sum |cost_i gain e_i|^2 + damping``
(Sugihara 2011, as pink's ``lm_damping``): far from a target the step shrinks, so an unreachable
target settles at the closest reachable point instead of oscillating. The default QP solver is a
persistent OSQP workspace (set up once, updated and warm-started per step); "daqp" and "proxqp"
run through qpsolvers. The step returned is clipped into the box, so no limit is ever exceeded.
"""

from __future__ import annotations

import math
from typing import Sequence

import numpy as np
import pinocchio as pin

from ..errors import ControlError
from .base import KinematicSolver, StepResult, Targets
from .config import ControlConfig
from .convergence import ConvergenceMonitor, Outcome
from .limits import outside, step_box_into
from .osqp_workspace import OSQPWorkspace
from .qpsolvers_backend import QpsolversBackend
from .robot_model import RobotModel
from .tasks import gaze_task, orientation_task, position_task, posture_task, rotation_angle

_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
_NAN = float("nan")
_CLIP_TOLERANCE = 1e-3  # [rad] a QP step further than this outside its box is a solver failure


class QPController(KinematicSolver):
    """QP differential IK for one hand frame and/or eye frames of ``robot``.

    controlled_joints: names of the 1-DOF joints (revolute or prismatic) the QP may move; the
    others keep their value. hand_frame: frame driven by ``Targets.hand_position`` and
    ``hand_rotation``. eye_frames: camera frames whose optical axis (+X of the frame) is turned
    towards ``Targets.gaze_point``. All targets are in the robot's base (world) frame.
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
        names = tuple(controlled_joints)
        if not names:
            raise ControlError("the controller needs at least one joint to control")
        if len(set(names)) != len(names):
            raise ControlError(f"controlled joints are listed twice: {sorted(names)}")
        idx_q, idx_v = [], []
        for name in names:
            if not model.existJointName(name):
                raise ControlError(
                    f"{robot.urdf_path.name} has no joint {name!r}; joints: {', '.join(robot.joint_names)}"
                )
            j = model.joints[model.getJointId(name)]
            if j.nq != 1 or j.nv != 1:
                raise ControlError(
                    f"joint {name!r} has {j.nq} configuration coordinates; the controller drives "
                    "1-DOF revolute or prismatic joints only"
                )
            idx_q.append(j.idx_q)
            idx_v.append(j.idx_v)
        self.controlled_joints = names
        self.n = n = len(names)
        self._iq = np.array(idx_q)
        self._iv = np.array(idx_v)
        # slices instead of index arrays when the joints are consecutive (the usual chain)
        self._sq = _as_slice(self._iq)
        self._sv = _as_slice(self._iv)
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

        if cfg.qp_backend == "osqp":
            self.backend = OSQPWorkspace(n, eps=cfg.osqp_eps, max_iter=cfg.osqp_max_iter, polish=cfg.osqp_polish)
        else:
            self.backend = QpsolversBackend(cfg.qp_backend, n)
        self._q_lim = np.array([self.q_min, self.q_max])  # (2, n) [rad]
        self._box = np.empty((2, n))  # [rad] rows lb, ub of the step
        self._shape_q = (model.nq,)
        self._refuse = cfg.outside_limits == "refuse"
        self._H = np.empty((n, n))
        self._H_diag = self._H.reshape(-1)[:: n + 1]  # a view of H's diagonal
        self._checked: tuple = (None, None, None, None)  # the Targets last validated
        self._w2_position = cfg.position_cost**2
        self._w2_orientation = cfg.orientation_cost**2
        self._w2_gaze = cfg.gaze_cost**2
        self._w2_posture = cfg.posture_cost**2
        self._dt = float("nan")
        self._step_max = np.empty(n)  # [rad] v_max * dt
        self._cache_key = b""
        self._cache: dict[int, tuple[np.ndarray, np.ndarray, np.ndarray]] = {}

    # -- kinematics ------------------------------------------------------------------------
    def _kinematics(self, q: np.ndarray) -> dict[int, tuple[np.ndarray, np.ndarray, np.ndarray]]:
        """Position [m], rotation and 6 x n Jacobian (LOCAL_WORLD_ALIGNED) of each frame at q."""
        key = q.tobytes()
        if key == self._cache_key:
            return self._cache
        m, d, sv = self._model, self._data, self._sv
        out = {}
        for fid in self._frames:
            J = pin.computeFrameJacobian(m, d, q, fid, _LWA)  # also updates d.oMf[fid]
            T = d.oMf[fid].homogeneous  # a copy
            out[fid] = (T[:3, 3], T[:3, :3], np.ascontiguousarray(J[:, sv]))
        self._cache_key, self._cache = key, out
        return out

    def errors(self, q: np.ndarray, targets: Targets) -> tuple[float, float, float]:
        """Position [m], rotation [rad] and gaze [rad] errors at ``q`` (nan: task not active)."""
        return self._errors(self._check_q(q), targets)

    def _errors(self, q: np.ndarray, targets: Targets) -> tuple[float, float, float]:
        kin = self._kinematics(q)
        pe = re = ge = _NAN
        if self._hand_id is not None:
            p, R, _ = kin[self._hand_id]
            if targets.hand_position is not None:
                e = targets.hand_position - p
                pe = math.sqrt(e @ e)
            if targets.hand_rotation is not None:
                re = rotation_angle(R, targets.hand_rotation)
        if targets.gaze_point is not None:
            ge = max(gaze_task(*kin[e], targets.gaze_point)[2] for e in self._eye_ids)
        return pe, re, ge

    # -- one step ----------------------------------------------------------------------------
    def _check_q(self, q: np.ndarray) -> np.ndarray:
        q = np.asarray(q, dtype=float)
        if q.shape != self._shape_q or not math.isfinite(q @ q):
            raise ControlError(
                f"configuration must be {self._model.nq} finite numbers, got {q.shape} {q!r}"
            )
        return q

    def _check_targets(self, targets: Targets) -> None:
        hp, hr, gp = targets.hand_position, targets.hand_rotation, targets.gaze_point
        if self._hand_id is None and (hp is not None or hr is not None):
            raise ControlError("a hand target was given but this controller has no hand frame")
        if not self._eye_ids and gp is not None:
            raise ControlError("a gaze point was given but this controller has no eye frame")
        for name, value, shape in (("hand_position", hp, (3,)), ("hand_rotation", hr, (3, 3)), ("gaze_point", gp, (3,))):
            if value is not None and (np.shape(value) != shape or not np.all(np.isfinite(value))):
                raise ControlError(f"target {name} must be finite numbers of shape {shape}, got {value!r}")

    def _refuse_outside(self, qc: np.ndarray) -> None:
        bad = outside(qc, self.q_min, self.q_max, self.cfg.limit_tolerance)
        if len(bad):
            lines = ", ".join(
                f"{self.controlled_joints[i]} = {qc[i]:.4f} not in [{self.q_min[i]:.4f}, {self.q_max[i]:.4f}]"
                for i in bad
            )
            raise ControlError(
                f"start configuration outside the joint limits: {lines} [rad] "
                "(control.outside_limits = 'recover' brings it back at bounded speed)"
            )

    def step(self, q: np.ndarray, targets: Targets, dt: float) -> StepResult:
        """One step of ``dt`` [s] from ``q`` (nq,) towards ``targets``; see the module docstring."""
        cfg = self.cfg
        q = self._check_q(q)
        hp, hr, gp = targets.hand_position, targets.hand_rotation, targets.gaze_point
        checked = self._checked
        if not (targets is checked[0] and hp is checked[1] and hr is checked[2] and gp is checked[3]):
            self._check_targets(targets)
            self._checked = (targets, hp, hr, gp)  # held, so their ids cannot be reused
        if dt != self._dt:
            if not (dt > 0.0 and math.isfinite(dt)):
                raise ControlError(f"control step dt = {dt!r} s must be a positive number")
            self._dt = dt
            np.multiply(self.v_max, dt, out=self._step_max)
        qc = q[self._sq]
        if self._refuse:
            self._refuse_outside(qc)
        box = self._box
        step_box_into(qc, self._q_lim, self._step_max, cfg.limit_gain, box)

        # objective 1/2 dq^T H dq + c^T dq: tasks (cost-weighted), posture, LM damping
        H, gain, lm = self._H, cfg.task_gain, cfg.lm_damping
        c = posture_task(qc, self.q_posture)
        c *= -self._w2_posture * gain
        mu = cfg.damping
        first = True
        kin = self._kinematics(q)
        if self._hand_id is not None:
            p, R, J6 = kin[self._hand_id]
            if hp is not None:
                mu += _add_task(H, c, first, self._w2_position, gain, lm, *position_task(p, J6, hp))
                first = False
            if hr is not None:
                mu += _add_task(H, c, first, self._w2_orientation, gain, lm, *orientation_task(R, J6, hr))
                first = False
        if gp is not None:
            for fid in self._eye_ids:
                e, J, _ = gaze_task(*kin[fid], gp)
                mu += _add_task(H, c, first, self._w2_gaze, gain, lm, e, J)
                first = False
        if first:
            H.fill(0.0)
        self._H_diag += self._w2_posture + mu

        lb, ub = box
        x = self.backend.solve(H, c, lb, ub)
        dq = np.maximum(x, lb)
        np.minimum(dq, ub, out=dq)
        x -= dq
        excess = np.maximum.reduce(np.abs(x, out=x))  # [rad] how far the solver left the box
        if excess > _CLIP_TOLERANCE:
            raise ControlError(
                f"QP solver {cfg.qp_backend!r} returned a step {excess:.2e} rad outside the joint "
                f"limits ({self.backend.status})"
            )
        q_next = q.copy()
        q_next[self._sq] += dq
        pe, re, ge = self._errors(q_next, targets)
        dq /= dt
        return StepResult(
            q=q_next, dq=dq, position_error=pe, rotation_error=re, gaze_error=ge,
            info={"mu": mu, "clipped": float(excess), "qp_status": self.backend.status},
        )

    # -- a whole motion ------------------------------------------------------------------------
    def solve_to(
        self,
        targets: Targets,
        q0: np.ndarray,
        dt: float | None = None,
        max_steps: int | None = None,
        monitor: ConvergenceMonitor | None = None,
    ) -> Outcome:
        """Step from ``q0`` until done, unreachable or timed out (tolerances from the config)."""
        dt = self.cfg.dt if dt is None else dt
        mon = monitor if monitor is not None else ConvergenceMonitor.from_config(self.cfg, max_steps)
        q = np.asarray(q0, dtype=float)
        while True:
            r = self.step(q, targets, dt)
            q = r.q
            out = mon.update(r)
            if out is not None:
                return out


def _as_slice(idx: np.ndarray) -> slice | np.ndarray:
    """``idx`` as a slice when it is a run of consecutive integers (views instead of copies)."""
    if len(idx) and np.array_equal(idx, np.arange(idx[0], idx[0] + len(idx))):
        return slice(int(idx[0]), int(idx[0]) + len(idx))
    return idx


def _add_task(H, c, first, w2, gain, lm_damping, e, J) -> float:
    """Add the task w2 |J dq - gain e|^2 to H and c in place (``first``: overwrite H).

    Returns the task's Levenberg-Marquardt damping ``lm_damping * w2 |gain e|^2``.
    """
    if first:
        np.dot(J.T, J, out=H)
        H *= w2
    else:
        H += w2 * (J.T @ J)
    c -= (w2 * gain) * (e @ J)
    return lm_damping * w2 * gain * gain * float(e @ e)
