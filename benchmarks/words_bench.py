"""Time of the word learner against the generation of the frames it learns from.

One ground-truth subject of Yu & Smith's 4x4 condition (seed 0, subject 0: 27 trials of 12 s
and 18 tests, 30 ticks/s), run as one child (``seriate.words.child``'s path): per tick,

- **frames**: the subject's ground-truth FeatureFrame of that tick, computed from the display's
  state (``stimuli.ground_truth_display``, as a frame source does every frame);
- **perception**: the model's attention and object recognition on it (``ChildPerception``:
  ``seriate.model``'s ``Attention`` and ``ObjectRecognition``), there for the cup task anyway;
- **learner**: the word learner's own work (``WordLearner.hear`` and ``step``; one child's step
  queues what its tick needs and runs the queued ticks in order every 512 ticks or when its state
  is read: those runs are inside the timed steps, and the last one is timed as ``flush``).

``ratio`` = learner / frames (target 0.10), both as CPU time of this process (the machine is
shared: ``time.process_time``). Each of the three is timed by one pair of clock reads per tick,
and each interval holds the same clock overhead (``timer_us_per_tick``: an empty interval,
~1.3 us); it is not subtracted from ``ratio``, which charges it to both. ``--full`` also times a whole ground-truth run, 50 subjects in
each of the three conditions, as ``seriate words yu-smith`` runs it (its cohort path; target
under 120 s on one core). The last line is one JSON object.

    python benchmarks/words_bench.py [--full]
"""

from __future__ import annotations

import argparse
import json
import os
import time

import numpy as np

from seriate.model import ModelConfig
from seriate.words.config import WordsConfig, YuSmithConfig, memory_seconds
from seriate.words.learner import WordLearner
from seriate.words.perception import ChildPerception
from seriate.words.stimuli import ground_truth_display
from seriate.words.yu_smith import make_subject, run_condition

TARGET = 0.10
FULL_TARGET_S = 120.0


def one_subject() -> dict:
    cfg, wcfg, mcfg = YuSmithConfig(), WordsConfig(), ModelConfig()
    M = 4
    sub = make_subject(0, 0, M, 4, cfg)
    dt = 1.0 / cfg.fps
    tau = float(np.exp(-dt / memory_seconds(mcfg, wcfg)))
    ids = tuple(o.name for o in sub.objects)
    child = ChildPerception(mcfg, ("cup",) * len(ids))
    learner = WordLearner(wcfg, ids, 1, tuple(sub.words))
    clock = {"frames": 0.0, "perception": 0.0, "learner": 0.0}
    ticks, t = 0, 0.0
    schedule = [(shown, order) for shown, order in zip(sub.trials, sub.word_order)]
    schedule += [(alts, [w]) for w, alts in sub.tests]
    for shown, order in schedule:
        per_word = cfg.seconds_per_word if len(order) > 1 else cfg.test_time
        n_ticks = int(round(len(order) * per_word * cfg.fps))
        onsets = [t + (j + 0.5) * per_word - 0.5 * wcfg.word_duration for j in range(len(order))]
        nxt = 0
        for _ in range(n_ticks):
            c0 = time.process_time()
            frame = ground_truth_display(sub.objects, shown, t)
            c1 = time.process_time()
            V_SA_O, V_OR, V_E = child.step(frame)
            c2 = time.process_time()
            while nxt < len(order) and t >= onsets[nxt] - 1e-9:
                learner.hear(np.array([order[nxt]]), t)
                nxt += 1
            learner.step(t, dt, tau, V_SA_O, V_OR, V_E)
            c3 = time.process_time()
            clock["frames"] += c1 - c0
            clock["perception"] += c2 - c1
            clock["learner"] += c3 - c2
            ticks += 1
            t += dt
    c0 = time.process_time()
    learner.flush()  # the ticks still queued (one child's step runs its ticks in batches)
    clock["learner"] += time.process_time() - c0
    return {"ticks": ticks, **{k: round(v, 3) for k, v in clock.items()},
            "learner_us_per_tick": round(1e6 * clock["learner"] / ticks, 1),
            "frames_us_per_tick": round(1e6 * clock["frames"] / ticks, 1),
            "perception_us_per_tick": round(1e6 * clock["perception"] / ticks, 1)}


def timer_overhead(n: int = 20000) -> float:
    """[us] the CPU time an empty interval of two process_time reads measures."""
    tot = 0.0
    for _ in range(n):
        c0 = time.process_time()
        tot += time.process_time() - c0
    return 1e6 * tot / n


def full_run() -> dict:
    c0, w0 = time.process_time(), time.perf_counter()
    acc = {}
    for cond in ("2x2", "3x3", "4x4"):
        acc[cond] = run_condition(cond, 50, 4, 0).summary()["accuracy"]
    return {"full_cpu_s": round(time.process_time() - c0, 1), "full_wall_s": round(time.perf_counter() - w0, 1),
            "full_target_s": FULL_TARGET_S, "full_accuracy": acc}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--full", action="store_true", help="also time a 50-subject, 3-condition ground-truth run")
    args = ap.parse_args()
    if hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {sorted(os.sched_getaffinity(0))[0]})  # one core
    r = one_subject()
    r["timer_us_per_tick"] = round(timer_overhead(), 2)
    ratio = r["learner"] / r["frames"]
    print(f"one 4x4 subject, {r['ticks']} ticks: frames {r['frames']:.2f} s, the model's perception "
          f"{r['perception']:.2f} s, the word learner {r['learner']:.2f} s (CPU)")
    print(f"learner / frames = {ratio:.3f} (target {TARGET}); learner / (frames + perception) = "
          f"{r['learner'] / (r['frames'] + r['perception']):.3f}")
    out = {"benchmark": "words_bench", **r, "load": round(os.getloadavg()[0], 2), "ratio": round(ratio, 4), "target": TARGET}
    if args.full:
        f = full_run()
        print(f"50 subjects x 3 conditions, ground truth: {f['full_cpu_s']} s CPU, {f['full_wall_s']} s wall "
              f"(target {FULL_TARGET_S} s)")
        out.update(f)
    print(json.dumps(out))


if __name__ == "__main__":
    main()
