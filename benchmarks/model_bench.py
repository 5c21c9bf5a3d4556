"""Time per tick of the neural model against the number of cell assemblies.

The model (attention, recognition, cell assemblies, precedence learning: ``Observer.step``)
watches a scripted 5-cup demonstration (the FeatureFrames are made before timing) while holding
K cell assemblies, K = 10 ... 1000: the assemblies the demonstration makes plus copies of them
(same members, thresholds and places, so that they are satisfied, learn and decay like real
ones), made while watching its first 2 s. Each K is timed over the frames that follow, one
model tick each (the stream goes on in time: the model's layers run on their own clock of 1/30 s
since 0488cbe, so a jump in the frames' time is caught up tick by tick, and a timed run that
restarted the frames at t = 100 s paid 2941 ticks of silence in its first frame, 1.0-1.4 ms per
tick once spread over 180 frames: session 6). Best of ``--repeats`` runs, pinned to one core;
the figure is the process's CPU time per tick (``time.process_time``: the machine is shared, so
wall time, printed beside it, also counts waiting for the core).

Target: at most 1 ms per tick at 500 cell assemblies. The last line is one JSON object with the
figures; ``ratio`` is the time per tick at 500 CAs over the 1 ms target.

    python benchmarks/model_bench.py
"""

from __future__ import annotations

import argparse
import json
import os
import time

import numpy as np

from seriate.model import ModelConfig, Observer
from seriate.model.scripted import ScriptedDemonstration

SIZES = (10, 30, 100, 300, 500, 1000)
WARM = 60  # frames watched before timing (the real CAs), 2 s at 30 frames/s
TARGET_MS = 1.0  # [ms] per tick at 500 CAs


def populate(obs: Observer, frames, k: int, rng: np.random.Generator) -> None:
    """Run the demonstration once (the real CAs), then copy them until there are k."""
    for f in frames:
        obs.step(f)
    ca = obs.assemblies
    real = ca.m
    while ca.m < k:
        j = int(rng.integers(real))
        mem = ca.members[j].copy()
        drive = ca.theta[j].reshape(-1, 5)
        w = ca.w[j].reshape(-1, 5)
        ca.add(mem, drive, w, ca.loc[j] + rng.normal(0, 0.02, 3), "change", 0.0)
    if ca.m > k:
        ca.m = k


def time_ticks(k: int, frames, repeats: int, seed: int) -> tuple[float, float, int]:
    """Best CPU time and best wall time per tick [ms], and the CAs held at the end."""
    best, best_wall = np.inf, np.inf
    for _ in range(repeats):
        obs = Observer(ModelConfig(), frames[0].object_ids, frames[0].kinds, record=False)
        populate(obs, frames[:WARM], k, np.random.default_rng(seed))
        run = frames[WARM:]  # the stream goes on: one model tick per frame, no time to catch up
        t0, w0 = time.process_time(), time.perf_counter()
        for f in run:
            obs.step(f)
        best = min(best, (time.process_time() - t0) / len(run))
        best_wall = min(best_wall, (time.perf_counter() - w0) / len(run))
    return best * 1e3, best_wall * 1e3, obs.assemblies.m


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--seconds", type=float, default=6.0, help="simulated seconds of frames timed per size")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    if hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {min(os.sched_getaffinity(0))})  # one core
    demo = ScriptedDemonstration(5, seed=args.seed)
    frames = list(demo)[: WARM + int(args.seconds * demo.fps)]
    tick = getattr(ModelConfig().assemblies, "tick", 1 / demo.fps)  # [s] the model's clock (before 0488cbe: a frame)
    ticks = (frames[-1].t - frames[WARM - 1].t) / tick
    if abs(ticks - (len(frames) - WARM)) > 1e-6:  # else the timed figure is not per model tick
        raise SystemExit(f"model_bench: the timed frames cover {ticks:.1f} model ticks of {tick:.4f} s, "
                         f"not one per frame ({len(frames) - WARM} frames)")
    rows = []
    print(f"{'CAs':>6} {'CAs at end':>10} {'cpu ms/tick':>12} {'wall ms/tick':>13} {'cpu us/tick/CA':>15}")
    for k in SIZES:
        ms, wall, m_end = time_ticks(k, frames, args.repeats, args.seed)
        rows.append({"cas": k, "cas_at_end": m_end, "ms_per_tick": round(ms, 4), "wall_ms_per_tick": round(wall, 4)})
        print(f"{k:>6} {m_end:>10} {ms:>12.3f} {wall:>13.3f} {1e3 * ms / k:>15.2f}")
    at500 = next(r["ms_per_tick"] for r in rows if r["cas"] == 500)
    slope = np.polyfit([r["cas"] for r in rows], [r["ms_per_tick"] for r in rows], 1)[0] * 1e3
    print(f"growth: ~{slope:.2f} us per tick per additional CA (linear fit)")
    print(json.dumps({"bench": "model", "ticks_per_size": len(frames) - WARM, "rows": rows,
                      "us_per_ca": round(float(slope), 3), "ms_per_tick_at_500": at500,
                      "ratio": round(at500 / TARGET_MS, 3), "target": f"<= {TARGET_MS} ms per tick at 500 CAs (ratio <= 1)"}))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
