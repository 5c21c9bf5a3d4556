"""A small synthetic PyBullet scene for testing and benchmarking the eyes without ``seriate.world``.

A table top, hollow tapered cups (a bottom plus wall boxes, as the project's cup URDFs), skin-
coloured box hands and bare eye bodies whose base frame is a camera frame (+X optical axis, +Z
image up). Everything is static unless a test moves it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import pybullet as p

from .objects import ObjectRef
from .watch import LinkRef, Watch

SKIN = (0.93, 0.74, 0.60, 1.0)
CUP_COLOURS = (
    (0.85, 0.10, 0.10, 1.0),
    (0.10, 0.65, 0.15, 1.0),
    (0.10, 0.25, 0.90, 1.0),
    (0.95, 0.85, 0.10, 1.0),
    (0.65, 0.15, 0.80, 1.0),
    (0.10, 0.80, 0.85, 1.0),
    (0.95, 0.45, 0.05, 1.0),
    (0.90, 0.20, 0.60, 1.0),
)
TABLE_Z = 0.75  # [m] table top height
N_WALLS = 15  # a bottom + 15 walls = 16 shapes, the most a shape array keeps


@dataclass
class ProbeScene:
    client: int
    cups: list[ObjectRef] = field(default_factory=list)
    hands: list[ObjectRef] = field(default_factory=list)
    eyes: list[LinkRef] = field(default_factory=list)
    head: LinkRef | None = None

    def watch(self) -> Watch:
        return Watch(
            client=self.client,
            objects=tuple(self.cups + self.hands),
            child_eyes=tuple(self.eyes),
            caretaker_head=(self.head,) if self.head else (),
            caretaker_eyes=(),
        )

    def move(self, ref: ObjectRef | LinkRef, pos, orn=(0.0, 0.0, 0.0, 1.0)) -> None:
        p.resetBasePositionAndOrientation(ref.body_id, list(pos), list(orn), physicsClientId=self.client)

    def close(self) -> None:
        p.disconnect(self.client)


def cup_body(client: int, pos, base_radius: float, rim_radius: float, height: float, rgba, wall: float = 0.004) -> int:
    """A hollow tapered cup: bottom disc plus N_WALLS tilted wall boxes; origin at the base centre."""
    alpha = math.atan2(rim_radius - base_radius, height)  # taper [rad]
    r_mid = 0.5 * (base_radius + rim_radius) - wall / 2
    width = 2.0 * (r_mid + wall) * math.tan(math.pi / N_WALLS) * 1.05
    length = height / math.cos(alpha)
    kinds, sizes, poses, orns = [p.GEOM_CYLINDER], [None], [(0, 0, wall / 2)], [(0, 0, 0, 1)]
    for i in range(N_WALLS):
        phi = 2 * math.pi * i / N_WALLS
        kinds.append(p.GEOM_BOX)
        sizes.append((wall / 2, width / 2, length / 2))
        poses.append((r_mid * math.cos(phi), r_mid * math.sin(phi), height / 2))
        orns.append(p.getQuaternionFromEuler((0.0, alpha, phi)))  # top leans outwards
    half = [s if s is not None else [0, 0, 0] for s in sizes]
    vis = p.createVisualShapeArray(
        shapeTypes=kinds, halfExtents=half, radii=[base_radius] + [0] * N_WALLS,
        lengths=[wall] + [0] * N_WALLS, visualFramePositions=poses, visualFrameOrientations=orns,
        rgbaColors=[list(rgba)] * (N_WALLS + 1), physicsClientId=client,
    )
    col = p.createCollisionShapeArray(
        shapeTypes=kinds, halfExtents=half, radii=[base_radius] + [0] * N_WALLS,
        lengths=[wall] + [0] * N_WALLS, collisionFramePositions=poses,
        collisionFrameOrientations=orns, physicsClientId=client,
    )
    return p.createMultiBody(0.0, col, vis, basePosition=list(pos), physicsClientId=client)


def box_body(client: int, pos, half, rgba) -> int:
    vis = p.createVisualShape(p.GEOM_BOX, halfExtents=list(half), rgbaColor=list(rgba), physicsClientId=client)
    col = p.createCollisionShape(p.GEOM_BOX, halfExtents=list(half), physicsClientId=client)
    return p.createMultiBody(0.0, col, vis, basePosition=list(pos), physicsClientId=client)


def eye_body(client: int, pos, target) -> int:
    """A body without geometry whose base frame looks from ``pos`` at ``target`` (+Z up)."""
    f = np.asarray(target, float) - np.asarray(pos, float)
    f /= np.linalg.norm(f)
    y = np.cross([0.0, 0.0, 1.0], f)
    y /= np.linalg.norm(y)
    z = np.cross(f, y)
    orn = _quat_from_matrix(np.column_stack([f, y, z]))
    return p.createMultiBody(0.0, -1, -1, basePosition=list(pos), baseOrientation=orn, physicsClientId=client)


def _quat_from_matrix(R: np.ndarray) -> list[float]:
    w = math.sqrt(max(0.0, 1.0 + R[0, 0] + R[1, 1] + R[2, 2])) / 2
    x = math.sqrt(max(0.0, 1.0 + R[0, 0] - R[1, 1] - R[2, 2])) / 2
    y = math.sqrt(max(0.0, 1.0 - R[0, 0] + R[1, 1] - R[2, 2])) / 2
    z = math.sqrt(max(0.0, 1.0 - R[0, 0] - R[1, 1] + R[2, 2])) / 2
    x = math.copysign(x, R[2, 1] - R[1, 2])
    y = math.copysign(y, R[0, 2] - R[2, 0])
    z = math.copysign(z, R[1, 0] - R[0, 1])
    return [x, y, z, w]


def build_probe_scene(n_cups: int = 5, n_hands: int = 4, eye_distance: float = 0.55, eye_height: float = 0.35) -> ProbeScene:
    """Cups in a row across the table in front of two eyes, hands beside them, a head behind.

    The eyes look from ``eye_distance`` [m] back and ``eye_height`` [m] above the table at the row.
    """
    client = p.connect(p.DIRECT)
    p.setGravity(0, 0, -9.81, physicsClientId=client)
    scene = ProbeScene(client)
    box_body(client, (0.0, 0.0, TABLE_Z - 0.02), (0.6, 0.5, 0.02), (0.55, 0.40, 0.25, 1.0))
    xs = np.linspace(-0.28, 0.28, n_cups) if n_cups > 1 else np.zeros(1)
    for k in range(n_cups):
        base_r, rim_r, h = 0.022 + 0.005 * k, 0.028 + 0.005 * k, 0.05 + 0.008 * k
        x = float(xs[k])
        b = cup_body(client, (x, 0.0, TABLE_Z), base_r, rim_r, h, CUP_COLOURS[k])
        scene.cups.append(ObjectRef(f"cup{k}", "cup", b, -1, rim_r, base_r, h, CUP_COLOURS[k]))
    hand_pos = [(-0.2, 0.2, TABLE_Z + 0.1), (0.2, 0.2, TABLE_Z + 0.1), (-0.36, -0.2, TABLE_Z + 0.1), (0.36, -0.2, TABLE_Z + 0.1)]
    names = ("caretaker.left_hand", "caretaker.right_hand", "child.left_hand", "child.right_hand")
    for i in range(n_hands):
        b = box_body(client, hand_pos[i], (0.04, 0.015, 0.05), SKIN)
        scene.hands.append(ObjectRef(names[i], "hand", b, -1))
    head = p.createMultiBody(
        0.0,
        p.createCollisionShape(p.GEOM_SPHERE, radius=0.09, physicsClientId=client),
        p.createVisualShape(p.GEOM_SPHERE, radius=0.09, rgbaColor=list(SKIN), physicsClientId=client),
        basePosition=[0.0, 0.45, TABLE_Z + 0.35],
        physicsClientId=client,
    )
    scene.head = LinkRef("caretaker.head", head, -1)
    target = (0.0, 0.05, TABLE_Z + 0.03)
    for side, dy in (("left", -0.032), ("right", 0.032)):  # left = +Y of a +y-looking frame
        pos = (dy, -eye_distance, TABLE_Z + eye_height)
        scene.eyes.append(LinkRef(f"child.{side}_eye", eye_body(client, pos, (target[0] + dy, *target[1:])), -1))
    return scene
