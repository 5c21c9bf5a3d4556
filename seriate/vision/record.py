"""Record what the child perceives while the caretaker demonstrates: one FeatureFrame stream.

:class:`FeatureTap` is an ``on_step`` callback for ``seriate.world.demonstration.
run_demonstration``: it polls the configured frame source (``camera.source``: the eye cameras or
the ground truth) and records every frame; ``save(path)`` writes the ``.npz`` stream that
``seriate.vision.stream.load_stream`` replays (the model runs on it without the simulator).

``python -m seriate.vision.record --out features.npz`` runs one demonstration headless with a
tap (HELP / add_arguments / run: the shape of a ``seriate`` subcommand).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

from ..configbase import to_dict
from .config import CameraConfig
from .frame import FeatureFrame
from .stream import StreamRecorder

STREAM_FILE = "features.npz"
HELP = "run a demonstration and record the child's FeatureFrames (eye cameras or ground truth) to a .npz stream"


class FeatureTap:
    """Polls a frame source of ``scene`` after every control step and records its frames."""

    def __init__(self, scene, cfg: CameraConfig, meta: dict | None = None):
        from . import source_from_scene

        self.source = source_from_scene(scene, cfg, scene.dt)
        self.recorder = StreamRecorder(meta={"camera": to_dict(cfg), **(meta or {})})

    @property
    def frames(self) -> list[FeatureFrame]:
        return self.recorder.frames

    def __call__(self, scene) -> None:
        frame = self.source.poll(scene.time)
        if frame is not None:
            self.recorder.add(frame)

    def save(self, path: str | Path) -> Path:
        return self.recorder.save(path)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--out", default=STREAM_FILE, metavar="FILE",
                        help=f"stream file, .npz added to another suffix; in a folder: FOLDER/{STREAM_FILE} "
                             f"(default {STREAM_FILE})")
    parser.add_argument("--source", default=None, help="camera or ground_truth (default: camera.source)")
    parser.add_argument("--cups", type=int, default=None, metavar="N", help="number of cups, 2..8 (default 5)")
    parser.add_argument("--strategy", default=None, help="seriation, pairing, pot or subassembly")
    parser.add_argument("--seed", type=int, default=None, help="seed of the random layout (default 0)")
    parser.add_argument("--config", default=None, metavar="FILE", help="TOML configuration file")


def run(args) -> int:
    from ..config import load_config
    from ..outpath import output_file
    from ..world.demonstration import plan_demonstration, run_demonstration
    from ..world.scene import build_scene
    from ..world.state import world_state

    cfg = load_config(args.config, {
        "world.n_cups": args.cups, "demo.strategy": args.strategy, "world.seed": args.seed,
        "camera.source": args.source,
    })
    out = output_file(args.out, STREAM_FILE, ".npz", "feature stream")  # before the demonstration
    wall0 = time.perf_counter()
    scene = build_scene(cfg.world)
    try:
        tap = FeatureTap(scene, cfg.camera, meta={"world": to_dict(cfg.world), "demo": to_dict(cfg.demo)})
        plan = plan_demonstration(cfg.demo.strategy, world_state(scene), cfg.demo)
        result = run_demonstration(scene, plan, cfg.control.solver, cfg.demo, cfg.control, on_step=tap)
    finally:
        scene.close()
    path = tap.save(out)
    wall = time.perf_counter() - wall0
    frames = tap.frames
    vis = np.mean([f.visible.mean() for f in frames]) if frames else 0.0
    print(f"{cfg.demo.strategy} with {cfg.world.n_cups} cups: {len(frames)} frames from the "
          f"{cfg.camera.source} source over {result.duration:.1f} s simulated in {wall:.1f} s "
          f"({100 * vis:.0f} % of objects visible on average)")
    print(f"feature stream: {path}")
    sys.stdout.flush()
    return 0


def main(argv: list[str] | None = None) -> int:
    from ..errors import SeriateError

    parser = argparse.ArgumentParser(prog="python -m seriate.vision.record", description=HELP)
    add_arguments(parser)
    try:
        return run(parser.parse_args(argv))
    except SeriateError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    raise SystemExit(main())
