"""The controller on robots a user brings (issue 12): continuous joints (Kinova), a model built
in code or reduced (RobotModel.from_model), robots the other tests never used (ur5, Talos'
right arm, Baxter's left arm), bad rotations, configurations built in code, frame names, the
palm-axis task, and what an unreachable target ends as. A handful of targets each (cheap); the
200 + 50 target check per robot is benchmarks/unseen_robots.py."""

from __future__ import annotations

import dataclasses

import numpy as np
import pinocchio as pin
import pytest

from seriate.control.base import Targets
from seriate.control.config import ControlConfig
from seriate.control.convergence import Status
from seriate.control.dls import DLSSolver
from seriate.control.qp import QPController
from seriate.control.reference_robots import load_reference_arm
from seriate.control.robot_model import RobotModel
from seriate.errors import ConfigError, ControlError, ModelFileError

DT = 0.01  # [s]


def start(robot: RobotModel, ctl) -> np.ndarray:
    """Pinocchio's neutral configuration with the controlled joints at mid-range (angle 0 for a
    continuous joint)."""
    q = robot.neutral()
    ctl._coords.put(q, ctl.q_posture)
    return q


def random_targets(robot, ctl, arm, n, seed):
    rng = np.random.default_rng(seed)
    lo = np.maximum(ctl.q_min, -np.pi)
    hi = np.minimum(ctl.q_max, np.pi)
    q0 = start(robot, ctl)
    for _ in range(n):
        q = q0.copy()
        ctl._coords.put(q, rng.uniform(lo, hi))
        yield robot.frame_pose(q, arm.hand_frame)


def test_kinova_continuous_joints_reach_pose_targets_on_the_circle():
    robot, arm = load_reference_arm("kinova")
    assert robot.model.nq == robot.model.nv + 3  # three continuous joints: (cos, sin) each
    ctl = QPController(robot, arm.joints, arm.hand_frame)
    assert np.isinf(ctl.q_min[[0, 3, 5]]).all() and np.isfinite(ctl.q_min[[1, 2, 4]]).all()
    q0 = start(robot, ctl)
    for p, R in random_targets(robot, ctl, arm, 6, seed=0):
        out = ctl.solve_to(Targets(hand_position=p, hand_rotation=R), q0, max_steps=1500)  # 0.63 rad/s joints
        assert out.status is Status.DONE, out
        cs = out.q[ctl._coords.idx_q[[0, 3, 5]]], out.q[ctl._coords.idx_q[[0, 3, 5]] + 1]
        assert np.allclose(cs[0] ** 2 + cs[1] ** 2, 1.0, atol=1e-12)  # still on the circle
        x = ctl._coords.get(out.q)
        assert np.all(x[[1, 2, 4]] >= ctl.q_min[[1, 2, 4]] - 1e-9) and np.all(x[[1, 2, 4]] <= ctl.q_max[[1, 2, 4]] + 1e-9)


def test_a_continuous_joint_turns_through_pi():
    robot, arm = load_reference_arm("kinova")
    ctl = QPController(robot, arm.joints, arm.hand_frame, config=ControlConfig(global_ik=False))
    q0 = start(robot, ctl)
    x = ctl._coords.get(q0)
    x[0] = np.pi - 0.05  # the base joint just short of pi; the target just past it
    ctl._coords.put(q0, x)
    goal = q0.copy()
    x[0] = -np.pi + 0.05
    ctl._coords.put(goal, x)
    p, R = robot.frame_pose(goal, arm.hand_frame)
    out = ctl.solve_to(Targets(hand_position=p, hand_rotation=R), q0)
    assert out.status is Status.DONE and out.steps < 60  # 0.1 rad the short way, not 6.18 round


def test_dls_refuses_continuous_joints_clearly():
    robot, arm = load_reference_arm("kinova")
    with pytest.raises(ControlError, match="continuous joint"):
        DLSSolver(robot, arm.joints, arm.hand_frame)


def test_from_model_takes_a_reduced_model():
    robot, arm = load_reference_arm("panda")
    fingers = [robot.model.getJointId(n) for n in ("panda_finger_joint1", "panda_finger_joint2")]
    reduced = pin.buildReducedModel(robot.model, fingers, pin.neutral(robot.model))
    r = RobotModel.from_model(reduced, name="panda without fingers")
    assert r.model.nq == 7 and r.urdf_path is None
    ctl = QPController(r, arm.joints, arm.hand_frame)
    q0 = start(r, ctl)
    q_goal = q0 + np.array([0.3, -0.2, 0.2, -0.4, 0.2, 0.3, -0.2])
    p, R = r.frame_pose(q_goal, arm.hand_frame)
    assert ctl.solve_to(Targets(hand_position=p, hand_rotation=R), q0).status is Status.DONE
    with pytest.raises(ControlError, match="panda without fingers has no joint 'nope'"):
        QPController(r, ["nope"], arm.hand_frame)
    with pytest.raises(ControlError, match="needs a pinocchio.Model"):
        RobotModel.from_model("panda.urdf")


def test_from_model_takes_a_model_built_in_code():
    model = pin.Model()
    j1 = model.addJoint(0, pin.JointModelRZ(), pin.SE3.Identity(), "j1")
    j2 = model.addJoint(j1, pin.JointModelRY(), pin.SE3(np.eye(3), np.array([0.0, 0.0, 0.3])), "j2")
    j3 = model.addJoint(j2, pin.JointModelRY(), pin.SE3(np.eye(3), np.array([0.0, 0.0, 0.3])), "j3")
    model.addFrame(pin.Frame("tip", j3, 0, pin.SE3(np.eye(3), np.array([0.0, 0.0, 0.25])), pin.FrameType.OP_FRAME))
    model.lowerPositionLimit[:] = -2.0
    model.upperPositionLimit[:] = 2.0
    model.velocityLimit[:] = 2.0
    r = RobotModel.from_model(model, name="three-link arm")
    ctl = QPController(r, ["j1", "j2", "j3"], "tip")
    goal = np.array([0.4, 0.5, 0.9])
    q_goal = goal.copy()
    p, _ = r.frame_pose(q_goal, "tip")
    out = ctl.solve_to(Targets(hand_position=p), np.array([0.0, 0.2, 0.2]))
    assert out.status is Status.DONE and out.remaining < 1e-3


@pytest.mark.parametrize("bad", [2.0 * np.eye(3), -np.eye(3), np.random.default_rng(0).normal(size=(3, 3)),
                                 np.diag([1.0, 1.0, -1.0])])
@pytest.mark.parametrize("solver", [QPController, DLSSolver])
def test_a_hand_rotation_that_is_not_a_rotation_is_refused(bad, solver):
    robot, arm = load_reference_arm("panda")
    ctl = solver(robot, arm.joints, arm.hand_frame)
    q0 = np.clip(np.zeros(robot.model.nq), robot.q_min, robot.q_max)
    p, _ = robot.frame_pose(q0, arm.hand_frame)
    with pytest.raises(ControlError, match="not a rotation matrix"):
        ctl.step(q0, Targets(hand_position=p, hand_rotation=bad), DT)


@pytest.mark.parametrize("field,value", [
    ("limit_gain", 2.0), ("limit_gain", 0.0), ("max_joint_speed", -1.0), ("position_cost", -1.0),
    ("task_gain", 5.0), ("lm_damping", -1.0), ("damping", -1.0), ("solver", "ik"), ("branch_budget", 0),
])
def test_a_config_built_in_code_is_range_checked(field, value):
    with pytest.raises(ConfigError, match=field):
        ControlConfig(**{field: value})
    with pytest.raises(ConfigError, match=field):
        dataclasses.replace(ControlConfig(), **{field: value})


def test_a_frame_name_error_lists_the_frames():
    robot, arm = load_reference_arm("panda")
    with pytest.raises(ModelFileError, match="no frame named 'panda_palm'; frames: .*panda_hand"):
        QPController(robot, arm.joints, "panda_palm")


@pytest.mark.parametrize("solver", [QPController, DLSSolver])
def test_the_palm_axis_task_leaves_the_turn_about_the_axis_free(solver):
    robot, arm = load_reference_arm("panda")
    ctl = solver(robot, arm.joints, arm.hand_frame)
    q = np.clip(np.zeros(robot.model.nq), robot.q_min, robot.q_max)
    q[ctl._iq] = ctl.q_posture
    p0, R0 = robot.frame_pose(q, arm.hand_frame)
    down = np.array([0.0, 0.0, -1.0])
    t = Targets(hand_position=p0 + np.array([0.1, 0.1, -0.1]), hand_axis=down)
    for _ in range(300):
        r = ctl.step(q, t, DT)
        q = r.q
    p, R = robot.frame_pose(q, arm.hand_frame)
    assert np.linalg.norm(p - t.hand_position) < 1e-3
    assert np.arccos(np.clip(R[:, 0] @ down, -1, 1)) < 1e-2 and r.rotation_error < 1e-2
    with pytest.raises(ControlError, match="not both"):
        ctl.step(q, Targets(hand_position=p, hand_rotation=R, hand_axis=down), DT)
    with pytest.raises(ControlError, match="unit vector"):
        ctl.step(q, Targets(hand_position=p, hand_axis=2 * down), DT)


@pytest.mark.parametrize("name", ["ur5", "talos_right_arm", "baxter_left_arm"])
def test_robots_the_tests_never_used_reach_pose_targets(name):
    robot, arm = load_reference_arm(name)
    ctl = QPController(robot, arm.joints, arm.hand_frame)
    q0 = start(robot, ctl)
    for p, R in random_targets(robot, ctl, arm, 5, seed=3):
        out = ctl.solve_to(Targets(hand_position=p, hand_rotation=R), q0, max_steps=600)
        assert out.status is Status.DONE, out


@pytest.mark.parametrize("name,target", [("ur5", [2.5, 1.0, 1.2]), ("baxter_left_arm", [0.5, 2.5, 1.0]),
                                         ("talos_right_arm", [-0.3, -1.5, 0.2])])
def test_an_unreachable_target_ends_at_the_closest_point_the_plan_found_and_says_so(name, target):
    """Far outside the arm's reach sphere the plan looks only for the closest point (a bounded
    search) and heads for it; the status is unreachable with the distance it ends at, which the
    plan's estimate of the closest point matches within 2 mm."""
    robot, arm = load_reference_arm(name)
    ctl = QPController(robot, arm.joints, arm.hand_frame)
    q0 = start(robot, ctl)
    t = np.array(target)
    out = ctl.solve_to(Targets(hand_position=t), q0, max_steps=2000)
    plan = ctl.last_plan
    assert out.status is Status.UNREACHABLE, out
    assert plan.solutions == 0 and plan.iterations <= 2000  # closest-point search only: n + 18 descents
    assert out.remaining <= plan.closest + 2e-3, (out.remaining, plan.closest)
    p, _ = robot.frame_pose(out.q, arm.hand_frame)
    assert abs(np.linalg.norm(p - t) - out.remaining) < 1e-9
    assert "closest point found" in str(out)
