"""What both frame sources share: the frame clock, motion from successive frames, assembly.

A source (``CameraSource`` in ``eyes.py``, ``GroundTruthSource`` in ``ground_truth.py``) measures
per-object colour, centre, extents, silhouette shape, taper and contact colour; ``FrameSource``
turns them into a :class:`FeatureFrame` (eqs. 1, 2) and keeps the previous frame's centres for
the motion channel. ``poll(t)`` returns a frame when one is due at ``cfg.fps`` of simulated time.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from dataclasses import dataclass

import numpy as np
import pybullet as p

from .camera import check_frame_rate, check_resolution
from .config import CameraConfig
from .features import encode_units, is_skin
from .frame import FeatureFrame
from .watch import Watch


@dataclass
class Measurement:
    """Per-object measurements of one frame, (n, ...) arrays; rows of invisible objects unused."""

    visible: np.ndarray  # (n,) bool
    colour: np.ndarray  # (n, 3) [0, 1]
    centre: np.ndarray  # (n, 3) world [m]
    extent: np.ndarray  # (n, 3) world-axis extents [m]
    orient: np.ndarray  # (n, 2) elongation * (cos 2 theta, sin 2 theta), image principal axis
    elongation: np.ndarray  # (n,) [0, 1] of the silhouette
    compactness: np.ndarray  # (n,) [0, 1] silhouette area / its support hexagon's
    taper: np.ndarray  # (n,) [-1, 1]
    contact_colour: np.ndarray  # (n, 3) [0, 1], eq. 2
    head_visible: bool  # the caretaker's head is in view
    velocity: np.ndarray | None = None  # (n, 3) [m/s]; None = from successive frames


class FrameSource(ABC):
    """Base of the frame sources: subclasses implement ``measure() -> Measurement``."""

    label = "camera"

    def __init__(self, watch: Watch, cfg: CameraConfig, time_step: float):
        check_resolution(cfg.width, cfg.height)
        check_frame_rate(cfg.fps, time_step)
        self.watch, self.cfg, self.time_step = watch, cfg, time_step
        self.client = watch.client
        self.object_ids = tuple(o.object_id for o in watch.objects)
        self.kinds = tuple(o.kind for o in watch.objects)
        self._next_t: float | None = None
        self._prev_t: float | None = None
        self._prev_centre = np.full((len(self.object_ids), 3), np.nan)
        self._velocity = np.zeros((len(self.object_ids), 3))  # [m/s] low-passed (motion_tau)
        self._fresh = np.ones(len(self.object_ids), bool)  # no velocity measured since (re)appearing

    @abstractmethod
    def measure(self) -> Measurement:
        """Per-object measurements of the simulator's current state."""

    def refresh_kinematics(self) -> None:
        """Bring every robot's link transforms up to its joints before the world is read.

        PyBullet keeps each link's world transform as of the last physics sub-step's start, a
        step behind its joints (a moving hand by up to ~4 mm), until something asks for forward
        kinematics (``getLinkState(computeForwardKinematics=1)``), which updates every link of
        the body. Rendering, ``getAABB`` and ray tests read those kept transforms, so without
        this what the child saw depended on whoever else had asked (a demonstration's log, the
        servo, the narrator). One forward-kinematics pass per robot; the physics is unchanged."""
        for body in self.watch.robot_bodies:
            p.getLinkState(body, 0, computeForwardKinematics=1, physicsClientId=self.client)

    def poll(self, t: float) -> FeatureFrame | None:
        """A frame if one is due at simulated time ``t`` [s] (every 1 / fps), else None."""
        period = 1.0 / self.cfg.fps
        if self._next_t is None:
            self._next_t = t
        if t + 0.5 * self.time_step < self._next_t:
            return None
        while self._next_t <= t + 0.5 * self.time_step:
            self._next_t += period
        return self.capture(t)

    def capture(self, t: float) -> FeatureFrame:
        """The frame for the simulator's current state at time ``t`` [s]."""
        return self.frame(t, self.measure())

    def frame(self, t: float, m: Measurement) -> FeatureFrame:
        """The frame of measurement ``m`` taken at time ``t`` [s].

        Motion: the velocity (from the centres of successive frames, or the measured one) through
        a first-order low-pass of time constant ``cfg.motion_tau``, i.e. the velocity of the
        low-passed centre (a silhouette cut differently from frame to frame does not make the
        object jump); 0 for an object just come into view; the filter starts at the first velocity
        measured after that (no lag on a steady movement).
        """
        vis = m.visible
        dt = (t - self._prev_t) if self._prev_t is not None else 0.0
        known = vis & np.isfinite(self._prev_centre).all(axis=1) & (dt > 0)
        if m.velocity is not None:
            raw = m.velocity
        else:  # motion from successive frames
            raw = (m.centre - self._prev_centre) / (dt if dt > 0 else 1.0)
        tau = self.cfg.motion_tau
        alpha = 1.0 - np.exp(-dt / tau) if tau > 0 else 1.0  # [0, 1] weight of the newest velocity
        filtered = np.where(self._fresh[:, None], raw, self._velocity + alpha * (raw - self._velocity))
        vel = np.where(known[:, None], filtered, 0.0)
        self._velocity = vel
        self._fresh = ~known
        self._prev_t = t
        self._prev_centre = np.where(vis[:, None], m.centre, np.nan)
        return assemble(self, t, m, vel)


def assemble(src: FrameSource, t: float, m: Measurement, velocity: np.ndarray) -> FeatureFrame:
    cfg, vis = src.cfg, m.visible
    units = encode_units(
        m.colour, m.centre, velocity, m.extent, m.orient, m.elongation, m.compactness, m.taper, vis, cfg
    )  # eq. 1
    n_vis = int(vis.sum())
    on = vis[:, None].astype(float)
    ctx = units[:, 2].sum(axis=0) / max(n_vis, 1)  # eq. 2: mean motion of all objects in view
    origin, direction = gaze_ray(src) if m.head_visible else (np.full(3, np.nan), np.full(3, np.nan))
    return FeatureFrame(
        t=float(t),
        object_ids=src.object_ids,
        kinds=src.kinds,
        visible=vis.copy(),
        units=units,
        colour_context=np.clip(m.contact_colour, 0.0, 1.0) * on,
        motion_context=ctx * on,
        skin=is_skin(m.colour, cfg) & vis,
        positions=np.where(vis[:, None], m.centre, np.nan),
        gaze_origin=origin,
        gaze_direction=direction,
        source=src.label,
    )


def link_pose(client: int, body: int, link: int) -> tuple[tuple, tuple]:
    """World pose (position, quaternion) of a link's URDF frame (base: its inertial frame)."""
    if link < 0:
        return p.getBasePositionAndOrientation(body, physicsClientId=client)
    st = p.getLinkState(body, link, computeForwardKinematics=1, physicsClientId=client)
    return st[4], st[5]


def gaze_ray(src: FrameSource) -> tuple[np.ndarray, np.ndarray]:
    """The caretaker's gaze: origin between its eyes, direction the mean optical axis (unit)."""
    eyes = src.watch.caretaker_eyes
    if not eyes:
        return np.full(3, np.nan), np.full(3, np.nan)
    states = []
    for body in dict.fromkeys(e.body_id for e in eyes):  # one forward-kinematics pass per body
        links = [e.link_index for e in eyes if e.body_id == body]
        states += p.getLinkStates(body, links, computeForwardKinematics=1, physicsClientId=src.client)
    px = py = pz = dx = dy = dz = 0.0
    for st in states:
        x, y, z, w = st[5]
        px, py, pz = px + st[4][0], py + st[4][1], pz + st[4][2]
        dx += 1.0 - 2.0 * (y * y + z * z)  # the link's +X axis
        dy += 2.0 * (x * y + z * w)
        dz += 2.0 * (x * z - y * w)
    pos, d = np.array((px, py, pz)), np.array((dx, dy, dz))
    n = float(np.linalg.norm(d))
    if not (np.isfinite(n) and n > 0 and all(map(math.isfinite, (px, py, pz)))):
        return np.full(3, np.nan), np.full(3, np.nan)
    return pos / len(eyes), d / n
