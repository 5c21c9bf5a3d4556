"""``seriate demo``: the caretaker demonstrates a nesting-cup strategy; write a run folder.

The run folder (``runs/<timestamp>/`` unless ``--out``) receives ``summary.json`` (configuration,
initial and final world state, the moves and the outcome), ``demo_log.npz`` and ``events.json``
(docs/demo_log.md) and ``motor_targets.json`` (the moves as motor targets). Exit code 0 when
the final world state shows the structure the strategy names, 1 when it does not, 2 on bad input.
"""

from __future__ import annotations

import json
import os
import sys
import time
from pathlib import Path

HELP = "the caretaker demonstrates a nesting-cup strategy (headless); writes a run folder"
SUMMARY_FILE = "summary.json"
MOTOR_TARGETS_FILE = "motor_targets.json"


def add_arguments(parser) -> None:
    from ..control.config import ControlConfig

    parser.add_argument("--cups", type=int, default=None, metavar="N", help="number of cups, 2..8 (default 5)")
    parser.add_argument("--strategy", default=None,
                        help="seriation, pairing, pot or subassembly (default seriation)")
    parser.add_argument("--seed", type=int, default=None, help="seed of the random layout (default 0)")
    parser.add_argument("--layout", default=None, help="random or standard (default random)")
    parser.add_argument("--solver", default=None, help=f"kinematic solver: dls or qp (default {ControlConfig().solver})")
    parser.add_argument("--config", default=None, metavar="FILE", help="TOML configuration file")
    parser.add_argument("--out", default=None, metavar="DIR", help="run folder (default runs/<timestamp>/)")
    parser.add_argument("--gui", action="store_true", help="open the PyBullet GUI (only with a display)")


def _run_folder(out: str | None) -> Path:
    if out:
        return Path(out)
    base = Path("runs") / time.strftime("%Y%m%d-%H%M%S")
    folder, k = base, 1
    while folder.exists():
        k += 1
        folder = base.with_name(f"{base.name}-{k}")
    return folder


def _write_json(path: Path, data) -> None:
    path.write_text(json.dumps(data, indent=1, sort_keys=False) + "\n")



def run(args) -> int:
    from ..config import load_config
    from ..errors import SeriateError
    from ..world.demonstration import motor_targets, plan_demonstration, run_demonstration
    from ..world.log import EVENTS_FILE, LOG_FILE, DemoLog
    from ..world.scene import build_scene
    from ..world.state import world_state

    cfg = load_config(args.config, {
        "world.n_cups": args.cups, "demo.strategy": args.strategy, "world.seed": args.seed,
        "world.layout": args.layout, "control.solver": args.solver,
    })
    gui = bool(args.gui)
    if gui and not os.environ.get("DISPLAY"):
        print("seriate demo: no display (DISPLAY is not set); running headless")
        gui = False
    folder = _run_folder(args.out)
    wall0 = time.perf_counter()
    scene = build_scene(cfg.world, gui=gui)
    try:
        log = DemoLog(scene)
        initial = world_state(scene)
        plan = plan_demonstration(cfg.demo.strategy, initial, cfg.demo)
        result = run_demonstration(scene, plan, cfg.control.solver, cfg.demo, cfg.control, log=log)
    finally:
        scene.close()
    wall = time.perf_counter() - wall0
    try:
        folder.mkdir(parents=True, exist_ok=True)
        log.save(folder)
        _write_json(folder / MOTOR_TARGETS_FILE, motor_targets(result))
        _write_json(folder / SUMMARY_FILE, {
            "config": cfg.to_dict(),
            "initial_state": initial.to_dict(),
            "final_state": result.final.to_dict(),
            "moves": [
                {"target": m.move.target, "recipient": m.move.recipient, "hand": m.move.hand, "ok": m.ok,
                 "carried": m.carried, "primitives": m.primitives}
                for m in result.moves
            ],
            "outcome": {"strategy": result.outcome.strategy, "matches": result.outcome.matches,
                        "reason": result.outcome.reason, "structure": result.outcome.forest},
            "simulated_time": round(result.duration, 6),
            "files": [SUMMARY_FILE, LOG_FILE, EVENTS_FILE, MOTOR_TARGETS_FILE],
        })
    except OSError as exc:
        raise SeriateError(f"cannot write the run folder {str(folder)!r}: {exc.strerror}") from None
    w, o = cfg.world, result.outcome
    ok_moves = sum(m.ok for m in result.moves)
    print(f"{o.strategy} with {w.n_cups} cups ({w.layout} layout, seed {w.seed}): "
          f"{ok_moves}/{len(result.moves)} moves done, {result.duration:.1f} s simulated in {wall:.1f} s")
    print(f"outcome: {'matches' if o.matches else 'does NOT match'} the strategy: {o.reason}")
    print(f"final structure: {_describe(o.forest)}")
    print(f"run folder: {folder}")
    sys.stdout.flush()
    return 0 if o.matches else 1


def _describe(forest: list[dict]) -> str:
    def tree(t: dict) -> str:
        inner = ", ".join(tree(c) for c in t["children"])
        return t["cup"] + (f"[{inner}]" if inner else "")
    return " ".join(tree(t) for t in forest)
