"""Build postures of the two humanoids: seated, the caretaker's palms at rest above the table,
both robots looking at the cups' area. Solved offline by IK at scene build (the only time
joints are set directly)."""

from __future__ import annotations

import numpy as np

from ..control.base import Targets
from ..control.config import ControlConfig
from ..control.dls import DLSSolver
from ..control.primitives import palm_down
from ..control.robot_model import RobotModel
from ..robots import ARM_JOINTS, EYE_JOINTS, EYE_LINK, HEAD_JOINTS, HUMANOID_JOINTS, LEG_JOINTS, PALM_LINK
from ..world.config import DemoConfig

SEATED = {"hip_pitch": -1.5, "knee": 1.5, "ankle": 0.0}  # [rad] (- hip flexes, + knee flexes)
GAZE_JOINTS = HEAD_JOINTS + EYE_JOINTS["left"] + EYE_JOINTS["right"]
EYE_FRAMES = (EYE_LINK["left"], EYE_LINK["right"])
_STEPS = 400  # offline IK steps
_DT = 0.02  # [s] their step


def cups_area_centre(cfg) -> np.ndarray:
    """World centre [m] of the area where the layouts put the cups, on the table top."""
    x = -cfg.caretaker_distance + cfg.layout_near + cfg.layout_depth / 2
    return np.array([x, 0.0, cfg.table_height])


def rest_palm(scene, robot: str, side: str, demo: DemoConfig) -> np.ndarray:
    """World rest position [m] of a palm: ahead of the pelvis, beside the body, above the table."""
    body = scene.robots[robot]
    sign = 1.0 if side == "left" else -1.0
    p_base = np.array([demo.rest_forward, sign * demo.rest_side, 0.0])
    w = body.to_world(p_base)
    w[2] = scene.table_top_z + demo.rest_height
    return w


def _solve(model: RobotModel, q: np.ndarray, joints, targets: Targets, hand=None, eyes=()) -> np.ndarray:
    solver = DLSSolver(model, joints, hand_frame=hand, eye_frames=eyes, config=ControlConfig())
    return solver.settle(q, targets, _DT, _STEPS).q


def build_postures(scene, demo: DemoConfig | None = None) -> dict[str, dict[str, float]]:
    """Joint name -> position [rad] for each robot's build posture."""
    demo = demo if demo is not None else DemoConfig()
    look = cups_area_centre(scene.cfg)
    out: dict[str, dict[str, float]] = {}
    for name, body in scene.robots.items():
        model = RobotModel.from_urdf(body.urdf_path)
        q = np.zeros(model.model.nq)
        idx = {n: model.model.joints[model.model.getJointId(n)].idx_q for n in model.joint_names}
        for side in ("left", "right"):
            for j, v in zip(LEG_JOINTS[side], SEATED.values()):
                q[idx[j]] = v
        if name == "caretaker":
            for side in ("left", "right"):
                target = Targets(hand_position=body.to_base(rest_palm(scene, name, side, demo)),
                                 hand_rotation=body.rotation_to_base(palm_down(0.0)))
                q = _solve(model, q, ARM_JOINTS[side], target, hand=PALM_LINK[side])
        q = _solve(model, q, GAZE_JOINTS, Targets(gaze_point=body.to_base(look)), eyes=EYE_FRAMES)
        out[name] = {j: float(q[idx[j]]) for j in HUMANOID_JOINTS}
    return out
