"""Acceptance: the gaze task turns both eyes' optical axes (+X of the eye frames) onto a point,
using the head and eye joints; and gaze and reach together on one controller."""

from __future__ import annotations

import numpy as np
import pytest

from seriate.control.base import Targets
from seriate.control.convergence import Status
from seriate.control.qp import QPController
from seriate.control.robot_model import RobotModel
from seriate.paths import urdf_dir
from seriate.robots import (
    ARM_JOINTS, CARETAKER_FILE, CHILD_FILE, EYE_JOINTS, EYE_LINK, HEAD_JOINTS, PALM_LINK, TRUNK_JOINTS,
)

DT = 0.01  # [s]
GAZE_JOINTS = HEAD_JOINTS + EYE_JOINTS["left"] + EYE_JOINTS["right"]
EYES = (EYE_LINK["left"], EYE_LINK["right"])


def axis_angle_to(robot, q, eye, point) -> float:
    """Angle [rad] between the eye's optical axis (+X) and the direction to ``point``."""
    o, R = robot.frame_pose(q, eye)
    d = (point - o) / np.linalg.norm(point - o)
    return float(np.arccos(np.clip(R[:, 0] @ d, -1.0, 1.0)))


@pytest.mark.parametrize("urdf", [CARETAKER_FILE, CHILD_FILE])
def test_gaze_points_the_optical_axes_at_the_point(urdf):
    robot = RobotModel.from_urdf(urdf_dir() / urdf)
    ctl = QPController(robot, GAZE_JOINTS, eye_frames=EYES)
    q0 = np.clip(np.zeros(robot.model.nq), robot.q_min, robot.q_max)
    centre = 0.5 * (robot.frame_pose(q0, EYES[0])[0] + robot.frame_pose(q0, EYES[1])[0])
    rng = np.random.default_rng(3)
    for _ in range(100):
        yaw, pitch = rng.uniform(-0.8, 0.8), rng.uniform(-0.5, 0.5)  # [rad] around straight ahead
        dist = rng.uniform(0.4, 1.5)  # [m]
        point = centre + dist * np.array([np.cos(pitch) * np.cos(yaw), np.cos(pitch) * np.sin(yaw), np.sin(pitch)])
        out = ctl.solve_to(Targets(gaze_point=point), q0, max_steps=200)
        assert out.status is Status.DONE, out
        for eye in EYES:
            assert axis_angle_to(robot, out.q, eye, point) < 1e-2  # [rad], independent check


def test_gaze_and_reach_together_on_one_controller():
    robot = RobotModel.from_urdf(urdf_dir() / CARETAKER_FILE)
    joints = TRUNK_JOINTS + ARM_JOINTS["left"] + GAZE_JOINTS
    ctl = QPController(robot, joints, hand_frame=PALM_LINK["left"], eye_frames=EYES)
    q0 = np.clip(np.zeros(robot.model.nq), robot.q_min, robot.q_max)
    q0[ctl._iq] = ctl.q_posture
    goal = q0.copy()
    goal[ctl._iq[3:10]] += 0.3  # move the left arm only
    p, _ = robot.frame_pose(goal, PALM_LINK["left"])
    out = ctl.solve_to(Targets(hand_position=p, gaze_point=p), q0, max_steps=300)
    assert out.status is Status.DONE, out
    assert out.remaining < 1e-3
    for eye in EYES:  # the eyes look at the hand's target
        assert axis_angle_to(robot, out.q, eye, p) < 1e-2


def test_gaze_at_a_point_behind_the_head_turns_towards_it():
    robot = RobotModel.from_urdf(urdf_dir() / CARETAKER_FILE)
    ctl = QPController(robot, GAZE_JOINTS, eye_frames=EYES)
    q0 = np.clip(np.zeros(robot.model.nq), robot.q_min, robot.q_max)
    point = robot.frame_pose(q0, EYES[0])[0] + np.array([-1.0, 0.05, 0.0])  # straight behind
    before = axis_angle_to(robot, q0, EYES[0], point)
    out = ctl.solve_to(Targets(gaze_point=point), q0, max_steps=400)
    assert axis_angle_to(robot, out.q, EYES[0], point) < before - 1.0  # turned by more than 1 rad
    assert out.status in (Status.DONE, Status.UNREACHABLE)


def _tilt(robot, q, eye) -> float:
    """[rad] the image horizontal's (-Y of the eye frame) angle to the world's horizontal plane."""
    return float(np.arcsin(np.clip(robot.frame_pose(q, eye)[1][2, 1], -1.0, 1.0)))


def test_the_horizon_task_keeps_the_image_level_while_gazing():
    """horizon_cost: the roll about the optical axis the gaze leaves free levels each eye's image
    (tasks.horizon_task); its Jacobian matches a finite difference; off, the tilt is left as it was."""
    import pinocchio as pin

    from seriate.control.config import ControlConfig
    from seriate.control.tasks import horizon_task

    rng = np.random.default_rng(0)
    R, J6, dq = pin.exp3(rng.normal(size=3)), rng.normal(size=(6, 5)), 1e-6 * rng.normal(size=5)
    e, J, tilt = horizon_task(R, J6)
    assert e[0] == pytest.approx(-R[2, 1]) and tilt == pytest.approx(np.arcsin(R[2, 1]))
    assert (J @ dq)[0] == pytest.approx((pin.exp3(J6[3:] @ dq) @ R)[2, 1] - R[2, 1], rel=1e-4)

    robot = RobotModel.from_urdf(urdf_dir() / CHILD_FILE)
    q0 = np.clip(np.zeros(robot.model.nq), robot.q_min, robot.q_max)
    q0[robot.model.joints[robot.model.getJointId("torso_roll")].idx_q] = 0.3  # [rad] leaning (not controlled)
    centre = 0.5 * (robot.frame_pose(q0, EYES[0])[0] + robot.frame_pose(q0, EYES[1])[0])
    point = centre + np.array([0.4, 0.15, -0.35])  # down on the table, to the side
    level = QPController(robot, GAZE_JOINTS, eye_frames=EYES, config=ControlConfig(horizon_cost=0.2))
    free = QPController(robot, GAZE_JOINTS, eye_frames=EYES)  # the default: off
    q_level, q_free = q0.copy(), q0.copy()
    for _ in range(300):
        q_level = level.step(q_level, Targets(gaze_point=point), DT).q
        q_free = free.step(q_free, Targets(gaze_point=point), DT).q
    for eye in EYES:
        assert axis_angle_to(robot, q_level, eye, point) < 1e-2  # the gaze is still on the point
        assert abs(_tilt(robot, q_level, eye)) < np.radians(2.0)
        assert abs(_tilt(robot, q_free, eye)) > np.radians(10.0)  # the image tilts with the torso
