"""Frames per second of the child's eyes: TinyRenderer alone vs rendering + feature extraction.

The world's scene (5 cups, seed 0) with the child's arms forward, so that the 5 cups and the
4 hands are all in view; both eyes render at 128 x 96 (configurable). "render" is what every
camera pays anyway (pose, clearance check, p.getCameraImage of both eyes); "render + extract"
is one full FeatureFrame (render, then the feature extraction, units, contexts, skin, gaze) of
the same frames: every frame is timed after rendering and after extraction, and the ratio is
the median over frames of (render + extract) / render.
Target: extraction adds at most 15 % to the rendering time (ratio <= 1.15).

    python benchmarks/vision_bench.py [--frames 60] [--rounds 5] [--width 128 --height 96]
"""

from __future__ import annotations

import argparse
import json
import statistics
import time

import numpy as np
import pybullet as p

from seriate.robots import ARM_JOINTS
from seriate.vision import CameraConfig, watch_from_scene
from seriate.vision.eyes import CameraSource
from seriate.world.config import WorldConfig
from seriate.world.scene import build_scene

TARGET = 1.15
CHILD_ARMS_FORWARD = (-0.8, -0.6)  # [rad] shoulder pitch, elbow: the child's hands in view


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=60, help="frames per round")
    ap.add_argument("--rounds", type=int, default=5, help="rounds")
    ap.add_argument("--width", type=int, default=128)
    ap.add_argument("--height", type=int, default=96)
    args = ap.parse_args()

    scene = build_scene(WorldConfig(n_cups=5, seed=0))
    child = scene.robots["child"]
    for side in ("left", "right"):
        j = ARM_JOINTS[side]
        for name, q in zip((j[0], j[3]), CHILD_ARMS_FORWARD):
            p.resetJointState(child.body_id, child.joint_index[name], q, physicsClientId=scene.client)
    cfg = CameraConfig(width=args.width, height=args.height)
    cam = CameraSource(watch_from_scene(scene), cfg, scene.dt, reuse=False)  # a still scene: draw every frame
    frame = cam.capture(0.0)
    in_view = int(frame.visible.sum())

    # Per frame: render both eyes, then extract the features from those very images (cold
    # caches, as in use); the ratio is the median over frames of (render + extract) / render,
    # so that the load of a shared machine affects both sides of every sample alike.
    render, full, ratios = [], [], []
    for k in range(args.frames * args.rounds):
        t0 = time.perf_counter()
        images = cam.render()
        t1 = time.perf_counter()
        cam.frame(k / cfg.fps, cam.extract(images))
        t2 = time.perf_counter()
        render.append(t1 - t0)
        full.append(t2 - t0)
        ratios.append((t2 - t0) / (t1 - t0))
    r, f = statistics.median(render), statistics.median(full)
    e = statistics.median(np.subtract(full, render))
    ratio = statistics.median(ratios)
    scene.close()

    print(f"vision_bench: {args.width}x{args.height}, {len(cam.cameras)} eyes, {in_view} of {frame.n} objects in view "
          f"({', '.join(i for i, v in zip(frame.object_ids, frame.visible) if v)})")
    print(f"{'mode':<22}{'ms/frame':>10}{'frames/s':>10}")
    print(f"{'render':<22}{r * 1e3:>10.3f}{1 / r:>10.1f}")
    print(f"{'render + extract':<22}{f * 1e3:>10.3f}{1 / f:>10.1f}")
    print(f"{'extract':<22}{e * 1e3:>10.3f}{1 / e:>10.1f}")
    print(f"ratio (render + extract) / render = {ratio:.3f} (target <= {TARGET})")
    print(json.dumps({
        "width": args.width, "height": args.height, "eyes": len(cam.cameras), "objects_in_view": in_view,
        "render_ms": round(r * 1e3, 3), "render_extract_ms": round(f * 1e3, 3), "extract_ms": round(e * 1e3, 3),
        "render_fps": round(1 / r, 1), "render_extract_fps": round(1 / f, 1),
        "ratio": round(ratio, 4), "target": TARGET,
    }))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
