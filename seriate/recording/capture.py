"""Reads the running simulation into a :class:`~seriate.recording.tape.Tape`: the visual shapes of
the table, both humanoids (one part per link, boxes and spheres from their URDFs as PyBullet loaded
them) and the cups, then at each frame of the child's camera the parts' world poses, the palms,
the grasps, the caretaker's gaze target, the child's eye, its image and attention.

Only the recording reads this; nothing of it goes back to the child.
"""

from __future__ import annotations

import time

import numpy as np
import pybullet as p

from .tape import Part, Sample, Shape, Tape

PALMS = (("caretaker", "left"), ("caretaker", "right"), ("child", "left"), ("child", "right"))


def _link_names(body: int, client: int) -> dict[int, str]:
    names = {-1: p.getBodyInfo(body, physicsClientId=client)[0].decode() or "base"}
    for j in range(p.getNumJoints(body, physicsClientId=client)):
        names[j] = p.getJointInfo(body, j, physicsClientId=client)[12].decode()
    return names


def _shapes(body: int, client: int) -> dict[int, list[Shape]]:
    """Visual shapes per link index, each in its link's URDF frame (as PyBullet reports them; a cup's
    floor sits 1.75 mm above its link frame, the underside, not above its centre of mass)."""
    out: dict[int, list[Shape]] = {}
    for d in p.getVisualShapeData(body, physicsClientId=client):
        link, geom, dims, pos, orn, rgba = d[1], d[2], d[3], d[5], d[6], d[7]
        if geom == p.GEOM_BOX:
            shape = Shape("box", tuple(float(x) for x in dims[:3]), tuple(pos), tuple(orn), tuple(rgba))
        elif geom == p.GEOM_SPHERE:
            r = float(dims[0])
            shape = Shape("sphere", (r, r, r), tuple(pos), tuple(orn), tuple(rgba))
        else:  # cylinders, capsules, meshes: drawn as their bounding box
            shape = Shape("box", tuple(float(x) for x in dims[:3]), tuple(pos), tuple(orn), tuple(rgba))
        out.setdefault(link, []).append(shape)
    return out


class SceneCapture:
    """One phase's world: its parts, and a :class:`Sample` at each call of :meth:`sample`."""

    def __init__(self, scene, tape: Tape, phase: str, log=None):
        self.scene, self.tape, self.log = scene, tape, log
        c = scene.client
        self.client = c
        self.bodies: list[tuple[int, list[int]]] = []  # (body, link indices) in part order
        parts: list[Part] = []

        def add(body: int, prefix: str, single: str | None = None) -> None:
            shapes = _shapes(body, c)
            names = _link_names(body, c)
            links = sorted(shapes)
            for lk in links:
                if single is None:
                    path = f"{prefix}/{names[lk]}"
                else:
                    path = f"{prefix}/{single}" + (f"/{names[lk]}" if len(links) > 1 else "")
                parts.append(Part(path, tuple(shapes[lk])))
            self.bodies.append((body, links))

        add(scene.table_id, "world", "table")
        for robot, r in scene.robots.items():
            add(r.body_id, f"world/{robot}")
        for cup in sorted(scene.cups, key=lambda cu: cu.index):
            add(cup.body_id, "world/cups", cup.name)
        self._base_offset = {}  # body -> the base link frame in its inertial frame
        for body, _ in self.bodies:
            info = p.getDynamicsInfo(body, -1, physicsClientId=c)
            self._base_offset[body] = p.invertTransform(info[3], info[4])
        for cup in scene.cups:  # maximal-coordinates bodies: PyBullet reports no offset for them
            self._base_offset[cup.body_id] = p.invertTransform(cup.inertial_pos, cup.inertial_orn)
        self.palms = [(scene.robots[robot].body_id, scene.palm_link(robot, side)) for robot, side in PALMS]
        self._still: tuple | None = None  # (the source's images, poses, palms) of the last sample
        self.phase = tape.begin(phase, parts, scene.table_top_z)

    def poses(self) -> np.ndarray:
        """(n_parts, 7): each part's URDF link frame in the world (the frame its visual shapes
        are given in): a link's from its state, a base's from its centre of mass and inertial offset."""
        c = self.client
        rows = []
        for body, links in self.bodies:
            joints = [lk for lk in links if lk >= 0]
            states = p.getLinkStates(body, joints, physicsClientId=c) if joints else []  # as of the last step
            by_link = dict(zip(joints, states))
            for lk in links:
                if lk < 0:
                    com, orn = p.getBasePositionAndOrientation(body, physicsClientId=c)
                    pos, orn = p.multiplyTransforms(com, orn, *self._base_offset[body])
                else:
                    pos, orn = by_link[lk][4], by_link[lk][5]
                rows.append((*pos, *orn))
        return np.array(rows, float)

    def sample(self, t: float, source, focus: int, V_SA, V_I, positions, object_ids) -> None:
        """Record the world now (call right after a physics step: link states are read as of
        that step), the child's eye, its images if due, and its attention."""
        t0 = time.perf_counter()
        c = self.client
        ph = self.phase
        if not ph.object_ids:
            ph.object_ids = tuple(object_ids)
        shots = getattr(source, "last_images", None) or []
        if shots and getattr(source, "last_reused", False) and self._still is not None and self._still[0] is shots:
            # the camera reused the images of the last sample: every link and base is exactly
            # where it was then (CameraSource.scene_key), and so are the parts and palms
            poses, palms = self._still[1], self._still[2]
        else:
            poses = self.poses()
            palms = np.array([p.getLinkState(b, lk, physicsClientId=c)[4] for b, lk in self.palms], float)
            poses.flags.writeable = palms.flags.writeable = False  # samples may share them
        self._still = (shots, poses, palms) if shots else None
        held = tuple(f"{robot}.{side}" for robot, side in self.scene.grasps)
        gaze = getattr(self.log, "gaze_target", None)
        gaze = np.asarray(gaze, float) if gaze is not None else np.full(3, np.nan)
        eye = shots[0].eye if shots else np.full(3, np.nan)
        forward = shots[0].forward if shots else np.full(3, np.nan)
        images = labels = ()
        if shots and self.tape.wants_image(ph.name, t):  # every eye the child rendered
            if not ph.eyes:
                cams = getattr(source, "cameras", ())
                names = [getattr(c, "name", "").split(".")[-1].removesuffix("_eye") for c in cams][:len(shots)]
                ph.eyes = tuple(nm or f"eye{k}" for k, nm in enumerate(names)) if len(names) == len(shots) else \
                    tuple(f"eye{k}" for k in range(len(shots)))  # "left", "right"
            images = tuple(np.ascontiguousarray(s.rgb[..., :3]).copy() for s in shots)
            if hasattr(source, "lut"):
                labels = tuple(source.lut(s.seg).reshape(s.seg.shape).astype(np.int16) for s in shots)
        n = len(ph.object_ids)
        ph.samples.append(Sample(
            float(t), poses, palms, held, gaze, np.asarray(eye, float), np.asarray(forward, float),
            int(focus), np.asarray(V_SA if V_SA is not None else np.zeros(n), float).copy(),
            np.asarray(V_I if V_I is not None else np.zeros(n), float).copy(),
            np.asarray(positions, float).copy(), images, labels))
        self.tape.capture_time += time.perf_counter() - t0
