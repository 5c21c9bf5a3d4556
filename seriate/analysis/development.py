"""Development along the stages: one demonstration per seed, watched by a child of every stage.

``python -m seriate.analysis.development --stages 12m,20m,30m --seeds 400-429 --cups 5
--source camera --out runs/dev.csv`` runs, for each seed, the caretaker's demonstration once;
the frames of the one frame source go to one learner per stage (each with its stage's model
parameters, ``seriate/stages.py``), and each stage's child then imitates in a fresh world with its
own retrieval model. One CSV row per (seed, stage) is appended as it finishes (a rerun skips the
rows already there); the table at the end gives, per stage, the combining methods, the modal one,
completions, and the lift of each criterion over chance with its 95 % interval
(``analysis.chance.lift``). ``docs/development.md`` has the results.
"""

from __future__ import annotations

import argparse
import csv
import dataclasses
import sys
import time
from collections import Counter
from pathlib import Path

import numpy as np

from ..errors import SeriateError
from .acts import PAIRING, POT, SUBASSEMBLY
from .chance import CRITERIA, lift

METHODS_ALL = (PAIRING, POT, SUBASSEMBLY)
FIELDS = ["stage", "model", "seed", "n_cups", "source", "strategy", "goals", "complete", "acts",
          "pairing", "pot", "subassembly", "proximity", "contiguity", "size", "chance_proximity",
          "chance_contiguity", "chance_size", "actions", "structure", "wall_time", "error"]


def parse_seeds(text: str) -> list[int]:
    """"400-429" or "1,5,7" or "400-409,500"."""
    out: list[int] = []
    try:
        for part in text.split(","):
            if "-" in part:
                a, b = part.split("-")
                out += list(range(int(a), int(b) + 1))
            elif part:
                out.append(int(part))
    except ValueError:
        raise SeriateError(f"seeds {text!r}: expected e.g. 400-429 or 1,5,7") from None
    return out


def watch(stage_cfgs: dict, seed: int):
    """The demonstration of ``seed`` (its physics as the first stage's configuration sets it),
    watched by one learner per stage from the same frames. Returns ({stage: Learned}, xy, demo)."""
    from ..imitation.learning import ChildLearner
    from ..vision import source_from_scene
    from ..world.demonstration import plan_demonstration, run_demonstration
    from ..world.scene import build_scene
    from ..world.state import world_state

    cfg0 = next(iter(stage_cfgs.values()))
    world = dataclasses.replace(cfg0.world, seed=seed)
    scene = build_scene(world)
    learners = {st: ChildLearner(c.model, record=False) for st, c in stage_cfgs.items()}
    try:
        source = source_from_scene(scene, cfg0.camera, scene.dt)

        def on_step(sc) -> None:
            frame = source.poll(sc.time)
            if frame is not None:
                for lr in learners.values():
                    lr.step(frame)

        initial = world_state(scene)
        xy = np.array([initial.cups[c.name].position[:2] for c in sorted(scene.cups, key=lambda c: c.index)])
        plan = plan_demonstration(cfg0.demo.strategy, initial, cfg0.demo)
        demo = run_demonstration(scene, plan, cfg0.control.solver, cfg0.demo, cfg0.control, on_step=on_step)
    finally:
        scene.close()
    return {st: lr.result(stage_cfgs[st].retrieval) for st, lr in learners.items()}, xy, demo


def run(stages: list[str], seeds: list[int], n_cups: int, source: str, out: Path, strategy: str = "seriation",
        config_path: str | None = None) -> list[dict]:
    from ..config import load_config
    from ..episode import Timings, imitate
    from ..stages import apply_stage

    base = load_config(config_path, {"world.n_cups": n_cups, "camera.source": source, "demo.strategy": strategy})
    cfgs = {st: apply_stage(base, st) for st in stages}
    done = set()
    rows: list[dict] = []
    if out.exists():
        with out.open() as fh:
            for r in csv.DictReader(fh):
                rows.append(r)
                done.add((r["stage"], int(r["seed"]), r["strategy"], r["source"], int(r["n_cups"])))
    new = not out.exists()
    out.parent.mkdir(parents=True, exist_ok=True)
    with out.open("a", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=FIELDS)
        if new:
            w.writeheader()
        for seed in seeds:
            todo = {st: c for st, c in cfgs.items() if (st, seed, strategy, source, n_cups) not in done}
            if not todo:
                continue
            t0 = time.perf_counter()
            learned, xy, _ = watch(todo, seed)
            for st, c in todo.items():
                t1 = time.perf_counter()
                model = c.retrieval.model
                res = imitate(c, learned[st], model, seed, xy, False, Timings())
                row = {"stage": st, "model": model, "seed": seed, "n_cups": n_cups, "source": source,
                       "strategy": strategy, "goals": "; ".join(f"{g.describe()} ({g.strength:.2g})" for g in learned[st].goals),
                       "complete": res.complete, "actions": res.actions_text(), "structure": res.structure_text(),
                       "wall_time": round(time.perf_counter() - t1 + (t1 - t0) / len(todo), 1), "error": res.error}
                row.update(res.counts.as_row(with_chance=True))
                w.writerow(row)
                fh.flush()
                rows.append({k: str(v) for k, v in row.items()})
                print(f"seed {seed} {st} ({model}): {row['structure']} complete={res.complete} "
                      f"acts={row['acts']} {res.actions_text()}", flush=True)
    return rows


def table(rows: list[dict], stages: list[str] | None = None) -> str:
    """Per stage: episodes, completions, methods (and the modal one), lift of each criterion."""
    by: dict[str, list[dict]] = {}
    for r in rows:
        by.setdefault(r["stage"], []).append(r)
    stages = stages or sorted(by)
    lines = ["| stage | model | episodes | complete | acts | pairing | pot | subassembly | modal | "
             + " | ".join(f"lift {c} [95 % CI]" for c in CRITERIA) + " | highest lift |",
             "|---|---|---|---|---|---|---|---|---|" + "---|" * len(CRITERIA) + "---|"]
    for st in stages:
        rs = by.get(st, [])
        if not rs:
            continue
        num = [{k: (float(v) if k in ("acts", *METHODS_ALL, *CRITERIA) or k.startswith("chance_") else v)
                for k, v in r.items()} for r in rs]
        m = Counter({k: int(sum(r[k] for r in num)) for k in METHODS_ALL})
        modal = m.most_common(1)[0][0] if sum(m.values()) else "-"
        lf = lift(num)
        best = max((c for c in CRITERIA if np.isfinite(lf[c].lift)), key=lambda c: lf[c].lift, default="-")
        comp = sum(str(r["complete"]) == "True" for r in rs)
        cells = [f"{lf[c].lift:.2f} [{lf[c].lo:.2f}, {lf[c].hi:.2f}]" for c in CRITERIA]
        lines.append(f"| {st} | {rs[0]['model']} | {len(rs)} | {comp} | {int(sum(r['acts'] for r in num))} | "
                     f"{m['pairing']} | {m['pot']} | {m['subassembly']} | {modal} | " + " | ".join(cells)
                     + f" | {best} |")
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m seriate.analysis.development", description=__doc__.split("\n")[0])
    ap.add_argument("--stages", default="12m,20m,30m")
    ap.add_argument("--seeds", default="400-429")
    ap.add_argument("--cups", type=int, default=5)
    ap.add_argument("--source", default="camera", choices=("camera", "ground_truth"))
    ap.add_argument("--strategy", default="seriation")
    ap.add_argument("--config", default=None)
    ap.add_argument("--out", default="runs/development.csv")
    ap.add_argument("--table-only", action="store_true", help="print the table of the CSV and stop")
    a = ap.parse_args(argv)
    try:
        stages = [s for s in a.stages.split(",") if s]
        out = Path(a.out)
        if a.table_only:
            with out.open() as fh:
                rows = list(csv.DictReader(fh))
        else:
            rows = run(stages, parse_seeds(a.seeds), a.cups, a.source, out, a.strategy, a.config)
        rows = [r for r in rows if r["stage"] in stages and r["strategy"] == a.strategy and r["source"] == a.source
                and int(r["n_cups"]) == a.cups]
        print(table(rows, stages))
    except (SeriateError, OSError) as exc:
        print(f"seriate development: error: {exc}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
