"""Acceptance: random reachable targets on the project's robots and on robots no one here wrote.

Targets are forward kinematics of seeded random configurations within the joint limits; each
run starts from the home posture (middle of every controlled joint's range), steps at 10 ms and
must reach 1 mm within 200 steps, and no step may leave the joint position or velocity limits
of the URDF by more than 1e-6 rad. The caretaker, the child and the panda reach all 1000.

Each reach is planned first (QPController.plan, pure computation, no motion): the reach is
simulated on a scratch twin of the controller; when it would miss (a local minimum against a
joint limit: so_arm 27, Robota 24, iCub 1 of 1000 position targets; panda 46, caretaker 7, iCub 3
of 300 pose targets), a seeded multi-start global IK picks the nearest configuration in time at
the velocity limits that reaches the target, and the steps get a posture reference at it. Every
target is then reached, and the direct ones step exactly as without a plan.
"""

from __future__ import annotations

import numpy as np
import pytest

from seriate.control.base import Targets
from seriate.control.convergence import ConvergenceMonitor, Status
from seriate.control.qp import QPController
from seriate.control.reference_robots import load_reference_arm
from seriate.control.robot_model import RobotModel
from seriate.paths import urdf_dir
from seriate.robots import (
    ARM_JOINTS, CARETAKER_FILE, CHILD_FILE, PALM_LINK, ROBOTA_FILE, ROBOTA_HAND_LINK, ROBOTA_JOINTS,
    TRUNK_JOINTS,
)

DT = 0.01  # [s]
MAX_STEPS = 200
LIMIT_SLACK = 1e-6  # [rad], [rad]/[s]
N_TARGETS = 1000


def robot_under_test(name: str):
    """(robot, hand frame, controlled joints) of a robot named in the acceptance criteria."""
    if name in ("caretaker", "child"):
        robot = RobotModel.from_urdf(urdf_dir() / (CARETAKER_FILE if name == "caretaker" else CHILD_FILE))
        return robot, PALM_LINK["left"], TRUNK_JOINTS + ARM_JOINTS["left"]
    if name == "robota":
        return RobotModel.from_urdf(urdf_dir() / ROBOTA_FILE), ROBOTA_HAND_LINK, ROBOTA_JOINTS
    robot, arm = load_reference_arm(name)
    return robot, arm.hand_frame, arm.joints


def home(robot: RobotModel, ctl: QPController) -> np.ndarray:
    q = np.clip(np.zeros(robot.model.nq), robot.q_min, robot.q_max)
    q[ctl._iq] = ctl.q_posture
    return q


def run_targets(name: str, n: int, pose: bool, seed: int):
    robot, hand, joints = robot_under_test(name)
    ctl = QPController(robot, joints, hand)
    iq = ctl._iq
    q_min, q_max = robot.q_min[iq], robot.q_max[iq]
    v_urdf = np.array(robot.model.velocityLimit)[ctl._iv]
    q0 = home(robot, ctl)
    rng = np.random.default_rng(seed)
    outcomes, worst, plans = [], 0.0, []
    for _ in range(n):
        q_goal = q0.copy()
        q_goal[iq] = rng.uniform(q_min, q_max)
        p, R = robot.frame_pose(q_goal, hand)
        targets = Targets(hand_position=p, hand_rotation=R if pose else None)
        plan = ctl.plan(q0, targets, DT, MAX_STEPS)  # global IK: the branch to head for, no motion
        plans.append(plan)
        mon = ConvergenceMonitor.from_config(ctl.cfg, MAX_STEPS)
        q, out = q0, None
        while out is None:
            r = ctl.step(q, targets, DT)
            qc = r.q[iq]
            worst = max(worst, float(np.max(qc - q_max)), float(np.max(q_min - qc)),
                        float(np.max(np.abs(r.dq) - v_urdf)))
            q = r.q
            out = mon.update(r)
        p_end, _ = robot.frame_pose(out.q, hand)
        outcomes.append((out, float(np.linalg.norm(p_end - p)), q_min, q_max))
    return outcomes, worst, plans


def check(outcomes, worst, min_done):
    assert worst <= LIMIT_SLACK, f"a joint left its limits by {worst:.2e}"
    done = [o for o, _, _, _ in outcomes if o.status is Status.DONE]
    for out, true_distance, q_min, q_max in outcomes:
        assert abs(out.remaining - true_distance) < 1e-9  # the status reports the real distance
        if out.status is Status.DONE:
            assert true_distance <= 1e-3 and out.steps <= MAX_STEPS
    assert len(done) >= min_done, f"reached {len(done)} of {len(outcomes)}"


# (robot, targets of the 1000 the plain descent reaches: the others need the planned branch)
POSITION_ROBOTS = [
    ("caretaker", 1000), ("child", 1000), ("robota", 976),
    ("panda", 1000), ("so_arm", 973), ("icub_arm", 999),
]


def check_plans(plans, outcomes, n_direct):
    """Plans say direct when the plain descent gets there (as measured, 2 targets of slack for
    floating-point differences between machines); the others head for a reference inside the
    limits, the first of the search's solutions whose simulated reach got there."""
    direct = sum(p.direct for p in plans)
    assert abs(direct - n_direct) <= 2, direct
    for plan, (_, _, q_min, q_max) in zip(plans, outcomes):
        assert plan.direct == (plan.q_ref is None)
        if plan.q_ref is not None:
            assert np.all(plan.q_ref >= q_min) and np.all(plan.q_ref <= q_max)
            assert plan.simulations >= 2 and plan.solutions >= 1


@pytest.mark.parametrize("name,n_direct", POSITION_ROBOTS)
def test_random_position_targets_are_reached_within_1mm_in_200_steps(name, n_direct):
    outcomes, worst, plans = run_targets(name, N_TARGETS, pose=False, seed=1)
    check(outcomes, worst, N_TARGETS)
    check_plans(plans, outcomes, n_direct)


# 300 pose targets each; the plain descent reaches 254, 293, 297 (a 6-D pose has more
# joint-limit minima)
@pytest.mark.parametrize("name,n_direct", [("panda", 254), ("caretaker", 293), ("icub_arm", 297)])
def test_random_pose_targets_position_and_orientation(name, n_direct):
    outcomes, worst, plans = run_targets(name, 300, pose=True, seed=2)
    check(outcomes, worst, 300)
    check_plans(plans, outcomes, n_direct)
    for out, _, _, _ in outcomes:
        assert out.rotation_error <= 1e-2
