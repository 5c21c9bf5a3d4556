"""What the child watches: references to simulator bodies, and their names as the model knows them.

An :class:`ObjectRef` names one rigid link of the simulation (a cup's base, a robot's hand link)
and carries what is known about its geometry. ``objects_from_scene`` builds the watch list of a
``seriate.world`` Scene: cups first (``cup0`` smallest), then the four hands.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from .errors import VisionError

HAND_IDS = ("caretaker.left_hand", "caretaker.right_hand", "child.left_hand", "child.right_hand")


@dataclass(frozen=True)
class ObjectRef:
    """One watched object.

    object_id: stable name (``"cup0"``, ``"child.right_hand"``); kind: ``"cup"`` or ``"hand"``.
    body_id, link_index: the PyBullet body and link (-1 for the base).
    radius: largest horizontal radius [m] (a cup's outer rim radius), NaN when unknown; the camera
        uses it to move from the visible surface to the centre, and estimates it when unknown.
    base_radius, height: a cup's base radius and height [m] (NaN for other objects).
    rgba: the object's true colour (0..1), used by the ground-truth source; None = read it from
        the simulator's visual shape.
    """

    object_id: str
    kind: str
    body_id: int
    link_index: int = -1
    radius: float = math.nan
    base_radius: float = math.nan
    height: float = math.nan
    rgba: tuple[float, float, float, float] | None = None

    def __post_init__(self) -> None:
        if self.kind not in ("cup", "hand"):
            raise VisionError(f"object {self.object_id!r}: kind {self.kind!r} is not 'cup' or 'hand'")
        if self.body_id < 0 or self.link_index < -1:
            raise VisionError(
                f"object {self.object_id!r}: body {self.body_id}, link {self.link_index} is not a "
                "simulator link (body >= 0, link >= -1)"
            )

    @property
    def seg_value(self) -> int:
        """Its value in TinyRenderer's segmentation mask (ER_SEGMENTATION_MASK_OBJECT_AND_LINKINDEX)."""
        return self.body_id + ((self.link_index + 1) << 24)


def _link(robot, name: str, robot_name: str) -> int:
    try:
        return int(robot.link_index[name])
    except KeyError:
        raise VisionError(
            f"robot {robot_name!r} has no link {name!r}; links: {', '.join(sorted(robot.link_index))}"
        ) from None


def objects_from_scene(scene) -> list[ObjectRef]:
    """Cups ``cup0``.. (smallest first) then the hands of both robots, from a ``seriate.world`` Scene."""
    refs: list[ObjectRef] = []
    for cup in sorted(scene.cups, key=lambda c: c.index):
        spec = cup.spec
        refs.append(
            ObjectRef(
                object_id=cup.name,
                kind="cup",
                body_id=int(cup.body_id),
                link_index=-1,
                radius=float(spec.rim_radius),
                base_radius=float(spec.base_radius),
                height=float(spec.height),
                rgba=tuple(float(v) for v in spec.rgba),
            )
        )
    for hid in HAND_IDS:
        robot_name, hand = hid.split(".")
        robot = scene.robots[robot_name]
        refs.append(ObjectRef(hid, "hand", int(robot.body_id), _link(robot, hand, robot_name)))
    return refs
