"""Acceptance: an unreachable target. The hand settles at the closest reachable point (checked
against a brute-force search), the joints stop (mean speed over the last 100 of 1000 steps below
1e-3 rad/s), and the status says unreachable with the remaining distance. The reach is planned
first (QPController.plan): its global IK finds no configuration within the limits that reaches
the target; the steps head for the closest point it found when the plain reach would stop
farther (the caretaker's target here), else they are those of the plain controller."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import minimize

from seriate.control.base import Targets
from seriate.control.convergence import ConvergenceMonitor, Status
from seriate.control.osqp_workspace import OSQPWorkspace
from seriate.control.qp import QPController
from seriate.control.qpsolvers_backend import QpsolversBackend
from seriate.errors import ControlError

from test_qp_ik_reach import home, robot_under_test

DT = 0.01  # [s]


def closest_reachable(robot, hand, ctl, q_home, target, rng) -> float:
    """Brute force: the smallest distance [m] from the hand to ``target`` over the joint box."""
    iq = ctl._iq

    def dist(qc):
        q = q_home.copy()
        q[iq] = qc
        return float(np.linalg.norm(robot.frame_pose(q, hand)[0] - target))

    samples = rng.uniform(ctl.q_min, ctl.q_max, size=(4000, len(iq)))
    d = np.array([dist(s) for s in samples])
    best = float(d.min())
    for start in samples[np.argsort(d)[:4]]:
        res = minimize(dist, start, method="L-BFGS-B", bounds=list(zip(ctl.q_min, ctl.q_max)))
        best = min(best, float(res.fun))
    return best


@pytest.mark.parametrize(
    "name,target",
    [
        ("panda", [1.6, 0.4, 0.6]),
        ("panda", [-0.3, -1.2, 1.4]),
        ("robota", [0.0, 0.9, 0.3]),
        ("caretaker", [1.5, 1.2, 0.8]),
    ],
)
def test_unreachable_target_settles_at_the_closest_point(name, target):
    robot, hand, joints = robot_under_test(name)
    ctl = QPController(robot, joints, hand)
    q0 = home(robot, ctl)
    target = np.asarray(target, dtype=float)
    targets = Targets(hand_position=target)
    plan = ctl.plan(q0, targets, DT, 1000)  # the global IK finds no configuration that reaches it
    assert not plan.direct and plan.solutions == 0
    # no reference, or the closest point the search found, when the plain reach stops farther
    assert (plan.q_ref is None) == (ctl.posture_reference is None)
    if plan.q_ref is not None:
        assert np.all(plan.q_ref >= ctl.q_min) and np.all(plan.q_ref <= ctl.q_max)
    mon = ConvergenceMonitor.from_config(ctl.cfg, max_steps=1000)
    q, first, speeds = q0, None, []
    for _ in range(1000):
        r = ctl.step(q, targets, DT)
        q = r.q
        speeds.append(float(np.mean(np.abs(r.dq))))
        out = mon.update(r)
        first = first or out
    final = float(np.linalg.norm(robot.frame_pose(q, hand)[0] - target))
    assert np.mean(speeds[-100:]) < 1e-3  # [rad/s]: it stopped, no oscillation
    assert first is not None and first.status is Status.UNREACHABLE
    assert abs(first.remaining - final) < 1e-3  # the reported distance is the one it ends at
    best = closest_reachable(robot, hand, ctl, q0, target, np.random.default_rng(0))
    assert final > 0.05  # really out of reach
    # a local method ends at a local optimum of the distance: within 2 mm of the brute-force best
    assert final <= best + 2e-3, f"ended {final:.4f} m away, closest reachable {best:.4f} m"
    if plan.q_ref is not None:  # the posture reference's pull shares the optimum: no KKT check
        return
    # and it is one: no joint that is free to move could bring the hand closer (KKT conditions)
    p, _ = robot.frame_pose(q, hand)
    J = ctl._kinematics(q)[0][2][:3]
    g = J.T @ (target - p)  # [m^2]: the joints' directions of approach
    qc = q[ctl._iq]
    tol = 1e-3 * final
    at_min, at_max = qc - ctl.q_min < 1e-3, ctl.q_max - qc < 1e-3
    free = ~(at_min | at_max)
    assert np.all(np.abs(g[free]) < tol) and np.all(g[at_min] < tol) and np.all(g[at_max] > -tol), g


def test_solve_to_reports_unreachable_with_the_remaining_distance():
    robot, hand, joints = robot_under_test("panda")
    ctl = QPController(robot, joints, hand)
    out = ctl.solve_to(Targets(hand_position=np.array([1.6, 0.4, 0.6])), home(robot, ctl), max_steps=1000)
    assert out.status is Status.UNREACHABLE
    assert out.remaining > 0.05 and "unreachable" in str(out) and "mm from its target" in str(out)


def test_solve_to_times_out_when_the_steps_run_out():
    robot, hand, joints = robot_under_test("panda")
    ctl = QPController(robot, joints, hand)
    q0 = home(robot, ctl)
    far = q0.copy()
    far[ctl._iq] = ctl.q_min + 0.1
    out = ctl.solve_to(Targets(hand_position=robot.frame_pose(far, hand)[0]), q0, max_steps=5)
    assert out.status is Status.TIMED_OUT and out.steps == 5


@pytest.mark.parametrize("make", [lambda: OSQPWorkspace(3), lambda: QpsolversBackend("daqp", 3)])
def test_solver_failures_are_control_errors_with_the_solver_status(make):
    backend = make()
    lb, ub = np.array([0.1, 0.0, 0.0]), np.array([-0.1, 1.0, 1.0])  # infeasible box
    with pytest.raises(ControlError, match="infeasible|no solution|rejected"):
        backend.solve(np.eye(3), np.ones(3), lb, ub)


def test_unknown_backend_is_refused_clearly():
    with pytest.raises(ControlError, match="not installed"):
        QpsolversBackend("gurobi", 3)
