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
