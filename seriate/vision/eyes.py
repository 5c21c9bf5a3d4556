"""The camera source: FeatureFrames from what the child's eyes render (TinyRenderer + numpy)."""

from __future__ import annotations

import numpy as np
import pybullet as p

from .camera import EyeCamera, EyeImage
from .config import CameraConfig
from .features import EyeMeasurement, FeatureExtractor, Rays, SegLut
from .source import FrameSource, Measurement
from .watch import Watch


class CameraSource(FrameSource):
    """Renders every child eye at each frame and extracts the feature channels from the images.

    A frame whose scene is exactly the last drawn one (``scene_key``: every body's base and
    link transforms, bit for bit) reuses that frame's images and their measurement instead of
    drawing and measuring the same pixels again (``reuse``; the clearance check still runs):
    while the caretaker pauses to say what it looks at, nothing in view moves for most of the
    frames. ``drawn`` / ``reused`` count the frames of each kind."""

    label = "camera"

    def __init__(self, watch: Watch, cfg: CameraConfig, time_step: float, reuse: bool = True):
        super().__init__(watch, cfg, time_step)
        self.reuse = reuse
        self.drawn = self.reused = 0
        self.last_reused = False  # the last render handed out last_images again
        self._drawn_key: tuple | None = None  # scene_key() of last_images
        self._measured: tuple | None = None  # (images, Measurement) of the last extraction
        self.cameras = [
            EyeCamera(watch.client, e.body_id, e.link_index, e.name, cfg, watch.robot_bodies)
            for e in watch.child_eyes
        ]
        n = len(watch.objects)
        groups = [[(o.body_id, o.link_index)] for o in watch.objects]
        groups.append([(h.body_id, h.link_index) for h in watch.caretaker_head])
        taken = {pair for g in groups for pair in g}
        groups.append([
            (b, lk) for b in watch.robot_bodies
            for lk in range(-1, p.getNumJoints(b, physicsClientId=watch.client)) if (b, lk) not in taken
        ])  # the "robot" label
        self.head_label = n
        self.lut = SegLut(groups, n, n_measured=n, n_counted=1)  # objects; the head counted; robot pixels: labels only
        self.rays = Rays.make(cfg.width, cfg.height, cfg.fov)
        self.radius = np.array([o.radius for o in watch.objects], dtype=float)
        self.container = np.array([o.kind == "cup" for o in watch.objects], dtype=bool)
        self.extractor = FeatureExtractor(
            self.lut, self.rays, cfg.near, cfg.far, self.radius, self.container, cfg.min_pixels, len(self.cameras)
        )
        self.last_images: list[EyeImage] = []
        self.last_measurement: EyeMeasurement | None = None  # of the last frame, all labels

    def scene_key(self) -> tuple:
        """What TinyRenderer draws from, as PyBullet reports it: per body (in the client's order)
        its id, its base pose and the world transform of each link (the transforms its visual
        shapes are drawn at, ``getLinkStates`` without forward kinematics: the kept ones the
        renderer reads). Two frames with equal keys (exact float equality) show the same images:
        the shapes' colours and local frames, the lights and the eyes' projection do not change
        during a run (code that changed a visual shape's colour, p.changeVisualShape, would need
        a new source or ``reuse=False``), and the eyes' poses are links of the key. The links' centre-of-mass frames
        are what PyBullet keeps (their URDF frames are computed from them, and were equal in 159
        more frames of the 5-cup demonstration). A tolerance would not do: poses within 1e-7 m or
        rad of the last frame's already changed the images in 7 of 26 frames of the 5-cup episode
        (benchmarks/README.md, episode_bench). ~50 us for the two humanoids and 5 cups, against
        ~3 ms an image."""
        c = self.client
        key = []
        for i in range(p.getNumBodies(physicsClientId=c)):
            b = p.getBodyUniqueId(i, physicsClientId=c)
            key.append(b)
            key.append(p.getBasePositionAndOrientation(b, physicsClientId=c))
            n = p.getNumJoints(b, physicsClientId=c)
            if n:
                key.append(tuple(st[:2] for st in p.getLinkStates(b, list(range(n)), physicsClientId=c)))
        return tuple(key)

    def render(self) -> list[EyeImage]:
        """Render every eye (no feature extraction); the last images again (the same list) when
        the scene is exactly the one they were drawn from (``reuse``, ``scene_key``)."""
        self.refresh_kinematics()  # TinyRenderer draws the links' kept transforms
        key = self.scene_key() if self.reuse else None
        if key is not None and key == self._drawn_key:
            images = [c.render(previous=im) for c, im in zip(self.cameras, self.last_images)]
            if all(a is b for a, b in zip(images, self.last_images)):
                self.reused += 1
                self.last_reused = True
                return self.last_images
        else:
            images = [c.render() for c in self.cameras]
        self.drawn += 1
        self.last_reused = False
        self.last_images, self._drawn_key = images, key
        return images

    def extract(self, images: list[EyeImage]) -> Measurement:
        """Feature extraction from rendered images (pure numpy); the last measurement again when
        ``images`` is the list it was measured from (``render`` reused it)."""
        if self._measured is not None and images is self._measured[0]:
            return self._measured[1]
        m = self._extract(images)
        self._measured = (images, m)
        return m

    def _extract(self, images: list[EyeImage]) -> Measurement:
        cfg = self.cfg
        f = self.extractor.measure(images)
        self.last_measurement = f
        n = len(self.object_ids)
        head_px = int(f.counted[:, 0].max())  # the caretaker's head (label n)
        return Measurement(
            visible=f.visible[:n],
            colour=f.colour[:n],
            centre=f.centre[:n],
            extent=f.extent[:n],
            orient=f.orient[:n],
            elongation=f.elongation[:n],
            compactness=f.compactness[:n],
            taper=f.taper[:n],
            contact_colour=f.contact_colour[:n],
            head_visible=bool(self.watch.caretaker_head) and head_px >= cfg.min_pixels,
        )

    def measure(self) -> Measurement:
        return self.extract(self.render())
