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
    """Renders every child eye at each frame and extracts the feature channels from the images."""

    label = "camera"

    def __init__(self, watch: Watch, cfg: CameraConfig, time_step: float):
        super().__init__(watch, cfg, time_step)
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

    def render(self) -> list[EyeImage]:
        """Render every eye (no feature extraction)."""
        self.refresh_kinematics()  # TinyRenderer draws the links' kept transforms
        self.last_images = [c.render() for c in self.cameras]
        return self.last_images

    def extract(self, images: list[EyeImage]) -> Measurement:
        """Feature extraction from rendered images (pure numpy)."""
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
