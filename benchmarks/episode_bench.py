"""Wall time of one whole 5-cup episode, headless on one core, against its simulated duration.

The caretaker demonstrates a full seriation, the child watches through its camera (or the
ground-truth source with --source ground_truth), learns, and imitates with multiple constraint
satisfaction. The table splits the wall time into physics (PyBullet steps), rendering
(TinyRenderer), feature extraction, the model (attention, recognition, cell assemblies,
perception and retrieval) and IK + control (the rest: kinematic solvers, primitives, world
states), and gives the process's CPU time (what the wall time would be on an idle core). The
module imports (once per process) are left out: an untimed 2-cup episode runs first. Last
line: one JSON object with ratio = wall time / simulated time, cpu_ratio, and target 0.2. The
camera frames drawn and reused per phase (a frame whose scene is exactly the last drawn one
reuses its images and measurement: ``CameraSource.scene_key``) are given too.

    OMP_NUM_THREADS=1 python benchmarks/episode_bench.py [--cups 5] [--seed 0] [--set camera.eyes=left] [--rerun]

--rerun: the episode also gathers its Rerun recording (``seriate demo --rerun``; needs the
viewer extra) and writes it to a temporary episode.rrd; the recording's cost (gathering while
the episode runs + writing) is given against the episode's own wall time (target at most 10 %),
and the one-off import of rerun-sdk beside it.
"""

from __future__ import annotations

import argparse
import json
import os
import sys

os.environ.setdefault("OMP_NUM_THREADS", "1")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cups", type=int, default=5)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--model", default="mcs", choices=("forward", "callback", "mcs"))
    ap.add_argument("--source", default="camera", choices=("camera", "ground_truth"))
    ap.add_argument("--no-warmup", action="store_true",
                    help="count the module imports too (by default a 2-cup ground-truth episode runs first, untimed)")
    ap.add_argument("--rerun", action="store_true",
                    help="also gather and write the episode's Rerun recording; report its cost")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                    help="a configuration override, e.g. camera.imitation_fps=30 (TOML value syntax)")
    args = ap.parse_args(argv)
    if hasattr(os, "sched_setaffinity"):
        try:
            os.sched_setaffinity(0, {sorted(os.sched_getaffinity(0))[0]})  # one core
        except OSError:
            pass
    from seriate.config import load_config
    from seriate.episode import run_episode

    import time

    import tomllib

    overrides = {"world.n_cups": args.cups, "camera.source": args.source}
    for item in args.set:
        key, _, value = item.partition("=")
        try:
            overrides[key.strip()] = tomllib.loads(f"v = {value}")["v"]
        except tomllib.TOMLDecodeError:  # a bare word: a string
            overrides[key.strip()] = value.strip()
    cfg = load_config(None, overrides)
    if not args.no_warmup:  # imports (pinocchio, scipy, the solvers: ~1 s once per process), untimed
        import seriate.vision.eyes  # noqa: F401

        run_episode(load_config(None, {"world.n_cups": 2, "camera.source": "ground_truth"}), "mcs", 0)
    tape = None
    if args.rerun:
        from seriate.recording import Tape
        from seriate.recording.rerun_log import require_rerun

        t0 = time.perf_counter()
        require_rerun()
        tape = Tape(import_time=time.perf_counter() - t0)
    from seriate.vision import eyes

    cameras = []  # the episode's camera sources, for their counts of frames drawn and reused
    made = eyes.CameraSource.__init__

    def counted(self, *a, **kw):
        made(self, *a, **kw)
        cameras.append(self)
    eyes.CameraSource.__init__ = counted
    cpu0 = time.process_time()
    res = run_episode(cfg, args.model, args.seed, keep_log=args.rerun, tape=tape)
    cpu = time.process_time() - cpu0  # [s] this process's CPU time: the wall time on an idle core
    rec = {}
    if tape is not None:
        import tempfile
        from pathlib import Path

        from seriate.recording.rerun_log import write_recording

        with tempfile.TemporaryDirectory() as tmp:
            size = write_recording(Path(tmp) / "episode.rrd", tape, res, res.watched).stat().st_size
        episode_wall = res.timings.total - tape.capture_time  # the episode without its recording
        cost = tape.capture_time + tape.write_time
        rec = {"rerun": True, "capture_s": round(tape.capture_time, 3), "write_s": round(tape.write_time, 3),
               "import_s": round(tape.import_time, 3), "recording_s": round(cost, 3),
               "episode_wall_s": round(episode_wall, 3), "recording_share": round(cost / episode_wall, 4),
               "recording_share_with_import": round((cost + tape.import_time) / episode_wall, 4),
               "rrd_mb": round(size / 1e6, 2), "recording_target": 0.10}
    t = res.timings
    sim = res.simulated_time
    rows = [("physics", t.physics), ("rendering", t.rendering), ("features", t.features),
            ("model", t.model), ("IK + control", t.ik_and_control), ("total", t.total)]
    print(f"episode: {args.cups} cups, seed {args.seed}, {args.model}, {args.source}: "
          f"{sim:.1f} s simulated (demonstration {res.demo_time:.1f} s, imitation {res.imitation_time:.1f} s)")
    print(f"outcome: {'complete seriation' if res.complete else 'not complete'}; {res.actions_text()}")
    cam = cfg.camera
    print(f"camera: {cam.width} x {cam.height}; demonstration {cam.fps:g} frames/s, eyes {cam.eyes}; "
          f"imitation {cam.imitation_fps:g} frames/s, eyes {cam.imitation_eyes}")
    print(f"{'stage':<14}{'wall [s]':>10}{'share':>8}{'/ sim':>8}")
    for name, v in rows:
        print(f"{name:<14}{v:>10.2f}{v / t.total if t.total else 0:>8.2f}{v / sim if sim else 0:>8.3f}")
    demo_wall, imit_wall = t.demonstration, t.total - t.demonstration
    for name, w, s in (("demonstration", demo_wall, res.demo_time), ("imitation", imit_wall, res.imitation_time)):
        print(f"{name:<14}{w:>10.2f}{w / t.total if t.total else 0:>8.2f}{w / s if s else 0:>8.3f}"
              f"   ({s:.1f} s simulated)")
    ratio = t.total / sim if sim else float("inf")
    print(f"{'CPU time':<14}{cpu:>10.2f}{cpu / t.total if t.total else 0:>8.2f}{cpu / sim if sim else 0:>8.3f}"
          "   (wall exceeds CPU when the machine is shared)")
    drawn, reused = [c.drawn for c in cameras], [c.reused for c in cameras]
    if cameras:  # a frame whose scene is exactly the last drawn one reuses its images (CameraSource)
        print("camera frames: " + "; ".join(f"{ph} {d} drawn, {r} reused" for ph, d, r in
                                            zip(("demonstration", "imitation"), drawn, reused)))
    if rec:
        print(f"recording     {rec['recording_s']:>10.2f}{rec['recording_share']:>8.3f}   of the episode's "
              f"{rec['episode_wall_s']:.2f} s (gather {rec['capture_s']:.2f} s + write {rec['write_s']:.2f} s; "
              f"target <= 0.10); rerun import {rec['import_s']:.2f} s once; {rec['rrd_mb']:.1f} MB")
    print(json.dumps({"benchmark": "episode_bench", "cups": args.cups, "source": args.source, **rec,
                      "simulated_s": round(sim, 3), "wall_s": round(t.total, 3),
                      "physics_s": round(t.physics, 3), "rendering_s": round(t.rendering, 3),
                      "features_s": round(t.features, 3), "model_s": round(t.model, 3),
                      "ik_control_s": round(t.ik_and_control, 3), "cpu_s": round(cpu, 3),
                      "cpu_ratio": round(cpu / sim, 4) if sim else None, "complete": res.complete,
                      "demo_s": round(res.demo_time, 3), "demo_wall_s": round(demo_wall, 3),
                      "imitation_s": round(res.imitation_time, 3), "imitation_wall_s": round(imit_wall, 3),
                      "fps": cam.fps, "eyes": cam.eyes, "imitation_fps": cam.imitation_fps,
                      "imitation_eyes": cam.imitation_eyes, "frames_drawn": drawn, "frames_reused": reused, "load": round(os.getloadavg()[0], 2),
                      "ratio": round(ratio, 4), "target": 0.2}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
