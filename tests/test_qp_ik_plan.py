"""QPController.plan: the global IK before a reach (no motion), and what it leaves unchanged.

A target the plain descent reaches gets no posture reference and bit-identical steps; a target
it misses (so_arm: sampled beyond the reach of the descent from home, which ends against the
elbow's limit) gets a reference inside the limits, deterministically, and is then reached; new
targets clear the reference; starts outside the limits are not planned (gaze and palm-axis
targets are: tests/test_qp_ik_plan_tasks.py).
"""

from __future__ import annotations

import numpy as np

from seriate.control.base import Targets
from seriate.control.convergence import ConvergenceMonitor, Status
from seriate.control.qp import QPController
from seriate.robots import EYE_JOINTS, EYE_LINK, HEAD_JOINTS

from test_qp_ik_reach import DT, MAX_STEPS, home, robot_under_test

# so_arm configuration (shoulder_pan ... wrist_roll) [rad] whose hand position the plain descent
# from home misses (target 51 of the reach test's seed 1)
SO_ARM_HARD = np.array([-0.439, -1.676, -1.413, -0.94, -0.428])


def reach(ctl, q, targets):
    mon = ConvergenceMonitor.from_config(ctl.cfg, MAX_STEPS)
    steps = []
    while True:
        r = ctl.step(q, targets, DT)
        steps.append(r.q)
        q = r.q
        out = mon.update(r)
        if out is not None:
            return out, np.array(steps)


def so_arm():
    robot, hand, joints = robot_under_test("so_arm")
    ctl = QPController(robot, joints, hand)
    q0 = home(robot, ctl)
    goal = q0.copy()
    goal[ctl._iq] = SO_ARM_HARD
    return robot, hand, ctl, q0, Targets(hand_position=robot.frame_pose(goal, hand)[0])


def test_a_missed_target_gets_a_reference_on_another_branch_and_is_reached():
    robot, hand, ctl, q0, targets = so_arm()
    plain, _ = reach(QPController(robot, ctl.controlled_joints, hand), q0, targets)
    assert plain.status is not Status.DONE and plain.remaining > 1e-3  # the plain descent misses
    plan = ctl.plan(q0, targets, DT, MAX_STEPS)
    assert not plan.direct and plan.solutions >= 1 and plan.simulations >= 2
    assert plan.remaining <= 1e-3 and plan.seconds > 0.0
    q_ref = plan.q_ref
    assert np.all(q_ref >= ctl.q_min) and np.all(q_ref <= ctl.q_max)
    q = q0.copy()
    q[ctl._iq] = q_ref
    assert np.linalg.norm(robot.frame_pose(q, hand)[0] - targets.hand_position) <= 1e-3
    np.testing.assert_array_equal(ctl.posture_reference, q_ref)
    out, steps = reach(ctl, q0, targets)
    assert out.status is Status.DONE and out.remaining <= 1e-3 and out.steps <= MAX_STEPS
    qc = steps[:, ctl._iq]
    assert np.all(qc >= ctl.q_min - 1e-6) and np.all(qc <= ctl.q_max + 1e-6)
    # deterministic: a second plan, on a fresh controller too, chooses the same configuration
    np.testing.assert_array_equal(ctl.plan(q0, targets, DT, MAX_STEPS).q_ref, q_ref)
    other = QPController(robot, ctl.controlled_joints, hand)
    np.testing.assert_array_equal(other.plan(q0, targets, DT, MAX_STEPS).q_ref, q_ref)


def test_a_target_the_descent_reaches_is_stepped_exactly_as_without_a_plan():
    robot, hand, ctl, q0, _ = so_arm()
    goal = q0.copy()
    goal[ctl._iq] = ctl.q_posture + 0.3
    targets = Targets(hand_position=robot.frame_pose(goal, hand)[0])
    plan = ctl.plan(q0, targets, DT, MAX_STEPS)
    assert plan.direct and plan.q_ref is None and ctl.posture_reference is None and plan.solutions == 0
    out, steps = reach(ctl, q0, targets)
    plain, plain_steps = reach(QPController(robot, ctl.controlled_joints, hand), q0, targets)
    assert out.status is Status.DONE and out.steps == plain.steps
    np.testing.assert_array_equal(steps, plain_steps)


def test_new_targets_clear_the_reference():
    robot, hand, ctl, q0, targets = so_arm()
    assert ctl.plan(q0, targets, DT, MAX_STEPS).q_ref is not None
    ctl.step(q0, targets, DT)
    assert ctl.posture_reference is not None  # kept while the targets are the planned ones
    other = Targets(hand_position=targets.hand_position + 0.01)
    r = ctl.step(q0, other, DT)
    assert ctl.posture_reference is None
    plain = QPController(robot, ctl.controlled_joints, hand).step(q0, other, DT)
    np.testing.assert_array_equal(r.q, plain.q)


def test_no_plan_from_outside_the_limits():
    robot, hand, ctl, q0, targets = so_arm()
    bad = q0.copy()
    bad[ctl._iq[0]] = ctl.q_max[0] + 0.2
    assert ctl.plan(bad, targets) is None and ctl.posture_reference is None
    out = ctl.solve_to(targets, bad, max_steps=MAX_STEPS)  # brought back inside as before
    qc = out.q[ctl._iq]
    assert np.all(qc <= ctl.q_max + 1e-6)


def test_a_gaze_target_the_descent_reaches_is_planned_direct():
    humanoid, palm, joints = robot_under_test("caretaker")
    gaze = QPController(humanoid, joints + HEAD_JOINTS + EYE_JOINTS["left"], palm, EYE_LINK["left"])
    t = Targets(hand_position=np.array([0.3, 0.2, 0.4]), gaze_point=np.array([0.5, 0.0, 0.3]))
    plan = gaze.plan(home(humanoid, gaze), t)
    assert plan is not None and plan.direct and gaze.posture_reference is None
