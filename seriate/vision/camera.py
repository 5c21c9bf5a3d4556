"""One eye camera: follows a link's world pose and renders with PyBullet's TinyRenderer.

The link frame is the camera frame: the eye sits at the link origin, looks along the link's +X
and has the link's +Z as image up (the humanoid's ``left_eye`` / ``right_eye``). Each render
returns the colour image, the depth buffer and the segmentation mask (body and link per pixel).

Before rendering, the pose is checked: a non-finite pose is refused, and so is an eye with
collision geometry closer than ``near_clearance`` inside its view (TinyRenderer can hang when
the camera sits inside geometry); both raise :class:`VisionError`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pybullet as p

from .config import CameraConfig
from .errors import VisionError

PROBE_LENGTH = 0.25  # [m] length of the clearance rays
PROBE_MARGIN = 0.05  # [m] broadphase query beyond near_clearance: boxes move a step late (< 1 cm)


@dataclass(frozen=True)
class EyeImage:
    rgb: np.ndarray  # (H, W, 4) uint8
    depth: np.ndarray  # (H, W) float32, OpenGL depth buffer in [0, 1]
    seg: np.ndarray  # (H, W) int32, body + ((link + 1) << 24), -1 background
    eye: np.ndarray  # (3,) world position [m]
    forward: np.ndarray  # (3,) optical axis (unit)
    up: np.ndarray  # (3,) image up (unit)


def check_resolution(width: int, height: int) -> None:
    for name, v in (("width", width), ("height", height)):
        if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v <= 0:
            raise VisionError(f"camera {name} = {v!r} px: the resolution must be a whole number >= 1")


def check_frame_rate(fps: float, time_step: float) -> None:
    """The camera cannot sample faster than the simulation steps."""
    if not np.isfinite(fps) or fps <= 0:
        raise VisionError(f"camera.fps = {fps!r}: expected a frame rate > 0 Hz")
    if fps * time_step > 1.0 + 1e-9:
        raise VisionError(
            f"camera.fps = {fps} Hz is above the simulation rate {1.0 / time_step:.6g} Hz "
            f"(world.time_step = {time_step} s); use at most {1.0 / time_step:.6g} Hz"
        )


def frustum_directions(forward: np.ndarray, up: np.ndarray, fov_deg: float, aspect: float) -> np.ndarray:
    """Unit directions of the view's centre, corners and edge midpoints, (9, 3)."""
    right = np.cross(forward, up)
    ty = np.tan(np.deg2rad(fov_deg) / 2.0)
    tx = ty * aspect
    dirs = [forward + a * tx * right + b * ty * up for a in (-1, 0, 1) for b in (-1, 0, 1)]
    d = np.array(dirs)
    return d / np.linalg.norm(d, axis=1, keepdims=True)


class EyeCamera:
    """The camera of one eye link (``body_id``, ``link_index``) of the simulation ``client``."""

    def __init__(
        self, client: int, body_id: int, link_index: int, name: str, cfg: CameraConfig,
        probe_bodies: tuple[int, ...] = (),
    ):
        """``probe_bodies``: bodies rays do not see (collision filter mask 0, e.g. the robots),
        checked for clearance with closest-point queries instead."""
        check_resolution(cfg.width, cfg.height)
        self.client, self.body_id, self.link_index, self.name, self.cfg = (
            client, body_id, link_index, name, cfg,
        )
        self.probe_bodies = tuple(probe_bodies)
        self.own = (body_id, link_index)
        self.aspect = cfg.width / cfg.height
        ty = np.tan(np.deg2rad(cfg.fov) / 2.0)
        self.cos_view = 1.0 / np.sqrt(1.0 + ty**2 * (1.0 + self.aspect**2))  # frustum corner angle
        self._probe = (  # a sphere of radius near_clearance, queried at the eye
            p.createCollisionShape(p.GEOM_SPHERE, radius=cfg.near_clearance, physicsClientId=client)
            if self.probe_bodies else -1
        )
        self.projection = p.computeProjectionMatrixFOV(
            cfg.fov, self.aspect, cfg.near, cfg.far, physicsClientId=client
        )

    def pose(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Eye position [m], optical axis and image up (world frame) from the link's pose."""
        try:
            if self.link_index < 0:
                pos, orn = p.getBasePositionAndOrientation(self.body_id, physicsClientId=self.client)
            else:
                st = p.getLinkState(
                    self.body_id, self.link_index, computeForwardKinematics=1, physicsClientId=self.client
                )
                pos, orn = st[4], st[5]
        except p.error as exc:
            raise VisionError(f"eye {self.name!r}: cannot read the link pose ({exc})") from None
        return pose_axes(pos, orn, self.name)

    def check_clearance(self, eye: np.ndarray, forward: np.ndarray, up: np.ndarray) -> None:
        """Refuse when collision geometry in view is within ``near_clearance`` of the eye, or
        when the eye sits inside a shape.

        Bodies rays see (cups, table): only when the broadphase has one within
        ``near_clearance + PROBE_MARGIN`` of the eye (its boxes are a physics step old), rays go
        out from the eye along the view's centre, corners and edge midpoints, and come back in
        along the same lines from PROBE_LENGTH away. A surface the inward ray meets but the
        outward ray does not (a ray starting inside a shape does not hit it) means the eye is
        inside that shape. ``probe_bodies`` (the robots): a closest-point query each, always.
        """
        c = self.cfg.near_clearance
        r = c + PROBE_MARGIN
        near = p.getOverlappingObjects((eye - r).tolist(), (eye + r).tolist(), physicsClientId=self.client)
        if near and any(b not in self.probe_bodies for b, _ in near):
            self._check_rays(eye, forward, up)
        for body in self.probe_bodies:
            pts = p.getClosestPoints(
                bodyA=-1, bodyB=body, distance=0.0, collisionShapeA=self._probe,
                collisionShapePositionA=eye.tolist(), physicsClientId=self.client,
            )
            for pt in pts:
                if (body, pt[4]) == self.own:
                    continue
                v = np.asarray(pt[6]) - eye
                dist = float(np.linalg.norm(v))
                if pt[8] < -c:  # penetration deeper than the probe's radius: the eye is inside
                    self._refuse(eye, (body, pt[4]), 0.0, "around the eye: the eye is inside it")
                if v @ forward >= self.cos_view * dist:  # in the view cone (or at the eye)
                    self._refuse(eye, (body, pt[4]), dist, "closer than camera.near_clearance = " f"{c * 1000:.1f} mm")

    def _check_rays(self, eye: np.ndarray, forward: np.ndarray, up: np.ndarray) -> None:
        c = self.cfg.near_clearance
        length = max(PROBE_LENGTH, 2.0 * c)
        d = frustum_directions(forward, up, self.cfg.fov, self.aspect)
        far_pts = eye + length * d
        near_pts = np.repeat(eye[None], len(d), axis=0)
        hits = p.rayTestBatch(
            np.vstack([near_pts, far_pts]).tolist(), np.vstack([far_pts, near_pts]).tolist(),
            physicsClientId=self.client,
        )
        own = self.own
        k = len(d)
        for i in range(k):
            out, back = hits[i], hits[k + i]
            d_out = out[2] * length if out[0] >= 0 and (out[0], out[1]) != own else np.inf
            d_in = (1.0 - back[2]) * length if back[0] >= 0 and (back[0], back[1]) != own else np.inf
            if d_out < c:
                self._refuse(eye, out, d_out, "closer than camera.near_clearance = " f"{c * 1000:.1f} mm")
            if d_in < d_out - 1e-6:
                self._refuse(eye, back, d_in, "around the eye: the eye is inside it")

    def _refuse(self, eye: np.ndarray, hit, dist: float, what: str) -> None:
        raise VisionError(
            f"eye {self.name!r} at {np.round(eye, 4).tolist()} m: geometry (body {hit[0]}, link "
            f"{hit[1]}) {dist * 1000:.1f} mm away in its view, {what}; TinyRenderer cannot render "
            f"from inside geometry (camera.near_clearance = {self.cfg.near_clearance * 1000:.1f} mm): "
            "move the eye or the object"
        )

    def render(self, previous: EyeImage | None = None) -> EyeImage:
        """The eye's image of the scene now. ``previous``: this eye's last image, when nothing
        TinyRenderer draws has moved since it was drawn (``CameraSource.scene_key``): it is
        returned instead of drawing the same pixels again, if the eye's pose is exactly the
        one it was drawn from. The pose is read and the clearance checked every time."""
        eye, forward, up = self.pose()
        self.check_clearance(eye, forward, up)
        if (previous is not None and np.array_equal(previous.eye, eye) and np.array_equal(previous.forward, forward)
                and np.array_equal(previous.up, up)):
            return previous
        return self.draw(eye, forward, up)

    def draw(self, eye: np.ndarray, forward: np.ndarray, up: np.ndarray) -> EyeImage:
        """TinyRenderer's colour, depth and segmentation images from the eye pose given (no
        clearance check: ``render``). The arrays are read-only: an image may be handed out again
        (``render(previous)``), so whoever wants to change one works on a copy."""
        view = p.computeViewMatrix(
            eye.tolist(), (eye + forward).tolist(), up.tolist(), physicsClientId=self.client
        )
        cfg = self.cfg
        try:
            _w, _h, rgb, depth, seg = p.getCameraImage(
                cfg.width,
                cfg.height,
                view,
                self.projection,
                renderer=p.ER_TINY_RENDERER,
                flags=p.ER_SEGMENTATION_MASK_OBJECT_AND_LINKINDEX,
                lightAmbientCoeff=cfg.light_ambient,
                lightDiffuseCoeff=cfg.light_diffuse,
                lightSpecularCoeff=0.0,
                shadow=0,
                physicsClientId=self.client,
            )
        except p.error as exc:
            raise VisionError(f"eye {self.name!r}: rendering failed ({exc})") from None
        h, w = cfg.height, cfg.width
        arrays = (np.asarray(rgb, dtype=np.uint8).reshape(h, w, 4), np.asarray(depth, dtype=np.float32).reshape(h, w),
                  np.asarray(seg, dtype=np.int32).reshape(h, w), eye, forward, up)
        for a in arrays:
            a.flags.writeable = False
        return EyeImage(*arrays)


def pose_axes(pos, orn, name: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(position, +X axis, +Z axis) of a pose; refuses non-finite poses with a VisionError."""
    pos = np.asarray(pos, dtype=float)
    q = np.asarray(orn, dtype=float)
    if not (np.all(np.isfinite(pos)) and np.all(np.isfinite(q))) or np.linalg.norm(q) < 1e-9:
        raise VisionError(
            f"eye {name!r}: camera pose is not finite (position {pos.tolist()}, orientation "
            f"{q.tolist()}); the simulation state is broken (NaN) upstream"
        )
    R = np.asarray(p.getMatrixFromQuaternion((q / np.linalg.norm(q)).tolist())).reshape(3, 3)
    return pos, R[:, 0].copy(), R[:, 2].copy()
