"""The child's eyes and feature channels: FeatureFrames from TinyRenderer images or ground truth.

``make_source(watch, cfg, time_step)`` gives the frame source ``cfg.source`` names; its
``poll(t)`` returns a :class:`FeatureFrame` when one is due. ``watch_from_scene`` builds the
watch list from a ``seriate.world`` Scene; ``stream`` records and replays frames.
"""

from __future__ import annotations

from .config import CameraConfig
from .errors import VisionError
from .frame import FEATURES, FeatureFrame
from .objects import ObjectRef
from .source import FrameSource
from .watch import LinkRef, Watch, watch_from_scene


def make_source(watch: Watch, cfg: CameraConfig, time_step: float) -> FrameSource:
    """A CameraSource (``cfg.source == "camera"``) or a GroundTruthSource."""
    if cfg.source == "ground_truth":
        from .ground_truth import GroundTruthSource

        return GroundTruthSource(watch, cfg, time_step)
    from .eyes import CameraSource

    return CameraSource(watch, cfg, time_step)


def source_from_scene(scene, cfg: CameraConfig, time_step: float) -> FrameSource:
    """The frame source of ``cfg`` watching a ``seriate.world`` Scene's cups and hands."""
    return make_source(watch_from_scene(scene, cfg.eyes), cfg, time_step)


__all__ = [
    "CameraConfig", "FEATURES", "FeatureFrame", "FrameSource", "LinkRef", "ObjectRef",
    "VisionError", "Watch", "make_source", "source_from_scene", "watch_from_scene",
]
