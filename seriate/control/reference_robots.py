"""Robots no one here wrote, from example-robot-data (v6 ships data only), for tests and benchmarks.

The URDFs sit under ``<site-packages>/cmeel.prefix/share/example-robot-data/robots``; only the
kinematics are loaded (no meshes), so ``package://`` mesh paths do not matter.
"""

from __future__ import annotations

import sysconfig
from dataclasses import dataclass
from pathlib import Path

from ..errors import ModelFileError
from .robot_model import RobotModel


@dataclass(frozen=True)
class ReferenceArm:
    """An arm of a reference robot: URDF (relative to the robots folder), hand and joints."""

    urdf: str
    hand_frame: str
    joints: tuple[str, ...]
    pose_task: bool  # True: position and orientation; False (5-DOF arms): position only


REFERENCE_ARMS: dict[str, ReferenceArm] = {
    "panda": ReferenceArm(
        "panda_description/urdf/panda.urdf", "panda_hand", tuple(f"panda_joint{i}" for i in range(1, 8)), True
    ),
    "so_arm": ReferenceArm(
        "so_arm_description/urdf/so101.urdf", "gripper",
        ("shoulder_pan", "shoulder_lift", "elbow_flex", "wrist_flex", "wrist_roll"), False,
    ),
    "icub_arm": ReferenceArm(
        "icub_description/robots/icub_reduced.urdf", "l_hand",
        ("torso_pitch", "torso_roll", "torso_yaw", "l_shoulder_pitch", "l_shoulder_roll", "l_shoulder_yaw",
         "l_elbow", "l_wrist_prosup", "l_wrist_pitch", "l_wrist_yaw"), True,
    ),
    "talos_arm": ReferenceArm(
        "talos_data/robots/talos_reduced.urdf", "gripper_left_base_link",
        ("torso_1_joint", "torso_2_joint") + tuple(f"arm_left_{i}_joint" for i in range(1, 8)), True,
    ),
    # arms the tests never tuned on (issue 12): a user's robot, checked by tests/test_control_robots.py
    # and benchmarks/unseen_robots.py
    "ur5": ReferenceArm(
        "ur_description/urdf/ur5_robot.urdf", "tool0",
        ("shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint", "wrist_1_joint", "wrist_2_joint",
         "wrist_3_joint"), True,
    ),
    "talos_right_arm": ReferenceArm(
        "talos_data/robots/talos_reduced.urdf", "gripper_right_base_link",
        tuple(f"arm_right_{i}_joint" for i in range(1, 8)), True,
    ),
    "baxter_left_arm": ReferenceArm(
        "baxter_description/urdf/baxter.urdf", "left_gripper",
        ("left_s0", "left_s1", "left_e0", "left_e1", "left_w0", "left_w1", "left_w2"), True,
    ),
    # three continuous joints (Pinocchio's (cos, sin) coordinates: nq 9, nv 6 for the arm)
    "kinova": ReferenceArm(
        "kinova_description/robots/kinova.urdf", "j2s6s200_end_effector",
        tuple(f"j2s6s200_joint_{i}" for i in range(1, 7)), True,
    ),
}


def robots_dir() -> Path:
    """The example-robot-data robots folder of this Python environment."""
    roots = {sysconfig.get_paths()["purelib"], sysconfig.get_paths()["platlib"]}
    for root in sorted(roots):
        d = Path(root) / "cmeel.prefix" / "share" / "example-robot-data" / "robots"
        if d.is_dir():
            return d
    raise ModelFileError(
        "example-robot-data is not installed (no cmeel.prefix/share/example-robot-data/robots in "
        f"{', '.join(sorted(roots))}); install it with `pip install example-robot-data`"
    )


def reference_urdf(relative: str) -> Path:
    """Path of a URDF given relative to the robots folder, e.g. ``panda_description/urdf/panda.urdf``."""
    p = robots_dir() / relative
    if not p.is_file():
        raise ModelFileError(f"example-robot-data has no {relative!r} (looked in {robots_dir()})")
    return p


def load_reference_arm(name: str) -> tuple[RobotModel, ReferenceArm]:
    """The robot model and arm description of ``name`` (a key of REFERENCE_ARMS)."""
    if name not in REFERENCE_ARMS:
        raise ModelFileError(f"unknown reference arm {name!r}; known: {', '.join(REFERENCE_ARMS)}")
    arm = REFERENCE_ARMS[name]
    return RobotModel.from_urdf(reference_urdf(arm.urdf)), arm
