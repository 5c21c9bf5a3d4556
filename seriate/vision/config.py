"""Configuration of the child's eye cameras and feature channels (owner: vision)."""

from __future__ import annotations

from dataclasses import dataclass

from ..configbase import param


@dataclass
class CameraConfig:
    width: int = param(128, lo=1, hi=1024, unit="px", doc="image width")
    height: int = param(96, lo=1, hi=1024, unit="px", doc="image height")
    fps: float = param(30.0, lo=0.0, lo_open=True, hi=240.0, unit="Hz", doc="frames per second of simulated time")
    fov: float = param(60.0, lo=10.0, hi=150.0, unit="deg", doc="vertical field of view")
    source: str = param("camera", choices=("camera", "ground_truth"), doc="where FeatureFrames come from")
