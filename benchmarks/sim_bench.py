"""Real-time factor of the caretaker's 5-cup seriation demonstration against the physics floor.

Demo: ``seriate demo``'s work without writing files: build the scene (both humanoids, table, 5
cups, seeded random layout), plan and run the seriation with the demonstration log recording
every control step. Floor: the same scene built the same way, stepped for the same number of
physics steps with no motor commands (the robots hold their build posture, the cups rest): what
the physics alone costs. The child, never commanded, sleeps in both (``Scene.sleep_idle_robots``);
the floor wakes the caretaker, as the demonstration's first command does, with the command the
build gave it (its build posture). Times are CPU seconds of this process (one core; the machine is
shared), best of ``--repeat`` runs; the scene build is timed apart.

    python benchmarks/sim_bench.py [--repeat 3] [--seed 0] [--solver dls|qp]

Prints a table, then one JSON line: ``ratio`` = demo time / floor time (target <= 1.5) and the
real-time factors (target: demo >= 8x real time).
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np

from seriate.config import load_config
from seriate.world.demonstration import ACTOR, plan_demonstration, run_demonstration
from seriate.world.log import DemoLog
from seriate.world.posture import build_postures
from seriate.world.scene import build_scene
from seriate.world.state import world_state

RATIO_TARGET = 1.5  # demo time over floor time
RTF_TARGET = 8.0  # simulated seconds per CPU second


def demo_once(cfg) -> dict:
    t0 = time.process_time()
    scene = build_scene(cfg.world)
    t1 = time.process_time()
    steps0 = scene.steps
    log = DemoLog(scene)
    res = run_demonstration(scene, plan_demonstration("seriation", world_state(scene), cfg.demo),
                            cfg.control.solver, cfg.demo, cfg.control, log=log)
    t2 = time.process_time()
    steps = scene.steps - steps0
    scene.close()
    return {"build": t1 - t0, "run": t2 - t1, "steps": steps, "sim": steps * cfg.world.time_step,
            "matches": res.outcome.matches}


def floor_once(cfg, steps: int) -> dict:
    t0 = time.process_time()
    scene = build_scene(cfg.world)
    q = build_postures(scene)[ACTOR]  # awake, as the demonstrator is: the command of its build posture
    scene.command(ACTOR, tuple(q), np.array(list(q.values())))
    t1 = time.process_time()
    scene.step(steps)
    t2 = time.process_time()
    scene.close()
    return {"build": t1 - t0, "run": t2 - t1, "steps": steps, "sim": steps * cfg.world.time_step}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--solver", default=None, help="kinematic solver (default: the configuration's)")
    args = ap.parse_args()
    cfg = load_config(overrides={"world.seed": args.seed, "world.n_cups": 5, "demo.strategy": "seriation",
                                 "control.solver": args.solver})
    demos, floors = [], []
    for _ in range(args.repeat):
        d = demo_once(cfg)
        demos.append(d)
        floors.append(floor_once(cfg, d["steps"]))
    d = min(demos, key=lambda r: r["run"])
    f = min(floors, key=lambda r: r["run"])
    w = cfg.world
    print(f"scene: 2 humanoids (30 joints each), 5 cups, physics {1 / w.time_step:.0f} Hz "
          f"({w.solver_iterations} solver iterations), control at {cfg.demo.control_rate:g} Hz, "
          f"{cfg.control.solver} solver; "
          f"best of {args.repeat}, CPU time")
    print(f"{'run':<28}{'sim [s]':>9}{'steps':>7}{'cpu [s]':>9}{'ms/step':>9}{'x real time':>13}{'build [s]':>11}")
    for name, r in (("seriation demo (with log)", d), ("floor (no motor commands)", f)):
        print(f"{name:<28}{r['sim']:>9.2f}{r['steps']:>7d}{r['run']:>9.3f}{1e3 * r['run'] / r['steps']:>9.3f}"
              f"{r['sim'] / r['run']:>13.1f}{r['build']:>11.3f}")
    ratio = d["run"] / f["run"]
    demo_rtf, floor_rtf = d["sim"] / d["run"], f["sim"] / f["run"]
    print(f"demo / floor = {ratio:.2f} (target <= {RATIO_TARGET}); demo {demo_rtf:.1f}x real time "
          f"(target >= {RTF_TARGET}x); all demos nested in order: {all(x['matches'] for x in demos)}")
    print(json.dumps({
        "benchmark": "sim_bench", "ratio": round(ratio, 3), "target": RATIO_TARGET,
        "demo_rtf": round(demo_rtf, 2), "floor_rtf": round(floor_rtf, 2), "rtf_target": RTF_TARGET,
        "demo_cpu_s": round(d["run"], 3), "floor_cpu_s": round(f["run"], 3), "sim_s": round(d["sim"], 3),
        "steps": d["steps"], "physics_hz": round(1 / w.time_step, 1), "solver_iterations": w.solver_iterations,
        "control_rate": cfg.demo.control_rate, "solver": cfg.control.solver, "matches": all(x["matches"] for x in demos),
    }))


if __name__ == "__main__":
    main()
