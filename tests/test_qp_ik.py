"""QP controller: reaching, limits, bad input, starts outside the limits, solver failures."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from seriate.control.base import Targets
from seriate.control.config import ControlConfig
from seriate.control.convergence import Status
from seriate.control.qp import QPController
from seriate.control.reference_robots import load_reference_arm
from seriate.errors import ControlError, SeriateError


def _panda(**overrides):
    robot, arm = load_reference_arm("panda")
    cfg = dataclasses.replace(ControlConfig(), **overrides)
    return robot, arm, QPController(robot, arm.joints, arm.hand_frame, config=cfg)


def _home(robot, ctl):
    q = np.clip(np.zeros(robot.model.nq), robot.q_min, robot.q_max)
    q[ctl._iq] = ctl.q_posture
    return q


def test_reaches_a_pose_target_within_limits():
    robot, arm, ctl = _panda()
    q0 = _home(robot, ctl)
    q_goal = q0.copy()
    q_goal[ctl._iq] += np.array([0.4, -0.3, 0.2, -0.5, 0.3, 0.4, -0.2])
    p, R = robot.frame_pose(q_goal, arm.hand_frame)
    targets = Targets(hand_position=p, hand_rotation=R)
    q, worst = q0, 0.0
    for _ in range(200):
        r = ctl.step(q, targets, 0.01)
        qc = r.q[ctl._iq]
        worst = max(worst, float(np.max(qc - ctl.q_max)), float(np.max(ctl.q_min - qc)),
                    float(np.max(np.abs(r.dq) - ctl.v_max)))
        q = r.q
    assert r.position_error < 1e-3 and r.rotation_error < 1e-2
    assert worst <= 1e-6
    assert r.info["qp_status"] == "solved"


def test_solve_to_reports_done_with_the_remaining_distance():
    robot, arm, ctl = _panda()
    q0 = _home(robot, ctl)
    q_goal = q0.copy()
    q_goal[ctl._iq] += 0.3
    p, _ = robot.frame_pose(q_goal, arm.hand_frame)
    out = ctl.solve_to(Targets(hand_position=p), q0)
    assert out.status is Status.DONE
    assert out.remaining < 1e-3
    assert out.steps < 200


@pytest.mark.parametrize("backend", ["daqp", "proxqp"])
def test_other_backends_by_name_reach_the_same_point(backend):
    robot, arm, ctl = _panda(qp_backend=backend)
    q0 = _home(robot, ctl)
    q_goal = q0.copy()
    q_goal[ctl._iq] -= 0.25
    p, _ = robot.frame_pose(q_goal, arm.hand_frame)
    out = ctl.solve_to(Targets(hand_position=p), q0)
    assert out.status is Status.DONE


def test_start_outside_the_limits_is_brought_back_at_bounded_speed():
    robot, arm, ctl = _panda()
    q = _home(robot, ctl)
    q[1] = ctl.q_max[1] + 0.5  # as after a bad calibration
    q[3] = ctl.q_min[3] - 0.2
    target = Targets(hand_position=robot.frame_pose(_home(robot, ctl), arm.hand_frame)[0])
    for _ in range(100):
        r = ctl.step(q, target, 0.01)
        assert np.all(np.abs(r.dq) <= ctl.v_max + 1e-9)
        q = r.q
    qc = q[ctl._iq]
    assert np.all(qc >= ctl.q_min - 1e-9) and np.all(qc <= ctl.q_max + 1e-9)


def test_start_outside_the_limits_is_refused_when_configured():
    robot, arm, ctl = _panda(outside_limits="refuse")
    q = _home(robot, ctl)
    q[1] = ctl.q_max[1] + 0.5
    with pytest.raises(ControlError, match="panda_joint2 .* not in"):
        ctl.step(q, Targets(hand_position=np.array([0.4, 0.0, 0.4])), 0.01)


def test_bad_inputs_raise_control_errors():
    robot, arm, ctl = _panda()
    q = _home(robot, ctl)
    with pytest.raises(ControlError, match="finite"):
        ctl.step(np.full_like(q, np.nan), Targets(hand_position=np.zeros(3)), 0.01)
    with pytest.raises(ControlError, match="shape"):
        ctl.step(q, Targets(hand_position=np.zeros(2)), 0.01)
    with pytest.raises(ControlError, match="dt"):
        ctl.step(q, Targets(hand_position=np.zeros(3)), 0.0)
    with pytest.raises(ControlError, match="eye frame"):
        ctl.step(q, Targets(gaze_point=np.zeros(3)), 0.01)
    with pytest.raises(ControlError, match="no joint"):
        QPController(robot, ["elbow"], arm.hand_frame)
    with pytest.raises(SeriateError, match="no frame"):
        QPController(robot, arm.joints, "wrist")


def test_a_solver_failure_becomes_a_control_error():
    robot, arm, ctl = _panda(osqp_max_iter=10, active_set_iterations=0)  # every step through the backend
    q = _home(robot, ctl)

    class Broken:
        status = "primal infeasible"
        solved = False

        def solve(self, H, c, lb, ub):
            return np.full(len(c), 1.0)  # far outside the box: a misbehaving solver

    ctl.backend = Broken()
    with pytest.raises(ControlError, match="outside the joint limits"):
        ctl.step(q, Targets(hand_position=np.array([0.4, 0.0, 0.4])), 0.01)


def test_a_fresh_targets_object_per_step_gives_the_same_motion():
    # motion primitives build a new Targets at every tick: the adaptive damping must not reset
    robot, arm = load_reference_arm("so_arm")
    ctl_a = QPController(robot, arm.joints, arm.hand_frame)
    ctl_b = QPController(robot, arm.joints, arm.hand_frame)
    q0 = _home(robot, ctl_a)
    rng = np.random.default_rng(1)
    for _ in range(187):  # target 186 of the seeded sequence ends at a singular local minimum
        q_goal = q0.copy()
        q_goal[ctl_a._iq] = rng.uniform(ctl_a.q_min, ctl_a.q_max)
    p, _ = robot.frame_pose(q_goal, arm.hand_frame)
    same = Targets(hand_position=p)
    qa = qb = q0
    kappas = []
    for _ in range(400):
        ra = ctl_a.step(qa, same, 0.01)
        rb = ctl_b.step(qb, Targets(hand_position=p.copy()), 0.01)
        qa, qb = ra.q, rb.q
        kappas.append(rb.info["kappa"])
    assert np.array_equal(qa, qb)
    assert max(kappas) > 1.0  # the overshoot was damped
    assert np.max(np.abs(rb.dq)) < 1e-3  # and it settled instead of oscillating at full speed


def _random_box_qp(rng, n):
    A = rng.normal(size=(n + 2, n))
    H = A.T @ A + 1e-3 * np.eye(n)
    c = rng.normal(size=n)
    lb, ub = -rng.uniform(0.01, 0.5, n), rng.uniform(0.01, 0.5, n)
    return H, c, lb, ub


def test_the_active_set_solve_is_the_qp_optimum():
    from seriate.control.box_qp import ActiveSetSolver
    from seriate.control.osqp_workspace import OSQPWorkspace

    rng = np.random.default_rng(4)
    n = 7
    fast, osqp_ws = ActiveSetSolver(n, max_iter=50), OSQPWorkspace(n, eps=1e-10, max_iter=20000)
    settled = 0
    for _ in range(300):
        H, c, lb, ub = _random_box_qp(rng, n)
        x = fast.solve(H, c, lb, ub)
        if x is None:
            continue
        settled += 1
        x = np.clip(x, lb, ub)
        g = H @ x + c  # KKT: zero gradient on free variables, pushing outwards on held ones
        at_lb, at_ub = x <= lb + 1e-9, x >= ub - 1e-9
        free = ~(at_lb | at_ub)
        assert np.all(np.abs(g[free]) < 1e-8) and np.all(g[at_lb] > -1e-8) and np.all(g[at_ub] < 1e-8)
        assert np.max(np.abs(x - osqp_ws.solve(H, c, lb, ub))) < 1e-5
    assert settled >= 280  # a cold start on unrelated problems; between IK steps it is warm


def test_an_unsettled_active_set_hands_over_to_osqp():
    from seriate.control.box_qp import ActiveSetSolver

    rng = np.random.default_rng(5)
    fast = ActiveSetSolver(7, max_iter=1)
    misses = sum(fast.solve(*_random_box_qp(rng, 7)) is None for _ in range(50))
    assert misses > 0 and fast.side == [0] * 7  # a fresh guess after a miss
    robot, arm, ctl = _panda(active_set_iterations=1)
    q0 = _home(robot, ctl)
    q_goal = q0.copy()
    q_goal[ctl._iq] += np.array([0.4, -0.3, 0.2, -0.5, 0.3, 0.4, -0.2])
    p, R = robot.frame_pose(q_goal, arm.hand_frame)
    out = ctl.solve_to(Targets(hand_position=p, hand_rotation=R), q0)
    assert out.status is Status.DONE and ctl.backend_steps > 0


def test_the_active_set_step_is_at_least_as_good_as_osqps():
    from seriate.control.osqp_workspace import OSQPWorkspace

    robot, arm, ctl = _panda()
    ws = OSQPWorkspace(ctl.n, eps=1e-8)
    q = _home(robot, ctl)
    q_goal = q.copy()
    q_goal[ctl._iq] += np.array([-0.5, 0.4, -0.3, 0.6, -0.2, 0.5, 0.3])
    p, R = robot.frame_pose(q_goal, arm.hand_frame)
    targets = Targets(hand_position=p, hand_rotation=R)
    for _ in range(120):
        r = ctl.step(q, targets, 0.01)
        H, c, lb, ub = ctl.last_qp()  # this step's QP
        x = r.dq * 0.01
        x_osqp = np.clip(ws.solve(H, c, lb, ub), lb, ub)
        f = lambda z: 0.5 * z @ H @ z + c @ z  # noqa: E731
        assert f(x) <= f(x_osqp) + 1e-12 * (1.0 + abs(f(x_osqp)))
        q = r.q
    assert r.position_error < 1e-3 and ctl.backend_steps < 10  # OSQP only for a few steps
