"""The watch list of a frame source: objects, the child's eyes, the caretaker's head and eyes.

Both sources (cameras and ground truth) take a :class:`Watch`; ``watch_from_scene`` builds it
from a ``seriate.world`` Scene so that callers need not know PyBullet ids.
"""

from __future__ import annotations

from dataclasses import dataclass

from .errors import VisionError
from .objects import ObjectRef, objects_from_scene

SIDES = ("left", "right")


@dataclass(frozen=True)
class LinkRef:
    name: str
    body_id: int
    link_index: int


@dataclass(frozen=True)
class Watch:
    """objects: watched objects, in FeatureFrame order; child_eyes: the cameras (1 or 2);
    caretaker_head: links whose pixels mean "the caretaker's head is in view" (may be empty);
    caretaker_eyes: the caretaker's eye links, whose poses give the gaze ray (may be empty);
    robot_bodies: the robots' bodies. Rays do not see them (collision filter mask 0), so the eyes
    check their clearance with closest-point queries; in the images their links other than the
    watched ones form one "robot" label (an object surrounded by robot and cup pixels can be
    embedded in the cup, one bordered by the table cannot)."""

    client: int
    objects: tuple[ObjectRef, ...]
    child_eyes: tuple[LinkRef, ...]
    caretaker_head: tuple[LinkRef, ...] = ()
    caretaker_eyes: tuple[LinkRef, ...] = ()
    robot_bodies: tuple[int, ...] = ()

    def __post_init__(self) -> None:
        ids = [o.object_id for o in self.objects]
        if len(set(ids)) != len(ids):
            raise VisionError(f"object ids must be unique, got {ids}")
        if not self.child_eyes:
            raise VisionError("a frame source needs at least one eye")


def _robot_link(robot, robot_name: str, link: str) -> LinkRef:
    try:
        return LinkRef(f"{robot_name}.{link}", int(robot.body_id), int(robot.link_index[link]))
    except KeyError:
        raise VisionError(
            f"robot {robot_name!r} has no link {link!r}; links: {', '.join(sorted(robot.link_index))}"
        ) from None


def watch_from_scene(scene, eyes: str = "both") -> Watch:
    """Cups and the four hands; the child's eyes (``eyes`` = "both", "left" or "right")."""
    child, caretaker = scene.robots["child"], scene.robots["caretaker"]
    sides = SIDES if eyes == "both" else (eyes,)
    return Watch(
        client=int(scene.client),
        objects=tuple(objects_from_scene(scene)),
        child_eyes=tuple(_robot_link(child, "child", f"{s}_eye") for s in sides),
        caretaker_head=(_robot_link(caretaker, "caretaker", "head"),),
        caretaker_eyes=tuple(_robot_link(caretaker, "caretaker", f"{s}_eye") for s in SIDES),
        robot_bodies=(int(caretaker.body_id), int(child.body_id)),
    )
