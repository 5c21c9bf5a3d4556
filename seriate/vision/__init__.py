"""The child's eyes and feature channels: FeatureFrames from TinyRenderer images or ground truth.

``make_source(watch, cfg, time_step)`` gives the frame source ``cfg.source`` names; its
``poll(t)`` returns a :class:`FeatureFrame` when one is due. ``watch_from_scene`` builds the
watch list from a ``seriate.world`` Scene; ``stream`` records and replays frames.

Only ``frame`` (the FeatureFrame interface, numpy alone) is imported with the package; every
other name is imported on first use (PEP 562), so that ``import seriate.vision.frame`` (the model
does) imports no PyBullet.
"""

from __future__ import annotations

from importlib import import_module

from .frame import FEATURES, FeatureFrame

_LAZY = {  # public name: the submodule that defines it
    "CameraConfig": "config", "VisionError": "errors", "ObjectRef": "objects",
    "FrameSource": "source", "LinkRef": "watch", "Watch": "watch", "watch_from_scene": "watch",
}


def __getattr__(name: str):
    if name in _LAZY:
        value = getattr(import_module(f".{_LAZY[name]}", __name__), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def make_source(watch, cfg, time_step: float):
    """A CameraSource (``cfg.source == "camera"``) or a GroundTruthSource (a FrameSource)."""
    if cfg.source == "ground_truth":
        from .ground_truth import GroundTruthSource

        return GroundTruthSource(watch, cfg, time_step)
    from .eyes import CameraSource

    return CameraSource(watch, cfg, time_step)


def source_from_scene(scene, cfg, time_step: float):
    """The frame source of ``cfg`` (a CameraConfig) watching a ``seriate.world`` Scene's cups and hands."""
    from .watch import watch_from_scene

    return make_source(watch_from_scene(scene, cfg.eyes), cfg, time_step)


__all__ = [
    "CameraConfig", "FEATURES", "FeatureFrame", "FrameSource", "LinkRef", "ObjectRef",
    "VisionError", "Watch", "make_source", "source_from_scene", "watch_from_scene",
]
