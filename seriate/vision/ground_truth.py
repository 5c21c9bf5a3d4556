"""Ground-truth source: the same FeatureFrame computed from the simulator's state, no rendering.

Every frame is labelled ``source = "ground_truth"``. It is meant for tests of the cameras and for
fast parameter sweeps of the model; it is not what the child sees. Per object:

- colour: the object's true colour (ObjectRef.rgba or its visual shape), unlit;
- centre and extents: the centre and the world-axis extents of its axis-aligned bounding box;
- motion: the simulator's linear velocity of the link [m/s];
- principal axis and elongation: from the link's principal moments of inertia (the variance
  along axis k is proportional to sum(I) / 2 - I_k);
- taper: a cup's (r(3h/4) - r(h/4)) / (r(3h/4) + r(h/4)) times the z component of its up axis
  (negative when upside down); 0 for hands;
- visibility (eq. 1): the centre inside one eye's view frustum, a clear line of sight from that
  eye to its centre or its top (first ray hit is the object itself, or nothing), and, for a cup,
  not nested (centre inside another cup's volume). Rays do not see bodies whose collision filter
  mask is 0 (the world's robots), so occlusion by an arm is not detected here, only by the
  cameras;
- the caretaker's head is seen when its centre or its lower half's centre is in an eye's view;
- colour context (eq. 2): the true colour of what rays from the eye hit at N = 6 points just
  outside the object's projected bounding sphere (background: white, as TinyRenderer's).
"""

from __future__ import annotations

import numpy as np
import pybullet as p

from .camera import pose_axes
from .config import CameraConfig
from .errors import VisionError
from .features import N_CONTACTS
from .source import FrameSource, Measurement, link_pose
from .watch import Watch

BACKGROUND_RGB = (1.0, 1.0, 1.0)  # TinyRenderer's clear colour
_OUTLINE = 1.15  # contact points at this many bounding-sphere radii from the centre


def visual_colours(client: int) -> dict[tuple[int, int], tuple[float, float, float]]:
    """(body, link) -> RGB of its first visual shape, for every body of the simulation."""
    out: dict[tuple[int, int], tuple[float, float, float]] = {}
    for i in range(p.getNumBodies(physicsClientId=client)):
        body = p.getBodyUniqueId(i, physicsClientId=client)
        for row in p.getVisualShapeData(body, physicsClientId=client):
            out.setdefault((row[0], row[1]), tuple(float(v) for v in row[7][:3]))
    return out


class GroundTruthSource(FrameSource):
    label = "ground_truth"

    def __init__(self, watch: Watch, cfg: CameraConfig, time_step: float):
        super().__init__(watch, cfg, time_step)
        c = self.client
        self.palette = visual_colours(c)
        objs = watch.objects
        cols = []
        for o in objs:
            rgb = o.rgba[:3] if o.rgba is not None else self.palette.get((o.body_id, o.link_index))
            if rgb is None:
                raise VisionError(f"object {o.object_id!r} has no visual shape and no known colour")
            cols.append(rgb)
        self.colour = np.array(cols, dtype=float)
        self.var = np.zeros((len(objs), 3))  # variance along the inertial axes, up to a factor
        for i, o in enumerate(objs):
            inertia = np.asarray(p.getDynamicsInfo(o.body_id, o.link_index, physicsClientId=c)[2], float)
            self.var[i] = np.maximum(inertia.sum() / 2.0 - inertia, 0.0)
        self.is_cup = np.array([o.kind == "cup" for o in objs])
        rim = np.array([o.radius for o in objs], float)
        base = np.array([o.base_radius for o in objs], float)
        r3, r1 = base + 0.75 * (rim - base), base + 0.25 * (rim - base)
        t0 = (r3 - r1) / (r3 + r1)
        self.taper0 = np.where(self.is_cup & np.isfinite(t0), t0, 0.0)
        self.radius = rim
        ty = np.tan(np.deg2rad(cfg.fov) / 2.0)
        self.tan_half = (ty * cfg.width / cfg.height, ty)

    def _state(self):
        c, n = self.client, len(self.watch.objects)
        centre, extent = np.zeros((n, 3)), np.zeros((n, 3))
        vel, axis_w, up_z = np.zeros((n, 3)), np.zeros((n, 3)), np.zeros(n)
        elong = np.zeros(n)
        order = np.argsort(-self.var, axis=1)
        for i, o in enumerate(self.watch.objects):
            lo, hi = (np.asarray(v, float) for v in p.getAABB(o.body_id, o.link_index, physicsClientId=c))
            centre[i], extent[i] = 0.5 * (lo + hi), hi - lo
            if o.link_index < 0:
                com_pos, com_orn = p.getBasePositionAndOrientation(o.body_id, physicsClientId=c)
                vel[i] = p.getBaseVelocity(o.body_id, physicsClientId=c)[0]
                _lp, _lo = p.getDynamicsInfo(o.body_id, -1, physicsClientId=c)[3:5]
                _p, frame_orn = p.multiplyTransforms(com_pos, com_orn, *p.invertTransform(_lp, _lo))
            else:
                st = p.getLinkState(
                    o.body_id, o.link_index, computeLinkVelocity=1, computeForwardKinematics=1,
                    physicsClientId=c,
                )
                com_orn, frame_orn, vel[i] = st[1], st[5], st[6]
            R = np.asarray(p.getMatrixFromQuaternion(com_orn)).reshape(3, 3)
            a = R[:, order[i, 0]]
            axis_w[i] = a if a[2] >= 0 else -a
            v1 = self.var[i, order[i, 0]]
            elong[i] = 1.0 - self.var[i, order[i, 1]] / v1 if v1 > 0 else 0.0
            up_z[i] = np.asarray(p.getMatrixFromQuaternion(frame_orn)).reshape(3, 3)[2, 2]
        return centre, extent, vel, axis_w, elong, up_z

    def _nested(self, centre: np.ndarray, extent: np.ndarray) -> np.ndarray:
        """(n,) bool: a cup whose centre lies inside another (larger) cup's volume."""
        n = len(centre)
        dxy = np.linalg.norm(centre[:, None, :2] - centre[None, :, :2], axis=2)  # (i, j)
        zlo = centre[:, 2] - extent[:, 2] / 2
        zhi = centre[:, 2] + extent[:, 2] / 2
        r = np.where(np.isfinite(self.radius), self.radius, 0.0)
        inside = (
            (dxy < r[None, :])
            & (centre[:, None, 2] > zlo[None, :])
            & (centre[:, None, 2] < zhi[None, :])
            & (r[None, :] > r[:, None])
            & self.is_cup[:, None]
            & self.is_cup[None, :]
        )
        inside[np.arange(n), np.arange(n)] = False
        return inside.any(axis=1)

    def _eye_view(self, eye: np.ndarray, f: np.ndarray, u: np.ndarray, pts: np.ndarray) -> np.ndarray:
        """(m,) bool: points inside the eye's view frustum."""
        r = np.cross(f, u)
        v = pts - eye
        depth = v @ f
        ok = depth > self.cfg.near
        d = np.where(ok, depth, 1.0)
        return ok & (np.abs(v @ r) <= d * self.tan_half[0]) & (np.abs(v @ u) <= d * self.tan_half[1]) & (depth < self.cfg.far)

    def _line_of_sight(self, eye, targets, owners) -> np.ndarray:
        """(m,) bool: the first thing a ray from the eye to each target hits is its owner (or nothing)."""
        hits = p.rayTestBatch([eye.tolist()] * len(targets), targets.tolist(), physicsClientId=self.client)
        return np.array([h[0] < 0 or (h[0], h[1]) == ow for h, ow in zip(hits, owners)], dtype=bool)

    def measure(self) -> Measurement:
        objs, n = self.watch.objects, len(self.watch.objects)
        centre, extent, vel, axis, elong, up_z = self._state()
        top = centre + np.c_[np.zeros((n, 2)), 0.45 * extent[:, 2]]
        owners = [(o.body_id, o.link_index) for o in objs]
        heads = self.watch.caretaker_head
        head_pts = []  # centre and the lower half's centre of each head link's box
        for h in heads:
            lo, hi = (np.asarray(v, float) for v in p.getAABB(h.body_id, h.link_index, physicsClientId=self.client))
            c = 0.5 * (lo + hi)
            head_pts += [c, c - np.array([0.0, 0.0, 0.25 * (hi[2] - lo[2])])]
        head_c = np.array(head_pts).reshape(-1, 3)
        seen_by = np.full(n, -1)
        head_seen = False
        eyes = []
        for k, e in enumerate(self.watch.child_eyes):
            eye, f, u = pose_axes(*link_pose(self.client, e.body_id, e.link_index), e.name)
            eyes.append((eye, f, u))
            in_view = self._eye_view(eye, f, u, centre)
            los = self._line_of_sight(eye, np.vstack([centre, top]), owners + owners).reshape(2, n).any(axis=0)
            seen_by = np.where((seen_by < 0) & in_view & los, k, seen_by)
            if len(head_c):
                hv = self._eye_view(eye, f, u, head_c) & self._line_of_sight(
                    eye, head_c, [(h.body_id, h.link_index) for h in heads for _ in range(2)]
                )
                head_seen = head_seen or bool(hv.any())
        visible = (seen_by >= 0) & ~self._nested(centre, extent)
        contact = self._contact_colours(centre, extent, visible, seen_by, eyes)
        taper = self.taper0 * up_z
        return Measurement(
            visible=visible, colour=self.colour.copy(), centre=centre, extent=extent, axis=axis,
            elongation=elong, taper=taper, contact_colour=contact, head_visible=head_seen, velocity=vel,
        )

    def _contact_colours(self, centre, extent, visible, seen_by, eyes) -> np.ndarray:
        n = len(centre)
        out = np.zeros((n, 3))
        idx = np.flatnonzero(visible)
        if idx.size == 0:
            return out
        ang = np.deg2rad(np.arange(N_CONTACTS) * 360.0 / N_CONTACTS)
        starts, ends = [], []
        for i in idx:
            eye, f, u = eyes[seen_by[i]]
            r = np.cross(f, u)
            rho = _OUTLINE * 0.5 * np.linalg.norm(extent[i])
            pts = centre[i] + rho * (np.cos(ang)[:, None] * r + np.sin(ang)[:, None] * u)
            d = pts - eye
            d /= np.linalg.norm(d, axis=1, keepdims=True)
            starts += [eye.tolist()] * N_CONTACTS
            ends += (eye + self.cfg.far * d).tolist()
        hits = p.rayTestBatch(starts, ends, physicsClientId=self.client)
        cols = np.array([self.palette.get((h[0], h[1]), BACKGROUND_RGB) if h[0] >= 0 else BACKGROUND_RGB for h in hits])
        out[idx] = cols.reshape(idx.size, N_CONTACTS, 3).mean(axis=1)
        return out
