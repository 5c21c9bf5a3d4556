"""Frames per second of the child's eyes: TinyRenderer alone vs rendering + feature extraction.

The world's scene (5 cups, seed 0) with the child's arms forward, so that the 5 cups and the
4 hands are all in view; both eyes render at 128 x 96 (configurable). "render" is what every
camera pays anyway (pose, clearance check, p.getCameraImage of both eyes); "render + extract"
is one full FeatureFrame (render, then measure_eyes, units, contexts, skin, gaze). The two are
timed in alternating blocks in the same run and the medians of the per-frame times compared.
Target: extraction adds at most 15 % to the rendering time (ratio <= 1.15).

    python benchmarks/vision_bench.py [--frames 40] [--rounds 6] [--width 128 --height 96]
"""

from __future__ import annotations

import argparse
import json
import statistics
import time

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
    ap.add_argument("--frames", type=int, default=40, help="frames per timed block")
    ap.add_argument("--rounds", type=int, default=6, help="alternating blocks per mode")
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
    cam = CameraSource(watch_from_scene(scene), cfg, scene.dt)
    frame = cam.capture(0.0)
    in_view = int(frame.visible.sum())

    def block(fn) -> list[float]:
        out = []
        for k in range(args.frames):
            t0 = time.perf_counter()
            fn(k)
            out.append(time.perf_counter() - t0)
        return out

    render, full, extract = [], [], []
    for _ in range(args.rounds):
        render += block(lambda k: cam.render())
        full += block(lambda k: cam.capture(k / cfg.fps))
        images = cam.render()
        extract += block(lambda k: cam.extract(images))
    r, f, e = (statistics.median(x) for x in (render, full, extract))
    scene.close()

    print(f"vision_bench: {args.width}x{args.height}, {len(cam.cameras)} eyes, {in_view} of {frame.n} objects in view "
          f"({', '.join(i for i, v in zip(frame.object_ids, frame.visible) if v)})")
    print(f"{'mode':<22}{'ms/frame':>10}{'frames/s':>10}")
    print(f"{'render':<22}{r * 1e3:>10.3f}{1 / r:>10.1f}")
    print(f"{'render + extract':<22}{f * 1e3:>10.3f}{1 / f:>10.1f}")
    print(f"{'extract alone':<22}{e * 1e3:>10.3f}{1 / e:>10.1f}")
    ratio = f / r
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
