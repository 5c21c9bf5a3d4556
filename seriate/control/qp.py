"""Differential inverse kinematics as a QP at every control step, on Pinocchio.

Each step solves, over the step ``Delta_q`` [rad] of the controlled joints::

    minimise   sum_tasks |cost_i (J_i Delta_q - gain e_i)|^2 + posture + mu |Delta_q|^2
    subject to lb <= Delta_q <= ub          (joint position and velocity limits, limits.py)

with tasks for the hand position, the hand orientation and the gaze of one or more eyes (each
eye's horizon kept level while it gazes: ``horizon_cost``) (tasks.py) and Levenberg-Marquardt
damping ``mu = lm_damping * sum |cost_i gain e_i|^2 + damping``
(Sugihara 2011, as pink's ``lm_damping``): far from a target the step shrinks, so an unreachable
target settles at the closest reachable point instead of oscillating. Each step's QP is first
solved exactly by a warm-started active set (box_qp.py: the last step's set of joints on a bound,
checked against the KKT conditions); when that does not settle in ``active_set_iterations``, by
the QP solver: a persistent OSQP workspace by default (set up once, updated and warm-started),
or "daqp" / "proxqp" through qpsolvers. The step returned is clipped into the box, so no limit
is ever exceeded.

Before a reach, :meth:`QPController.plan` (no motion) simulates it on a scratch twin; when it
would miss, a global IK search (global_ik.py) picks the configuration to head for, and the
posture task pulls towards it instead of mid-range (``reference_cost``) until the targets change.
"""

from __future__ import annotations

import math
import time
from dataclasses import replace
from typing import Sequence

import numpy as np
import pinocchio as pin
from numpy._core.umath import clip as _clip  # the ufunc behind np.clip, without its ~1 us wrapper

from ..errors import ControlError
from .base import KinematicSolver, StepResult, Targets
from .box_qp import ActiveSetSolver
from .config import ControlConfig
from .convergence import ConvergenceMonitor, Outcome, Status
from .global_ik import BranchPlan, BranchSearch, branch_solutions, reach_sphere
from .limits import outside, step_box_lists
from .osqp_workspace import OSQPWorkspace
from .qpsolvers_backend import QpsolversBackend
from .robot_model import RobotModel
from .tasks import (axis_task, gaze_angle, gaze_task, horizon_task, orientation_task, rotation_angle,
                    rotation_problem)

_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
_NAN = float("nan")
_F8 = np.dtype(float)
_KAPPA_MAX = 1e8  # cap on the adaptive LM factor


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
        names, idx_q, idx_v, coords = robot.coordinates(controlled_joints)
        self.controlled_joints = names
        self._coords = coords  # q <-> one coordinate per joint (the angle of a continuous joint)
        self._joint_ids = [int(model.getJointId(j)) for j in names]
        self._cont = coords.any
        self.n = n = len(names)
        self._iq = idx_q
        self._iv = idx_v
        # slices instead of index arrays when the joints are consecutive (the usual chain)
        self._sq = _as_slice(self._iq)
        self._sv = _as_slice(self._iv)
        # [rad] a continuous joint has no position limit (its q bounds are those of cos and sin)
        self.q_min = np.where(coords.continuous, -np.inf, np.array(model.lowerPositionLimit)[self._iq])
        self.q_max = np.where(coords.continuous, np.inf, np.array(model.upperPositionLimit)[self._iq])
        v = np.array(model.velocityLimit)[self._iv]
        v = np.where(np.isfinite(v) & (v > 0.0), v, cfg.max_joint_speed)
        self.v_max = np.minimum(v, cfg.max_joint_speed)  # [rad] / [s]
        finite = np.isfinite(self.q_min) & np.isfinite(self.q_max)
        self.q_posture = np.where(finite, 0.5 * (np.nan_to_num(self.q_min) + np.nan_to_num(self.q_max)), 0.0)
        # the step's per-joint arithmetic (box, posture, clip, integration) runs on Python floats:
        # for the few joints of an arm that is cheaper than a numpy call per vector operation
        self._q_min_l, self._q_max_l = self.q_min.tolist(), self.q_max.tolist()
        self._iq_l = self._iq.tolist()

        self.hand_frame = hand_frame
        self._hand_id = robot.frame_id(hand_frame) if hand_frame is not None else None
        eyes = (eye_frames,) if isinstance(eye_frames, str) else tuple(eye_frames)
        self.eye_frames = eyes
        self._eye_ids = tuple(robot.frame_id(e) for e in eyes)
        self._frames = ((self._hand_id,) if self._hand_id is not None else ()) + self._eye_ids
        # each frame's placement as views into the Pinocchio data (kept up to date by
        # computeFrameJacobian): position (3,), rotation (3, 3) and its transpose
        self._views = tuple((fid, self._data.oMf[fid].translation, self._data.oMf[fid].rotation)
                            for fid in self._frames)
        self._p_hand = self._views[0][1] if self._frames else None  # first frame's position
        self._R_T = self._views[0][2].T if self._frames else None  # first frame's R^T (C order)
        self._first_eye = 0 if self._hand_id is None else 1  # index of the first eye in _frames

        if cfg.qp_backend == "osqp":
            self.backend = OSQPWorkspace(n, eps=cfg.osqp_eps, max_iter=cfg.osqp_max_iter)
        else:
            self.backend = QpsolversBackend(cfg.qp_backend, n)
        # exact shortcut before the backend: the last step's active set, checked (box_qp.py)
        self._active_set = ActiveSetSolver(n, cfg.active_set_iterations) if cfg.active_set_iterations else None
        self.backend_steps = 0  # steps solved by the QP backend (the others: by the active set)
        self._shape_q = (model.nq,)
        self._refuse = cfg.outside_limits == "refuse"
        self._q_lim = np.array([self.q_min, self.q_max])  # (2, n) [rad]
        self._lo: list = [0.0] * n  # [rad] the last step's box lb <= Delta_q <= ub (limits.py)
        self._hi: list = [0.0] * n
        self._rhs: list = [0.0] * n  # the last step's -c
        self._hp_l: list | None = None  # the hand position target as Python floats
        self._Jw = np.empty((6, n))  # cost-weighted pose Jacobian
        self._J_hand: np.ndarray | None = None  # the first frame's whole (6, nv) Jacobian
        self._g = np.empty(n)
        self._R_err = np.empty((3, 3))
        self._inv_gain2 = 1.0 / cfg.task_gain ** 2
        self._e_ready: bytes | None = None  # kinematics key at which _e_pos, _e_rot hold the hand's error
        self._e_pos: list = [0.0] * 3  # [m] hand position error, world frame
        self._e_rot: list = [0.0] * 3  # [rad] hand rotation vector, world frame
        self._w2_gain_pos = cfg.position_cost ** 2 * cfg.task_gain
        self._dt = _NAN
        self._s_l: list = []  # [rad] v_max dt per joint
        self._H = np.empty((n, n))
        self._H_diag = self._H.reshape(-1)[:: n + 1]  # a view of H's diagonal
        self._targets_key: tuple | None = None  # values of the targets last validated
        gain = cfg.task_gain
        self._w2 = {k: getattr(cfg, f"{k}_cost") ** 2
                    for k in ("position", "orientation", "gaze", "horizon", "posture")}
        self._cost6 = np.repeat([cfg.position_cost, cfg.orientation_cost], 3)[:, None]  # pose rows
        self._cost6_gain = (self._cost6[:, 0] * cfg.task_gain).tolist()
        if self._sv.__class__ is slice:  # C J6 as one same-shape product over the whole Jacobian
            self._cost_J = np.repeat(self._cost6, model.nv, axis=1)  # (6, nv)
            self._Jw_all = np.empty((6, model.nv))
            self._Jw = self._Jw_all[:, self._sv]  # a view: the controlled joints' columns
        self._Jw_T = self._Jw.T
        self._k_posture = -self._w2["posture"] * gain  # c = k (q_ref - q) for the posture task
        self._cache_key = b""
        self._cache: tuple = ()
        self._kappa = 1.0  # adaptive factor of the LM damping
        self._E_after = 0.0  # sum of cost^2 |e|^2 after the last step
        self._ref: np.ndarray | None = None  # (n,) [rad] posture reference of a planned reach
        self._ref_key: tuple | None = None  # targets the reference was planned for
        self._ref_motion = False  # the reference was planned for a motion (a path): kept until the next plan
        self._w2_ref = cfg.reference_cost ** 2
        # the joints that move the hand (its frame's chain); the others (a head, the eyes) are
        # not searched by the plan, and a reference leaves them to the posture task
        if self._hand_id is not None:
            support = set(model.supports[model.frames[self._hand_id].parentJoint])
            self._moving = np.array([j in support for j in self._joint_ids])
        else:
            self._moving = np.ones(n, dtype=bool)
        self._w2_ref_vec = (None if self._moving.all() else
                            np.where(self._moving, self._w2_ref, self._w2["posture"]))
        self._search = BranchSearch(
            cfg.branch_iterations, cfg.branch_trust_step, cfg.branch_random_seeds, cfg.branch_enough, cfg.branch_seed,
            cfg.branch_distinct, cfg.position_tolerance, cfg.rotation_tolerance,
            cfg.orientation_cost / cfg.position_cost, cfg.damping, cfg.branch_budget,
        )
        self._scratch = model.createData()  # kinematics of the branch search (no motion)
        self._twins: dict[bool, QPController] = {}  # scratch controllers of plan's simulated reaches (by gaze)
        self.last_plan: BranchPlan | None = None  # the plan of the last solve_to

    @property
    def q_posture(self) -> np.ndarray:
        """(n,) [rad] target of the posture task (mid-range by default; a caller may set it)."""
        return self._q_posture

    @q_posture.setter
    def q_posture(self, value) -> None:
        self._q_posture = np.array(value, dtype=float)
        self._q_posture.flags.writeable = False  # the step reads its copy as Python floats
        self._q_posture_l = self._q_posture.tolist()

    # -- kinematics ------------------------------------------------------------------------
    def _kinematics(self, q: np.ndarray, key: bytes | None = None) -> tuple:
        """(position [m], rotation, 6 x n Jacobian LOCAL_WORLD_ALIGNED) of each frame at q.

        ``key``: ``q.tobytes()`` when the caller has it. Position and rotation are views into
        the Pinocchio data: valid until the kinematics of another q.
        """
        if key is None:
            key = q.tobytes()
        if key != self._cache_key:
            m, d, sv = self._model, self._data, self._sv
            # computeFrameJacobian runs the chain's forward kinematics and sets d.oMf[fid]
            if len(self._views) == 1:  # the usual case: one hand (or one eye)
                fid, p, R = self._views[0]
                self._J_hand = J = pin.computeFrameJacobian(m, d, q, fid, _LWA)
                self._cache = ((p, R, J[:, sv]),)
            else:
                Js = [pin.computeFrameJacobian(m, d, q, fid, _LWA) for fid, _, _ in self._views]
                self._cache = tuple((p, R, J[:, sv]) for (_, p, R), J in zip(self._views, Js))
                self._J_hand = Js[0] if Js else None
            self._cache_key = key
        return self._cache

    def errors(self, q: np.ndarray, targets: Targets) -> tuple[float, float, float]:
        """Position [m], rotation [rad] and gaze [rad] errors at ``q`` (nan: task not active)."""
        out = self._errors(self._check_q(q), targets)
        self._e_ready = None  # the hand error buffers may hold other targets' error now
        return out

    def _errors(self, q: np.ndarray, targets: Targets, key: bytes | None = None,
                hp_l: list | None = None) -> tuple[float, float, float]:
        """The errors at q; leaves the hand's raw errors in ``_e_pos``, ``_e_rot`` for the next
        step's task (as tasks.position_task and tasks.orientation_task, in Python floats).
        ``key``: q.tobytes() if known; ``hp_l``: the position target as floats if known."""
        kin = self._kinematics(q, key)
        pe = re = ge = _NAN
        E = 0.0
        hp, hr, gp = targets.hand_position, targets.hand_rotation, targets.gaze_point
        w2 = self._w2
        if hp is not None:
            self._hand_error(_floats(hp) if hp_l is None else hp_l, hr)  # kept for the next step's task
            e0, e1, e2 = self._e_pos
            pe2 = e0 * e0 + e1 * e1 + e2 * e2
            pe = math.sqrt(pe2)
            E = w2["position"] * pe2
            if hr is not None:
                e3, e4, e5 = self._e_rot
                re2 = e3 * e3 + e4 * e4 + e5 * e5
                re = math.sqrt(re2)  # the rotation angle
                E += w2["orientation"] * re2
        elif hr is not None:  # the rotation only: log3(R_target R^T), as tasks.orientation_task
            e3, e4, e5 = pin.log3(np.dot(hr, self._R_T, out=self._R_err)).tolist()
            re2 = e3 * e3 + e4 * e4 + e5 * e5
            re = math.sqrt(re2)
            E += w2["orientation"] * re2
        ha = targets.hand_axis
        if ha is not None:
            re = _axis_angle(kin[0][1][:, 0], ha)
            E += w2["orientation"] * re * re
        if gp is not None:
            angles = [gaze_angle(k[0], k[1], gp) for k in kin[self._first_eye:]]
            E += w2["gaze"] * sum(a * a for a in angles)
            ge = max(angles)
        self._E_after = E
        return pe, re, ge

    # -- checks ------------------------------------------------------------------------------
    def _check_q(self, q: np.ndarray) -> np.ndarray:
        q = np.asarray(q, dtype=float)
        if q.shape != self._shape_q or not math.isfinite(q @ q):
            raise ControlError(f"configuration must be {self._model.nq} finite numbers, got {q!r}")
        return q

    def _check_targets(self, targets: Targets) -> None:
        hp, hr, gp = targets.hand_position, targets.hand_rotation, targets.gaze_point
        ha = targets.hand_axis
        if self._hand_id is None and (hp is not None or hr is not None or ha is not None):
            raise ControlError("a hand target was given but this controller has no hand frame")
        if not self._eye_ids and gp is not None:
            raise ControlError("a gaze point was given but this controller has no eye frame")
        for name, value, shape in (("hand_position", hp, (3,)), ("hand_rotation", hr, (3, 3)), ("gaze_point", gp, (3,))):
            if value is not None and (np.shape(value) != shape or not np.all(np.isfinite(value))):
                raise ControlError(f"target {name} must be finite numbers of shape {shape}, got {value!r}")
        if ha is not None:
            if hr is not None:
                raise ControlError("give hand_rotation or hand_axis, not both")
            if np.shape(ha) != (3,) or not np.all(np.isfinite(ha)) or abs(float(np.linalg.norm(ha)) - 1.0) > 1e-6:
                raise ControlError(f"target hand_axis must be a unit vector of 3 finite numbers, got {ha!r}")
        if hr is not None and (why := rotation_problem(hr)) is not None:
            raise ControlError(f"target hand_rotation is not a rotation matrix: {why}, got {np.asarray(hr)!r}")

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

    # -- one step ----------------------------------------------------------------------------
    def step(self, q: np.ndarray, targets: Targets, dt: float) -> StepResult:
        """One step of ``dt`` [s] from ``q`` (nq,) towards ``targets``; see the module docstring.

        Vectors of one number per joint (box, posture, linear term, step) are Python lists: an
        arm has a few joints, and a numpy call costs more than the arithmetic it does (the
        matrices, H and the Jacobians, stay numpy arrays).
        """
        cfg = self.cfg
        if q.__class__ is not np.ndarray or q.dtype is not _F8:
            q = np.asarray(q, dtype=float)
        key_q = q.tobytes()
        if key_q != self._cache_key or q.shape != self._shape_q:  # else: last step's result
            self._check_q(q)
        hp, hr, gp, ha = targets.hand_position, targets.hand_rotation, targets.gaze_point, targets.hand_axis
        key = _targets_key(hp, hr, gp, ha)
        if key is None or key != self._targets_key:  # new target values (or not arrays)
            self._check_targets(targets)
            self._targets_key = key
            if (key is None or key != self._ref_key) and not self._ref_motion:  # the reference belongs
                self._ref = self._ref_key = None  # to other targets (a motion's: to all of its targets)
            self._kappa = 1.0  # new targets: plain LM damping again
            self._e_ready = None
            self._hp_l = None if hp is None else _floats(hp)
        if dt != self._dt:
            if not (dt > 0.0 and math.isfinite(dt)):
                raise ControlError(f"control step dt = {dt!r} s must be a positive number")
            self._dt = dt
            s = self.v_max * dt
            self._s_l = s.tolist()
            self._step_max_max = float(s.max())
        ql = q.tolist()
        qc = ql[self._sq] if self._sq.__class__ is slice else self._coords.get_list(ql)  # one per joint
        if self._refuse:
            self._refuse_outside(np.array(qc))

        # objective 1/2 dq^T H dq + c^T dq: the tasks (cost-weighted), posture and LM damping;
        # the linear term is kept as rhs = -c (the active set solves H dq = rhs)
        w2, gain, lm, H = self._w2, cfg.task_gain, cfg.lm_damping, self._H
        ref = self._ref
        E0 = 0.0  # sum of cost^2 |e|^2 over the tasks, before the step
        Eh0 = 0.0  # the horizon task's share
        first = True
        kin = self._kinematics(q, key_q)
        g = None  # the hand task's J^T C^2 gain e (n floats)
        if hp is not None:
            if hr is not None:  # both as one 6-D task, rows weighted by cost
                E0, g = self._pose_task(H, kin[0][2], self._hp_l, hr)  # = pose_task
            else:
                E0, g = self._position_task(H, kin[0][2], self._hp_l)  # = position_task
            first = False
        if ref is None and g is not None:  # the usual step: the box and rhs in one pass over the joints
            lo, hi, rhs = [], [], []
            gl, k = cfg.limit_gain, self._k_posture
            for x, a, b, m, p, gi in zip(qc, self._q_min_l, self._q_max_l, self._s_l, self._q_posture_l, g):
                u, v = (a - x) * gl, (b - x) * gl  # the box of limits.step_box_lists
                lo.append(-m if u < -m else (m if u > m else u))
                hi.append(-m if v < -m else (m if v > m else v))
                rhs.append(gi - (p - x) * k)  # posture_task(qc, q_posture), scaled: c = k (q_posture - qc) - g
        else:
            lo, hi = step_box_lists(qc, self._q_min_l, self._q_max_l, self._s_l, cfg.limit_gain)
        if ref is None and g is None:
            k = self._k_posture
            rhs = [-((p - x) * k) for p, x in zip(self._q_posture_l, qc)]
        elif ref is not None:  # a planned reach: the posture task pulls towards the chosen branch's solution
            d0 = self._ref_error(ref, np.array(qc))
            c = d0 * (-self._w2_ref * gain) if self._w2_ref_vec is None else d0 * (-gain * self._w2_ref_vec)
            rhs = [-v for v in c.tolist()] if g is None else [gi - v for v, gi in zip(c.tolist(), g)]
        other = (hr is not None and hp is None) or ha is not None or gp is not None
        if other:  # the other tasks add into c as an array
            c = np.negative(np.array(rhs))
        if hr is not None and hp is None:
            _, R, J6 = kin[0]
            E0 += _add_task(H, c, first, w2["orientation"], gain, *orientation_task(R, J6, hr))
            first = False
        if ha is not None:  # the palm's axis only, its turn about it free
            _, R, J6 = kin[0]
            e, J, _ = axis_task(R, J6, ha)
            E0 += _add_task(H, c, first, w2["orientation"], gain, e, J)
            first = False
        if gp is not None:
            for k in kin[self._first_eye:]:
                e, J, _ = gaze_task(*k, gp)
                E0 += _add_task(H, c, first, w2["gaze"], gain, e, J)
                first = False
            if w2["horizon"]:  # each image's horizontal level (the roll gaze leaves free): not in
                for k in kin[self._first_eye:]:  # the LM damping, but in the overshoot test below
                    e, J, _ = horizon_task(k[1], k[2])
                    Eh0 += _add_task(H, c, False, w2["horizon"], gain, e, J)
        if first:
            H.fill(0.0)
        mu = cfg.damping + self._kappa * lm * gain * gain * E0  # Levenberg-Marquardt
        if ref is None or self._w2_ref_vec is None:
            np.add(self._H_diag, (w2["posture"] if ref is None else self._w2_ref) + mu, self._H_diag)
        else:  # the reference on the hand's joints, the posture task on the others
            np.add(self._H_diag, self._w2_ref_vec + mu, self._H_diag)
        if other:
            rhs = np.negative(c).tolist()
        self._lo, self._hi, self._rhs = lo, hi, rhs  # this step's QP (with H): last_qp()

        x = self._active_set.solve_lists(H, rhs, lo, hi) if self._active_set is not None else None
        excess, status = 0.0, "solved"
        if x is None:  # the QP backend
            self.backend_steps += 1
            lb, ub = np.array(lo), np.array(hi)
            xa = self.backend.solve(H, np.negative(np.array(rhs)), lb, ub)
            dqa = _clip(xa, lb, ub)  # the final clip: no limit is ever exceeded
            if not self.backend.solved:  # a solved QP is inside its box to solver precision; else
                # (OSQP's iteration limit, or a backend that reports no status) clip and check
                excess = float(np.max(np.abs(xa - dqa)))  # [rad]
                if excess > self._step_max_max:  # further out than a whole step: not a solution
                    raise ControlError(
                        f"QP solver {cfg.qp_backend!r} returned a step {excess:.2e} rad outside the "
                        f"joint limits ({self.backend.status})"
                    )
                status = self.backend.status
            x = xa.tolist()
        # the final clip (no limit is ever exceeded; np.clip's numbers), the joints after the
        # step and the step's velocity, joint by joint
        dq, qn, rate = [], [], []
        for v, a, b, x0 in zip(x, lo, hi, qc):
            v = a if v < a else (b if v > b else v)
            dq.append(v)
            qn.append(x0 + v)
            rate.append(v / dt)
        if self._cont:  # as pin.integrate: the angle advances, (cos, sin) written back
            self._coords.put_list(ql, qn)
        elif self._sq.__class__ is slice:
            ql[self._sq] = qn
        else:
            for i, v in zip(self._iq_l, qn):
                ql[i] = v
        q_next = np.array(ql)
        pe, re, ge = self._errors(q_next, targets, None, self._hp_l)
        E1 = self._E_after
        if Eh0:  # a step that levels the eyes is no overshoot for a gaze error it raises a little
            E0 += Eh0
            E1 += w2["horizon"] * sum(k[1][2, 1] ** 2 for k in self._kinematics(q_next)[self._first_eye:])
        if ref is not None:  # the overshoot test sees the posture reference's share too
            d1 = self._ref_error(ref, np.array(qn))
            if self._w2_ref_vec is None:
                E0 += self._w2_ref * float(d0 @ d0)
                E1 += self._w2_ref * float(d1 @ d1)
            else:
                E0 += float(self._w2_ref_vec @ (d0 * d0))
                E1 += float(self._w2_ref_vec @ (d1 * d1))
        # adaptive LM: a step that raised the error overshot (near a singularity or a local
        # minimum on a limit, where |e|^2 damps too little): damp more until the error falls
        self._kappa = min(self._kappa * 4.0, _KAPPA_MAX) if E1 > E0 else max(self._kappa * 0.5, 1.0)
        return StepResult(q_next, np.array(rate), pe, re, ge,
                          {"mu": mu, "kappa": self._kappa, "clipped": excess, "qp_status": status})

    def _ref_error(self, ref: np.ndarray, x: np.ndarray) -> np.ndarray:
        """(n,) [rad] from the joints ``x`` to the reference (the hand's joints) and to the
        posture (the joints that do not move the hand, when there are such)."""
        d = self._coords.difference(ref, x) if self._cont else ref - x
        if self._w2_ref_vec is not None:
            dp = self._coords.difference(self._q_posture, x) if self._cont else self._q_posture - x
            d = np.where(self._moving, d, dp)
        return d

    def last_qp(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """H (n, n), c (n,), lb, ub (n,) of the last step's QP, as arrays (tests, diagnostics)."""
        return self._H.copy(), np.negative(np.array(self._rhs)), np.array(self._lo), np.array(self._hi)

    def _hand_error(self, hp: list, hr) -> None:
        """The hand's errors at the cached kinematics: ``_e_pos`` [m] = p_target - p
        (tasks.position_task; hp as Python floats) and, with ``hr``, ``_e_rot`` [rad] =
        log3(R_target R^T) (tasks.orientation_task), both in the world frame, as Python floats."""
        h0, h1, h2 = hp
        p0, p1, p2 = self._p_hand.tolist()
        self._e_pos = [h0 - p0, h1 - p1, h2 - p2]
        if hr is not None:
            self._e_rot = pin.log3(np.dot(hr, self._R_T, self._R_err)).tolist()  # out: positional, cheaper
        self._e_ready = self._cache_key

    def _position_task(self, H, J6, hp: list) -> tuple[float, list]:
        """H = cost^2 J^T J of the position task (tasks.position_task) and g = cost^2 gain J^T e
        (c gets -g); returns (``cost^2 |e|^2``, the task's share of the Levenberg-Marquardt
        damping, g as a list)."""
        if self._e_ready is not self._cache_key:  # else: left there by the last step's _errors
            self._hand_error(hp, None)
        self._e_ready = None
        e = self._e_pos
        J = J6[:3]
        np.dot(J.T, J, H)
        w2 = self._w2["position"]
        if w2 != 1.0:
            H *= w2
        k = self._w2_gain_pos
        g = np.dot(np.array(e), J, self._g).tolist()
        e0, e1, e2 = e
        return w2 * (e0 * e0 + e1 * e1 + e2 * e2), ([v * k for v in g] if k != 1.0 else g)

    def _pose_task(self, H, J6, hp: list, hr) -> tuple[float, list]:
        """H = (C J)^T (C J) of the pose task (tasks.pose_task), C = diag(cost), and
        g = gain (C J)^T C e (c gets -g); returns (``|C e|^2``, the task's share of the
        Levenberg-Marquardt damping, g as a list)."""
        if self._e_ready is not self._cache_key:  # else: left there by the last step's _errors
            self._hand_error(hp, hr)
        self._e_ready = None
        (e0, e1, e2), (e3, e4, e5) = self._e_pos, self._e_rot
        k0, k1, k2, k3, k4, k5 = self._cost6_gain
        e0, e1, e2, e3, e4, e5 = e = [e0 * k0, e1 * k1, e2 * k2, e3 * k3, e4 * k4, e5 * k5]  # gain C e
        Jw = self._Jw
        if self._sv.__class__ is slice:
            np.multiply(self._J_hand, self._cost_J, self._Jw_all)  # Jw is a view of its columns
        else:
            np.multiply(J6, self._cost6, Jw)
        np.dot(self._Jw_T, Jw, H)
        return ((e0 * e0 + e1 * e1 + e2 * e2 + e3 * e3 + e4 * e4 + e5 * e5) * self._inv_gain2,
                np.dot(np.array(e), Jw, self._g).tolist())

    # -- a planned reach -----------------------------------------------------------------------
    def plan(self, q: np.ndarray, targets: Targets, dt: float | None = None,
             max_steps: int | None = None, path: Sequence[Targets] | None = None) -> BranchPlan | None:
        """Choose the branch a reach from ``q`` to ``targets`` heads for (no motion).

        Simulates the reach (steps of ``dt`` [s], at most ``max_steps``, from the config when
        None) on a scratch twin of this controller, with every task of ``targets`` (gaze, palm
        axis, horizon too). ``path``: the targets of the steps before ``targets`` (a motion
        primitive's segment, one step each), simulated first. When the hand gets there (its
        position and rotation or palm axis within tolerance; the gaze is not required), nothing
        changes. Else the configurations that put the hand on its target (position and rotation
        or palm axis) within the limits (global_ik.py; the joints that do not move the hand keep
        their value) are simulated, nearest first, with the posture reference at each, up to
        ``branch_candidates``: the first that gets there, else the one that ends nearest (none
        if the plain reach ends nearer), becomes the posture reference of the hand's joints for
        the steps towards these ``targets`` (the other joints keep the posture task, so the
        gaze stays the gaze task's); new targets clear it, or with a ``path``, the next plan.
        None (no plan) without a hand target or from outside the limits. Deterministic; its
        cost is per target.
        """
        t_start = time.perf_counter()
        q = self._check_q(q)
        self._check_targets(targets)
        path = list(path) if path is not None else None
        for t in path or ():
            self._check_targets(t)
        self._ref = self._ref_key = None
        self._ref_motion = False
        self._targets_key = None  # the real steps start as the simulated ones (plain LM damping)
        hp, hr, ha = targets.hand_position, targets.hand_rotation, targets.hand_axis
        key = _targets_key(hp, hr, targets.gaze_point, ha)
        cfg = self.cfg
        if (hp is None or key is None
                or len(outside(self._coords.get(q), self.q_min, self.q_max, cfg.limit_tolerance))):
            return None
        dt = cfg.dt if dt is None else dt
        steps = cfg.max_steps if max_steps is None else max_steps
        direct = self._simulate(q, targets, key, None, dt, steps, path)
        if self._reached(direct):
            return BranchPlan(None, True, 0, 1, direct.remaining, time.perf_counter() - t_start)
        # a target outside the sphere the hand cannot leave needs no search for a solution
        sphere = reach_sphere(self._model, self._scratch, q, self._joint_ids, self._hand_id)
        out_of_reach = sphere is not None and float(np.linalg.norm(np.asarray(hp) - sphere[0])) > sphere[1]
        candidates, (closest, q_closest), iterations = branch_solutions(
            self._model, self._scratch, q, self._coords, self._iv, self._hand_id, np.asarray(hp, float),
            None if hr is None else np.asarray(hr, float), self._q_lim, self.v_max, self._search, out_of_reach,
            None if ha is None else np.asarray(ha, float), self._moving,
        )
        best, best_remaining, sims = None, direct.remaining, 1
        for q_ref in candidates[: cfg.branch_candidates]:
            out = self._simulate(q, targets, key, q_ref, dt, steps, path)
            sims += 1
            if self._reached(out) or out.remaining < best_remaining:
                best, best_remaining = q_ref, out.remaining
            if self._reached(out):
                break
        # no configuration reaches it: head for the closest point the search found, if the
        # plain reach stops farther from the target than that point by more than the tolerance
        if not candidates and q_closest is not None and direct.remaining > closest + cfg.position_tolerance:
            out = self._simulate(q, targets, key, q_closest, dt, steps, path)
            sims += 1
            if out.remaining < best_remaining - cfg.position_tolerance:
                best, best_remaining = q_closest, out.remaining
        if best is not None:
            self._ref, self._ref_key, self._ref_motion = best, key, path is not None
        found = min(closest, best_remaining) if not candidates else 0.0
        return BranchPlan(best, False, len(candidates), sims, best_remaining, time.perf_counter() - t_start,
                          found, iterations)

    def _reached(self, out: Outcome) -> bool:
        """Did a simulated reach get the hand there (position, and rotation or palm axis)?"""
        if out.status is Status.DONE:
            return True
        cfg = self.cfg
        return out.remaining <= cfg.position_tolerance and not out.rotation_error > cfg.rotation_tolerance

    def _simulate(self, q, targets, key, q_ref, dt, steps, path=None) -> Outcome:
        """A reach on a scratch twin (same robot, tasks and config), with posture reference
        q_ref, through the targets of ``path`` first (one step each)."""
        gaze = targets.gaze_point is not None or any(t.gaze_point is not None for t in path or ())
        twin = self._twins.get(gaze)
        if twin is None:  # the eyes' kinematics only when a gaze needs them
            twin = self._twins[gaze] = QPController(
                self.robot, self.controlled_joints, self.hand_frame, self.eye_frames if gaze else (),
                replace(self.cfg, global_ik=False),
            )
        twin._ref, twin._ref_key, twin._ref_motion = q_ref, key, path is not None and q_ref is not None
        twin._targets_key = None  # fresh: validated again, plain LM damping
        twin.q_posture = self.q_posture
        for t in path or ():
            q = twin.step(q, t, dt).q
        return _step_until(twin, q, targets, dt, ConvergenceMonitor.from_config(self.cfg, steps))

    def clear_plan(self) -> None:
        """Drop the posture reference of the last plan (a motion's is otherwise kept until the next plan)."""
        self._ref = self._ref_key = None
        self._ref_motion = False

    @property
    def posture_reference(self) -> np.ndarray | None:
        """(n,) [rad] the posture reference :meth:`plan` set for the current targets (or None)."""
        return self._ref

    # -- a whole motion ------------------------------------------------------------------------
    def solve_to(
        self,
        targets: Targets,
        q0: np.ndarray,
        dt: float | None = None,
        max_steps: int | None = None,
        monitor: ConvergenceMonitor | None = None,
    ) -> Outcome:
        """Step from ``q0`` until done, unreachable or timed out (tolerances from the config).

        With ``control.global_ik`` on, :meth:`plan` first chooses the branch to head for.
        """
        dt = self.cfg.dt if dt is None else dt
        mon = monitor if monitor is not None else ConvergenceMonitor.from_config(self.cfg, max_steps)
        q = np.asarray(q0, dtype=float)
        # the plan simulates the reach with the same steps and the same budget of steps
        self.last_plan = self.plan(q, targets, dt, mon.max_steps) if self.cfg.global_ik else None
        out = _step_until(self, q, targets, dt, mon)
        if self.last_plan is not None and out.status is not Status.DONE:
            out.closest = self.last_plan.closest
        return out


def _step_until(solver: "QPController", q: np.ndarray, targets: Targets, dt: float,
                mon: ConvergenceMonitor) -> Outcome:
    """Step ``solver`` from ``q`` until ``mon`` says done, unreachable or timed out."""
    while True:
        r = solver.step(q, targets, dt)
        q = r.q
        out = mon.update(r)
        if out is not None:
            return out


def _axis_angle(a: np.ndarray, d: np.ndarray) -> float:
    """Angle [rad] between the unit vectors a and d."""
    s0, s1, s2 = a[1] * d[2] - a[2] * d[1], a[2] * d[0] - a[0] * d[2], a[0] * d[1] - a[1] * d[0]
    return math.atan2(math.sqrt(s0 * s0 + s1 * s1 + s2 * s2), float(a @ d))


def _targets_key(hp, hr, gp, ha=None) -> tuple | None:
    """Shapes and bytes of the target arrays (None when one is not a numpy array)."""
    try:
        return (
            None if hp is None else hp.shape, None if hp is None else hp.tobytes(),
            None if hr is None else hr.shape, None if hr is None else hr.tobytes(),
            None if gp is None else gp.shape, None if gp is None else gp.tobytes(),
            None if ha is None else ha.shape, None if ha is None else ha.tobytes(),
        )
    except AttributeError:
        return None


def _floats(v) -> list:
    """The numbers of an array (or a sequence) as a list of Python floats."""
    return v.tolist() if v.__class__ is np.ndarray else np.asarray(v, dtype=float).tolist()


def _as_slice(idx: np.ndarray) -> slice | np.ndarray:
    """``idx`` as a slice when it is a run of consecutive integers (views instead of copies)."""
    if len(idx) and np.array_equal(idx, np.arange(idx[0], idx[0] + len(idx))):
        return slice(int(idx[0]), int(idx[0]) + len(idx))
    return idx


def _add_task(H, c, first, w2, gain, e, J) -> float:
    """Add the task w2 |J dq - gain e|^2 to H and c in place (``first``: overwrite H).

    Returns ``w2 |e|^2``, the task's share of the Levenberg-Marquardt damping.
    """
    if first:
        np.dot(J.T, J, out=H)
        if w2 != 1.0:
            H *= w2
    else:
        H += w2 * (J.T @ J)
    ee = float(e @ e)
    e = e @ J
    if w2 * gain != 1.0:
        e *= w2 * gain
    c -= e
    return w2 * ee


def _add_weighted_task(H, c, first, cost, gain, e, J) -> float:
    """The same with one cost per row: |diag(cost) (J dq - gain e)|^2; returns |diag(cost) e|^2."""
    Jw = J * cost  # cost: (k, 1)
    ew = e * cost[:, 0]
    if first:
        np.dot(Jw.T, Jw, out=H)
    else:
        H += Jw.T @ Jw
    g = ew @ Jw
    if gain != 1.0:
        g *= gain
    c -= g
    return float(ew @ ew)
