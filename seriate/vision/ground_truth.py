"""Ground-truth source: the same FeatureFrame computed from the simulator's state, no rendering.

Every frame is labelled ``source = "ground_truth"``. It is meant for tests of the cameras and for
fast parameter sweeps of the model; it is not what the child sees. Per object:

- colour: the object's true colour (ObjectRef.rgba or its visual shape), unlit;
- centre and extents: the centre and the world-axis extents of its axis-aligned bounding box;
- motion: the simulator's linear velocity of the link [m/s];
- silhouette orientation, elongation and compactness (``features.silhouette_shape``): of the
  filled hull of the object's outline points projected into the eye that sees it: a cup's base
  and rim circles (its exact silhouette), else the corners of an equivalent box. The box has the
  link's principal axes and half extents sqrt(3 var_k), var_k = (sum(I) / 2 - I_k) / mass the
  variance of the mass along axis k; bodies without mass use their axis-aligned bounding box;
- taper: a cup's (r(h) - r(h/2)) / (r(h) + r(h/2)) (the widest widths of its top and bottom
  halves) times the z component of its up axis (negative when upside down); 0 for hands;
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
from .features import _CONTACT_DIRS, N_CONTACTS, silhouette_shape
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
        self.half = np.zeros((len(objs), 3))  # equivalent box half extents [m], inertial frame
        for i, o in enumerate(objs):
            info = p.getDynamicsInfo(o.body_id, o.link_index, physicsClientId=c)
            mass, inertia = float(info[0]), np.asarray(info[2], float)
            if mass > 0:
                self.half[i] = np.sqrt(3.0 * np.maximum(inertia.sum() / 2.0 - inertia, 0.0) / mass)
        self.is_cup = np.array([o.kind == "cup" for o in objs])
        rim = np.array([o.radius for o in objs], float)
        base = np.array([o.base_radius for o in objs], float)
        r_mid = 0.5 * (base + rim)  # the camera compares the top half's width with the bottom half's
        t0 = (rim - r_mid) / (rim + r_mid)
        self.taper0 = np.where(self.is_cup & np.isfinite(t0), t0, 0.0)
        self.radius = rim
        ang = np.linspace(0.0, 2.0 * np.pi, 16, endpoint=False)
        ring = np.stack([np.cos(ang), np.sin(ang), np.zeros_like(ang)], axis=1)
        self.cup_rings = [  # a cup's base and rim circles in its frame (origin at the bottom, +Z up)
            np.vstack([ring * o.base_radius, ring * o.radius + [0.0, 0.0, o.height]]) if self.is_cup[i] else None
            for i, o in enumerate(objs)
        ]
        ty = np.tan(np.deg2rad(cfg.fov) / 2.0)
        self.tan_half = (ty * cfg.width / cfg.height, ty)

    def _state(self):
        c, n = self.client, len(self.watch.objects)
        centre, extent = np.zeros((n, 3)), np.zeros((n, 3))
        vel, up_z = np.zeros((n, 3)), np.zeros(n)
        outline: list[np.ndarray] = []  # points whose projected hull is the silhouette [m]
        signs = np.array([(a, b, c) for a in (-1, 1) for b in (-1, 1) for c in (-1, 1)], float)
        for i, o in enumerate(self.watch.objects):
            lo, hi = (np.asarray(v, float) for v in p.getAABB(o.body_id, o.link_index, physicsClientId=c))
            centre[i], extent[i] = 0.5 * (lo + hi), hi - lo
            if o.link_index < 0:
                com_pos, com_orn = p.getBasePositionAndOrientation(o.body_id, physicsClientId=c)
                vel[i] = p.getBaseVelocity(o.body_id, physicsClientId=c)[0]
                _lp, _lo = p.getDynamicsInfo(o.body_id, -1, physicsClientId=c)[3:5]
                frame_pos, frame_orn = p.multiplyTransforms(com_pos, com_orn, *p.invertTransform(_lp, _lo))
            else:
                st = p.getLinkState(
                    o.body_id, o.link_index, computeLinkVelocity=1, computeForwardKinematics=1,
                    physicsClientId=c,
                )
                com_orn, frame_pos, frame_orn, vel[i] = st[1], st[4], st[5], st[6]
            frame_R = np.asarray(p.getMatrixFromQuaternion(frame_orn)).reshape(3, 3)
            if self.is_cup[i] and np.isfinite(self.radius[i]) and np.isfinite(o.base_radius):
                outline.append(np.asarray(frame_pos, float) + self.cup_rings[i] @ frame_R.T)
            elif self.half[i].any():
                R = np.asarray(p.getMatrixFromQuaternion(com_orn)).reshape(3, 3)
                com = np.asarray(st[0] if o.link_index >= 0 else com_pos, float)
                outline.append(com + (signs * self.half[i]) @ R.T)
            else:
                outline.append(centre[i] + signs * extent[i] / 2)
            up_z[i] = frame_R[2, 2]
        return centre, extent, vel, outline, up_z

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
        self.refresh_kinematics()  # the AABBs and ray tests read the links' kept transforms
        objs, n = self.watch.objects, len(self.watch.objects)
        centre, extent, vel, outline, up_z = self._state()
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
        orient, elong, compact = self._silhouettes(outline, visible, seen_by, eyes)
        return Measurement(
            visible=visible, colour=self.colour.copy(), centre=centre, extent=extent, orient=orient,
            elongation=elong, compactness=compact, taper=self.taper0 * up_z, contact_colour=contact,
            head_visible=head_seen, velocity=vel,
        )

    def _silhouettes(self, outline, visible, seen_by, eyes):
        """Silhouette shape of each visible object (the projected hull of its outline points)."""
        n = len(outline)
        area, mu, h = np.zeros(n), np.zeros((n, 3)), np.zeros((n, N_CONTACTS))
        half_w, half_h = self.cfg.width / 2.0, self.cfg.height / 2.0
        for i in np.flatnonzero(visible):
            eye, f, u = eyes[seen_by[i]]
            v = outline[i] - eye
            depth = np.maximum(v @ f, 1e-6)
            pts = np.stack([(v @ np.cross(f, u)) / depth / self.tan_half[0] * half_w,
                            (v @ u) / depth / self.tan_half[1] * half_h], axis=1)  # [px], y up
            area[i], c, mu[i] = _silhouette_moments(pts)
            h[i] = ((pts - c) @ _CONTACT_DIRS.T).max(axis=0)
        return silhouette_shape(area, mu[:, 0], mu[:, 1], mu[:, 2], h)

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


def _silhouette_moments(pts: np.ndarray) -> tuple[float, np.ndarray, tuple[float, float, float]]:
    """Area, centroid and central second moments (mu20, mu11, mu02) of the filled convex hull of
    a few 2D points (monotone chain hull, then the polygon's moments by Green's theorem)."""
    q = sorted(map(tuple, pts))

    def chain(seq):
        out: list[tuple] = []
        for pt in seq:
            while len(out) >= 2 and (
                (out[-1][0] - out[-2][0]) * (pt[1] - out[-2][1]) - (out[-1][1] - out[-2][1]) * (pt[0] - out[-2][0])
            ) <= 0:
                out.pop()
            out.append(pt)
        return out[:-1]

    hull = np.array(chain(q) + chain(q[::-1]), dtype=float)  # counter-clockwise
    if len(hull) < 3:
        return 0.0, np.asarray(pts, float).mean(axis=0), (0.0, 0.0, 0.0)
    x, y = hull[:, 0], hull[:, 1]
    x1, y1 = np.roll(x, -1), np.roll(y, -1)
    cr = x * y1 - x1 * y
    area = 0.5 * cr.sum()
    cx = ((x + x1) * cr).sum() / (6.0 * area)
    cy = ((y + y1) * cr).sum() / (6.0 * area)
    ixx = ((x * x + x * x1 + x1 * x1) * cr).sum() / 12.0
    iyy = ((y * y + y * y1 + y1 * y1) * cr).sum() / 12.0
    ixy = ((x * y1 + 2 * x * y + 2 * x1 * y1 + x1 * y) * cr).sum() / 24.0
    mu = (ixx / area - cx * cx, ixy / area - cx * cy, iyy / area - cy * cy)
    return float(area), np.array([cx, cy]), mu
