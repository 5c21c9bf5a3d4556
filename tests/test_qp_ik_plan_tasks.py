"""QPController.plan for targets with a gaze and a palm-axis task, through a primitive's path.

The child's right hand comes up from its lap to the ready point (5-cup seed 314 of
benchmarks/child_solver.py, replayed from its recorded start: the trunk yawed by the left
hand's ready reach before it). Its minimum-jerk segment, stepped by the QP with the palm facing
down (palm axis), both eyes on a point and the horizon task (the child's costs), stalls ~0.2 m
short with the shoulder, elbow and wrist on their limits; planned first, through the same path,
it heads for another branch and gets there. The gaze stays the gaze task's: the plan searches
and pulls only the joints that move the hand.
"""

from __future__ import annotations

import math

import numpy as np

from seriate.control.base import Targets
from seriate.control.config import ControlConfig
from seriate.control.primitives import min_jerk
from seriate.control.qp import QPController
from seriate.control.robot_model import RobotModel
from seriate.paths import urdf_dir
from seriate.robots import ARM_JOINTS, CHILD_FILE, EYE_JOINTS, EYE_LINK, HEAD_JOINTS, PALM_LINK, TRUNK_JOINTS

DT = 1.0 / 60.0  # [s] the child's control step
SEGMENT = 84  # control steps of the 1.4 s segment
WAIT = 60  # steps of the final target after it (the primitive waits up to 1 s)
JOINTS = TRUNK_JOINTS + ARM_JOINTS["right"] + HEAD_JOINTS + EYE_JOINTS["left"] + EYE_JOINTS["right"]
# [rad] the recorded start of the controlled joints (trunk, right arm, neck, eyes) ...
START = [-0.7999, 0.0246, 0.4573, 0.0, 0.0, 0.0, 0.0, 0.0, -0.0002, 0.0,
         1.2991, 0.4607, -0.1357, -0.3279, 0.5884, -0.2424, 0.6]
# ... and of the others: the seated legs and the left arm up at its ready point
OTHERS = {"left_hip_pitch": -1.5, "left_knee": 1.5, "right_hip_pitch": -1.5, "right_knee": 1.5,
          "left_shoulder_pitch": -0.441, "left_shoulder_roll": 0.746, "left_shoulder_yaw": -0.158,
          "left_elbow": -0.031, "left_wrist_yaw": -0.159, "left_wrist_pitch": 0.255, "left_wrist_roll": 0.312}
GOAL = np.array([0.32, -0.15, 0.22])  # [m] base frame, the ready point
GAZE = np.array([0.38036166, 0.04083445, 0.09])  # [m] base frame
DOWN = np.array([0.0, 0.0, -1.0])  # the palm's axis


def child():
    robot = RobotModel.from_urdf(urdf_dir() / CHILD_FILE)
    cfg = ControlConfig(orientation_cost=3.0, horizon_cost=0.2)  # the child's (imitation config)
    ctl = QPController(robot, JOINTS, PALM_LINK["right"], (EYE_LINK["left"], EYE_LINK["right"]), cfg)
    q0 = np.zeros(robot.model.nq)
    names = robot.joint_names
    for name, v in OTHERS.items():
        q0[robot.model.joints[robot.model.getJointId(name)].idx_q] = v
    q0[ctl._iq] = START
    assert names  # the model's joints are named
    return robot, ctl, q0


def segment(robot, q0, gaze=GAZE, axis=DOWN):
    p0 = robot.frame_pose(q0, PALM_LINK["right"])[0]
    return [Targets(hand_position=p0 + min_jerk(i / SEGMENT) * (GOAL - p0), gaze_point=gaze, hand_axis=axis)
            for i in range(1, SEGMENT + 1)]


def run(ctl, q0, path):
    """The primitive's steps: the segment, then its final target; the posture task at the
    current joints each step (as MotorServo sets it). Returns the last StepResult."""
    q = q0
    for t in path + [path[-1]] * WAIT:
        ctl.q_posture = q[ctl._iq]
        r = ctl.step(q, t, DT)
        q = r.q
    return r


def test_a_reach_with_gaze_and_palm_axis_that_stalls_gets_a_branch_and_gets_there():
    robot, ctl, q0 = child()
    path = segment(robot, q0)
    plain = run(QPController(robot, JOINTS, ctl.hand_frame, ctl.eye_frames, ctl.cfg), q0, path)
    assert plain.position_error > 0.1  # stalls ~0.2 m short, joints on their limits
    ctl.q_posture = q0[ctl._iq]
    plan = ctl.plan(q0, path[-1], DT, None, path[:-1])
    assert plan is not None and not plan.direct and plan.solutions >= 1
    assert plan.remaining <= ctl.cfg.position_tolerance
    ref = plan.q_ref
    assert np.all(ref >= ctl.q_min) and np.all(ref <= ctl.q_max)
    # the search moved only the hand's joints: the neck and eyes keep their start
    head = [ctl.controlled_joints.index(j) for j in HEAD_JOINTS + EYE_JOINTS["left"] + EYE_JOINTS["right"]]
    np.testing.assert_array_equal(ref[head], np.array(START)[head])
    q = q0.copy()
    q[ctl._iq] = ref
    p, R = robot.frame_pose(q, PALM_LINK["right"])
    assert np.linalg.norm(p - GOAL) <= ctl.cfg.position_tolerance
    assert math.acos(min(1.0, float(R[:, 0] @ DOWN))) <= ctl.cfg.rotation_tolerance
    r = run(ctl, q0, path)  # the reference is kept along the path (a motion's) until the next plan
    np.testing.assert_array_equal(ctl.posture_reference, ref)
    assert r.position_error <= ctl.cfg.position_tolerance
    assert r.rotation_error <= ctl.cfg.rotation_tolerance and r.gaze_error <= 0.02
    # deterministic, on a fresh controller too
    other = QPController(robot, JOINTS, ctl.hand_frame, ctl.eye_frames, ctl.cfg)
    other.q_posture = q0[ctl._iq]
    np.testing.assert_array_equal(other.plan(q0, path[-1], DT, None, path[:-1]).q_ref, ref)
    # the next plan clears the motion's reference
    ctl.plan(q0, Targets(hand_position=path[0].hand_position, gaze_point=GAZE, hand_axis=DOWN), DT)
    assert ctl.posture_reference is None


def test_a_motion_the_descent_completes_is_stepped_exactly_as_without_a_plan():
    robot, ctl, q0 = child()
    plain = QPController(robot, JOINTS, ctl.hand_frame, ctl.eye_frames, ctl.cfg)
    path = segment(robot, q0)
    for c in (ctl, plain):  # both up to the ready point on the planned branch (same history)
        c.q_posture = q0[ctl._iq]
        c.plan(q0, path[-1], DT, None, path[:-1])
        q1 = run(c, q0, path).q
    plain.clear_plan()
    assert plain.posture_reference is None
    # from there a short move the plain steps complete: planned direct, stepped bit for bit as without
    back = [Targets(hand_position=GOAL + min_jerk(i / SEGMENT) * np.array([0.0, 0.05, 0.03]), gaze_point=GAZE,
                    hand_axis=DOWN) for i in range(1, SEGMENT + 1)]
    ctl.q_posture = q1[ctl._iq]
    plan = ctl.plan(q1, back[-1], DT, None, back[:-1])
    assert plan.direct and plan.q_ref is None and ctl.posture_reference is None
    r = run(ctl, q1, back)
    np.testing.assert_array_equal(r.q, run(plain, q1, back).q)
    assert r.position_error <= ctl.cfg.position_tolerance
