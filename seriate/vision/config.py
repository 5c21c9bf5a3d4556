"""Configuration of the child's eye cameras and feature channels (owner: vision).

Every normalisation constant of the external units (eq. 1) is a field here; docs/vision.md
explains how each feature is computed from them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..configbase import param
from ..errors import ConfigError


@dataclass
class CameraConfig:
    width: int = param(128, lo=1, hi=1024, unit="px", doc="image width")
    height: int = param(96, lo=1, hi=1024, unit="px", doc="image height")
    fps: float = param(30.0, lo=0.0, lo_open=True, hi=240.0, unit="Hz", doc="frames per second of simulated time")
    fov: float = param(60.0, lo=10.0, hi=150.0, unit="deg", doc="vertical field of view")
    source: str = param("camera", choices=("camera", "ground_truth"), doc="where FeatureFrames come from")
    eyes: str = param(
        "left", choices=("both", "left", "right"),
        doc="which of the child's eyes render while it watches (one eye: the same 20-seed live results as two, "
            "at half the rendering time; benchmarks/README.md, episode_bench)",
    )
    imitation_fps: float = param(
        10.0, lo=0.0, lo_open=True, hi=240.0, unit="Hz",
        doc="frames per second of simulated time while the child imitates (it decides at decision points; "
            "tracking and the animation need ~10)",
    )
    imitation_eyes: str = param(
        "left", choices=("both", "left", "right"), doc="which of the child's eyes render while it imitates",
    )
    near: float = param(0.01, lo=1e-3, hi=0.5, unit="m", doc="near clipping plane")
    far: float = param(4.0, lo=0.5, hi=50.0, unit="m", doc="far clipping plane")
    near_clearance: float = param(
        0.01, lo=1e-3, hi=0.5, unit="m",
        doc="refuse to render when collision geometry in view is closer to the eye than this",
    )
    min_pixels: int = param(
        12, lo=1, hi=100000, unit="px", doc="fewer pixels of an object in an eye: not visible there"
    )
    workspace_min: tuple = param(
        (-0.6, -0.6, 0.5), unit="m", doc="lower corner of the box location units are normalised over"
    )
    workspace_max: tuple = param(
        (0.6, 0.6, 1.3), unit="m", doc="upper corner of the box location units are normalised over"
    )
    max_speed: float = param(
        0.5, lo=0.01, hi=10.0, unit="m/s", doc="speed (per world axis) mapped to motion unit 1; 0 speed -> 0"
    )
    motion_tau: float = param(
        0.1, lo=0.0, hi=2.0, unit="s",
        doc="time constant of the first-order low-pass on each object's velocity (motion units); 0: raw "
            "frame-to-frame differences",
    )
    max_size: float = param(0.3, lo=0.01, hi=5.0, unit="m", doc="extent mapped to size unit 1")
    taper_gain: float = param(
        5.0, lo=0.1, hi=100.0, doc="gain on the relative top/bottom width difference (shape unit 3)"
    )
    light_ambient: float = param(0.9, lo=0.0, hi=1.0, doc="TinyRenderer ambient light coefficient")
    light_diffuse: float = param(0.2, lo=0.0, hi=1.0, doc="TinyRenderer diffuse light coefficient")
    skin_hue_max: float = param(50.0, lo=0.0, hi=180.0, unit="deg", doc="skin: hue in [0, this]")
    skin_sat_min: float = param(0.12, lo=0.0, hi=1.0, doc="skin: HSV saturation at least this")
    skin_sat_max: float = param(0.65, lo=0.0, hi=1.0, doc="skin: HSV saturation at most this")
    skin_val_min: float = param(0.3, lo=0.0, hi=1.0, doc="skin: HSV value at least this")

    def check(self) -> None:
        """Cross-field rules: the workspace box and the clipping planes."""
        lo, hi = self.workspace_min, self.workspace_max
        for name, box in (("workspace_min", lo), ("workspace_max", hi)):
            if len(box) != 3 or not all(
                isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) for v in box
            ):
                raise ConfigError(f"camera.{name} = {box!r}: expected three finite numbers [m]")
        if not all(a < b for a, b in zip(lo, hi)):
            raise ConfigError(
                f"camera.workspace_min {tuple(lo)} must be below camera.workspace_max {tuple(hi)} on every axis"
            )
        if self.near_clearance < self.near:
            raise ConfigError(
                f"camera.near_clearance = {self.near_clearance} m must be at least camera.near = {self.near} m"
            )
        if self.far <= self.near:
            raise ConfigError(f"camera.far = {self.far} m must be beyond camera.near = {self.near} m")
        if self.skin_sat_min >= self.skin_sat_max:
            raise ConfigError(
                f"camera.skin_sat_min = {self.skin_sat_min} must be below camera.skin_sat_max = {self.skin_sat_max}"
            )
