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
from .limits import outside, step_box_into
from .osqp_workspace import OSQPWorkspace
from .qpsolvers_backend import QpsolversBackend
from .robot_model import RobotModel
from .tasks import (axis_task, gaze_angle, gaze_task, horizon_task, orientation_task, rotation_angle,
                    rotation_problem)

_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
_NAN = float("nan")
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

        self.hand_frame = hand_frame
        self._hand_id = robot.frame_id(hand_frame) if hand_frame is not None else None
        eyes = (eye_frames,) if isinstance(eye_frames, str) else tuple(eye_frames)
        self.eye_frames = eyes
        self._eye_ids = tuple(robot.frame_id(e) for e in eyes)
        self._frames = ((self._hand_id,) if self._hand_id is not None else ()) + self._eye_ids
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
        self._box = np.empty((2, n))  # [rad] rows lb, ub of the step
        self._lb, self._ub = self._box  # views of its rows
        self._e6 = np.empty(6)  # pose error [m, rad], then cost- and gain-weighted
        self._e6_pos, self._e6_rot = self._e6[:3], self._e6[3:]
        self._Jw = np.empty((6, n))  # cost-weighted pose Jacobian
        self._g = np.empty(n)
        self._R_err = np.empty((3, 3))
        self._inv_gain2 = 1.0 / cfg.task_gain ** 2
        self._e_ready: bytes | None = None  # kinematics key at which _e6 holds the hand's raw error
        self._w2_gain_pos = cfg.position_cost ** 2 * cfg.task_gain
        self._dt = _NAN
        self._step_max = np.empty((2, 2, n))  # [rad] -v_max dt (rows of [0]), v_max dt ([1])
        self._H = np.empty((n, n))
        self._c = np.empty(n)
        self._H_diag = self._H.reshape(-1)[:: n + 1]  # a view of H's diagonal
        self._targets_key: tuple | None = None  # values of the targets last validated
        gain = cfg.task_gain
        self._w2 = {k: getattr(cfg, f"{k}_cost") ** 2
                    for k in ("position", "orientation", "gaze", "horizon", "posture")}
        self._cost6 = np.repeat([cfg.position_cost, cfg.orientation_cost], 3)[:, None]  # pose rows
        self._cost6_gain = self._cost6[:, 0] * cfg.task_gain
        self._k_posture = -self._w2["posture"] * gain  # c = k (q_ref - q) for the posture task
        self._cache_key = b""
        self._cache: tuple = ()
        self._kappa = 1.0  # adaptive factor of the LM damping
        self._E_after = 0.0  # sum of cost^2 |e|^2 after the last step
        self._ref: np.ndarray | None = None  # (n,) [rad] posture reference of a planned reach
        self._ref_key: tuple | None = None  # targets the reference was planned for
        self._w2_ref = cfg.reference_cost ** 2
        self._search = BranchSearch(
            cfg.branch_iterations, cfg.branch_trust_step, cfg.branch_random_seeds, cfg.branch_enough, cfg.branch_seed,
            cfg.branch_distinct, cfg.position_tolerance, cfg.rotation_tolerance,
            cfg.orientation_cost / cfg.position_cost, cfg.damping, cfg.branch_budget,
        )
        self._scratch = model.createData()  # kinematics of the branch search (no motion)
        self._twin: QPController | None = None  # scratch controller of plan's simulated reaches
        self.last_plan: BranchPlan | None = None  # the plan of the last solve_to

    # -- kinematics ------------------------------------------------------------------------
    def _kinematics(self, q: np.ndarray) -> tuple:
        """(position [m], rotation, 6 x n Jacobian LOCAL_WORLD_ALIGNED) of each frame at q."""
        key = q.tobytes()
        if key != self._cache_key:
            m, d, sv = self._model, self._data, self._sv
            if len(self._frames) == 1:  # the usual case: one hand (or one eye)
                fid = self._frames[0]
                J = pin.computeFrameJacobian(m, d, q, fid, _LWA)
                M = d.oMf[fid]
                self._cache_key, self._cache = key, ((M.translation, M.rotation, J[:, sv]),)
                return self._cache
            out = []
            for fid in self._frames:
                J = pin.computeFrameJacobian(m, d, q, fid, _LWA)  # along the chain; sets d.oMf[fid]
                M = d.oMf[fid]
                out.append((M.translation, M.rotation, J[:, sv]))  # views: valid until the next q
            self._cache_key, self._cache = key, tuple(out)
        return self._cache

    def errors(self, q: np.ndarray, targets: Targets) -> tuple[float, float, float]:
        """Position [m], rotation [rad] and gaze [rad] errors at ``q`` (nan: task not active)."""
        out = self._errors(self._check_q(q), targets)
        self._e_ready = None  # the hand error buffer may hold other targets' error now
        return out

    def _errors(self, q: np.ndarray, targets: Targets) -> tuple[float, float, float]:
        """The errors at q; leaves the hand's raw error in ``_e6`` for the next step's task."""
        kin = self._kinematics(q)
        pe = re = ge = _NAN
        E = 0.0
        hp, hr, gp = targets.hand_position, targets.hand_rotation, targets.gaze_point
        w2 = self._w2
        if hp is not None:
            np.subtract(hp, kin[0][0], out=self._e6_pos)  # as tasks.position_task
            e0, e1, e2 = self._e6_pos.tolist()
            pe2 = e0 * e0 + e1 * e1 + e2 * e2
            pe = math.sqrt(pe2)
            E = w2["position"] * pe2
        if hr is not None:
            np.copyto(self._e6_rot, pin.log3(np.dot(hr, kin[0][1].T, out=self._R_err)))  # tasks.orientation_task
            e3, e4, e5 = self._e6_rot.tolist()
            re2 = e3 * e3 + e4 * e4 + e5 * e5
            re = math.sqrt(re2)  # the rotation angle
            E += w2["orientation"] * re2
        self._e_ready = self._cache_key  # _e6 is the hand's error at this q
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
        """One step of ``dt`` [s] from ``q`` (nq,) towards ``targets``; see the module docstring."""
        cfg = self.cfg
        q = np.asarray(q, dtype=float)
        if q.shape != self._shape_q or q.tobytes() != self._cache_key:  # else: last step's result
            self._check_q(q)
        hp, hr, gp, ha = targets.hand_position, targets.hand_rotation, targets.gaze_point, targets.hand_axis
        key = _targets_key(hp, hr, gp, ha)
        if key is None or key != self._targets_key:  # new target values (or not arrays)
            self._check_targets(targets)
            self._targets_key = key
            if key is None or key != self._ref_key:  # the reference belongs to other targets
                self._ref = self._ref_key = None
            self._kappa = 1.0  # new targets: plain LM damping again
            self._e_ready = None
        if dt != self._dt:
            if not (dt > 0.0 and math.isfinite(dt)):
                raise ControlError(f"control step dt = {dt!r} s must be a positive number")
            self._dt = dt
            s = self.v_max * dt
            self._step_max[0], self._step_max[1] = -s, s
            self._step_max_max = float(s.max())
        qc = q[self._sq] if not self._cont else self._coords.get(q)
        if self._refuse:
            self._refuse_outside(qc)
        box = self._box
        step_box_into(qc, self._q_lim, self._step_max, cfg.limit_gain, box)

        # objective 1/2 dq^T H dq + c^T dq: the tasks (cost-weighted), posture and LM damping
        w2, gain, lm, H, c = self._w2, cfg.task_gain, cfg.lm_damping, self._H, self._c
        ref = self._ref
        if ref is None:
            np.subtract(self.q_posture, qc, out=c)  # posture_task(qc, q_posture), scaled
            c *= self._k_posture
        else:  # a planned reach: the posture task pulls towards the chosen branch's solution
            if self._cont:
                c[:] = self._coords.difference(ref, qc)
            else:
                np.subtract(ref, qc, out=c)
            c *= -self._w2_ref * gain
        E0 = 0.0  # sum of cost^2 |e|^2 over the tasks, before the step
        Eh0 = 0.0  # the horizon task's share
        first = True
        kin = self._kinematics(q)
        if hp is not None and hr is not None:  # both as one 6-D task, rows weighted by cost
            p, R, J6 = kin[0]
            E0 += self._add_pose_task(H, c, p, R, J6, hp, hr)  # = pose_task, into buffers
            first = False
        elif hp is not None:
            p, _, J6 = kin[0]
            E0 += self._add_position_task(H, c, p, J6, hp)  # = position_task, into buffers
            first = False
        elif hr is not None:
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
        self._H_diag += (w2["posture"] if ref is None else self._w2_ref) + mu

        lb, ub = self._lb, self._ub
        x = self._active_set.solve(H, c, lb, ub) if self._active_set is not None else None
        backend = x is None
        if backend:
            self.backend_steps += 1
            x = self.backend.solve(H, c, lb, ub)
        dq = _clip(x, lb, ub)  # the final clip: no limit is ever exceeded
        excess, status = 0.0, "solved"
        if backend and not self.backend.solved:  # a solved QP is inside its box to solver precision; else
            # (OSQP's iteration limit, or a backend that reports no status) clip and check
            x -= dq
            excess = float(np.max(np.abs(x)))  # [rad]
            if excess > self._step_max_max:  # further out than a whole step: not a solution
                raise ControlError(
                    f"QP solver {cfg.qp_backend!r} returned a step {excess:.2e} rad outside the "
                    f"joint limits ({self.backend.status})"
                )
            status = self.backend.status
        q_next = q.copy()
        if self._cont:  # as pin.integrate: the angle advances, (cos, sin) written back
            self._coords.put(q_next, qc + dq)
        else:
            q_next[self._sq] += dq
        pe, re, ge = self._errors(q_next, targets)
        E1 = self._E_after
        if Eh0:  # a step that levels the eyes is no overshoot for a gaze error it raises a little
            E0 += Eh0
            E1 += w2["horizon"] * sum(k[1][2, 1] ** 2 for k in self._kinematics(q_next)[self._first_eye:])
        if ref is not None:  # the overshoot test sees the posture reference's share too
            if self._cont:
                d0, d1 = self._coords.difference(ref, qc), self._coords.difference(ref, qc + dq)
            else:
                d0, d1 = ref - qc, ref - q_next[self._sq]
            E0 += self._w2_ref * float(d0 @ d0)
            E1 += self._w2_ref * float(d1 @ d1)
        # adaptive LM: a step that raised the error overshot (near a singularity or a local
        # minimum on a limit, where |e|^2 damps too little): damp more until the error falls
        self._kappa = min(self._kappa * 4.0, _KAPPA_MAX) if E1 > E0 else max(self._kappa * 0.5, 1.0)
        dq /= dt
        return StepResult(
            q=q_next, dq=dq, position_error=pe, rotation_error=re, gaze_error=ge,
            info={"mu": mu, "kappa": self._kappa, "clipped": excess, "qp_status": status},
        )

    def _add_position_task(self, H, c, p, J6, hp) -> float:
        """H = cost^2 J^T J, c -= cost^2 gain J^T e of the position task (tasks.position_task).

        Returns ``cost^2 |e|^2``, the task's share of the Levenberg-Marquardt damping.
        """
        e = self._e6_pos
        if self._e_ready is not self._cache_key:  # else: left there by the last step's _errors
            np.subtract(hp, p, out=e)
        self._e_ready = None
        J = J6[:3]
        np.dot(J.T, J, out=H)
        w2 = self._w2["position"]
        if w2 != 1.0:
            H *= w2
        g = np.dot(e, J, out=self._g)
        if self._w2_gain_pos != 1.0:
            g *= self._w2_gain_pos
        c -= g
        e0, e1, e2 = e.tolist()
        return w2 * (e0 * e0 + e1 * e1 + e2 * e2)

    def _add_pose_task(self, H, c, p, R, J6, hp, hr) -> float:
        """H = (C J)^T (C J), c -= gain (C J)^T C e of the pose task (tasks.pose_task), C = diag(cost).

        Returns ``|C e|^2``, the task's share of the Levenberg-Marquardt damping.
        """
        e, Jw = self._e6, self._Jw
        if self._e_ready is not self._cache_key:  # else: left there by the last step's _errors
            np.subtract(hp, p, out=self._e6_pos)
            np.copyto(self._e6_rot, pin.log3(np.dot(hr, R.T, out=self._R_err)))
        self._e_ready = None
        e *= self._cost6_gain  # gain C e
        np.multiply(J6, self._cost6, out=Jw)
        np.dot(Jw.T, Jw, out=H)
        c -= np.dot(e, Jw, out=self._g)
        e0, e1, e2, e3, e4, e5 = e.tolist()
        return (e0 * e0 + e1 * e1 + e2 * e2 + e3 * e3 + e4 * e4 + e5 * e5) * self._inv_gain2

    # -- a planned reach -----------------------------------------------------------------------
    def plan(self, q: np.ndarray, targets: Targets, dt: float | None = None,
             max_steps: int | None = None) -> BranchPlan | None:
        """Choose the branch a reach from ``q`` to ``targets`` heads for (no motion).

        Simulates the reach (steps of ``dt`` [s], at most ``max_steps``, from the config when
        None) on a scratch twin of this controller. When it gets there, nothing changes. Else
        the configurations that reach the hand target within the limits (global_ik.py) are
        simulated, nearest first, with the posture reference at each, up to
        ``branch_candidates``: the first that gets there, else the one that ends nearest (none
        if the plain reach ends nearer), becomes the posture reference of the steps towards
        these ``targets``; new targets clear it. None (no plan) without a hand target, with a
        gaze target, or from outside the limits. Deterministic; its cost is per target.
        """
        t_start = time.perf_counter()
        q = self._check_q(q)
        self._check_targets(targets)
        self._ref = self._ref_key = None
        self._targets_key = None  # the real steps start as the simulated ones (plain LM damping)
        hp, hr = targets.hand_position, targets.hand_rotation
        key = _targets_key(hp, hr, targets.gaze_point, targets.hand_axis)
        cfg = self.cfg
        if (hp is None or targets.gaze_point is not None or targets.hand_axis is not None or key is None
                or len(outside(self._coords.get(q), self.q_min, self.q_max, cfg.limit_tolerance))):
            return None
        dt = cfg.dt if dt is None else dt
        steps = cfg.max_steps if max_steps is None else max_steps
        direct = self._simulate(q, targets, key, None, dt, steps)
        if direct.status is Status.DONE:
            return BranchPlan(None, True, 0, 1, direct.remaining, time.perf_counter() - t_start)
        # a target outside the sphere the hand cannot leave needs no search for a solution
        sphere = reach_sphere(self._model, self._scratch, q, self._joint_ids, self._hand_id)
        out_of_reach = sphere is not None and float(np.linalg.norm(np.asarray(hp) - sphere[0])) > sphere[1]
        candidates, (closest, q_closest), iterations = branch_solutions(
            self._model, self._scratch, q, self._coords, self._iv, self._hand_id, np.asarray(hp, float),
            None if hr is None else np.asarray(hr, float), self._q_lim, self.v_max, self._search, out_of_reach,
        )
        best, best_remaining, sims = None, direct.remaining, 1
        for q_ref in candidates[: cfg.branch_candidates]:
            out = self._simulate(q, targets, key, q_ref, dt, steps)
            sims += 1
            if out.status is Status.DONE or out.remaining < best_remaining:
                best, best_remaining = q_ref, out.remaining
            if out.status is Status.DONE:
                break
        # no configuration reaches it: head for the closest point the search found, if the
        # plain reach stops farther from the target than that point by more than the tolerance
        if not candidates and q_closest is not None and direct.remaining > closest + cfg.position_tolerance:
            out = self._simulate(q, targets, key, q_closest, dt, steps)
            sims += 1
            if out.remaining < best_remaining - cfg.position_tolerance:
                best, best_remaining = q_closest, out.remaining
        if best is not None:
            self._ref, self._ref_key = best, key
        found = min(closest, best_remaining) if not candidates else 0.0
        return BranchPlan(best, False, len(candidates), sims, best_remaining, time.perf_counter() - t_start,
                          found, iterations)

    def _simulate(self, q, targets, key, q_ref, dt, steps) -> Outcome:
        """A reach on the scratch twin (same robot, tasks and config), with posture reference q_ref."""
        twin = self._twin
        if twin is None:
            twin = self._twin = QPController(
                self.robot, self.controlled_joints, self.hand_frame, (), replace(self.cfg, global_ik=False)
            )
        twin._ref, twin._ref_key = q_ref, key
        twin._targets_key = None  # fresh: validated again, plain LM damping
        twin.q_posture = self.q_posture
        return _step_until(twin, q, targets, dt, ConvergenceMonitor.from_config(self.cfg, steps))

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
            None if hp is None else (hp.shape, hp.tobytes()),
            None if hr is None else (hr.shape, hr.tobytes()),
            None if gp is None else (gp.shape, gp.tobytes()),
            None if ha is None else (ha.shape, ha.tobytes()),
        )
    except AttributeError:
        return None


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
