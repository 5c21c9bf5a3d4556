"""The child's imitation under the QP controller beside damped least squares (issue 12).

For each seed, one demonstration (watched through the child's camera, the default source) and
then the child imitates it twice, with ``imitation.solver = 'qp'`` and ``'dls'``, multiple
constraint satisfaction. Prints per seed and solver: complete, the commands done, and every
reach/carry segment that ended short with the distance still to go; then the completion counts
and the reaches that stalled more than 2 cm short under one solver where the other got there.
Under QP the child's servo plans each segment first (QPController.plan through the segment's
path: a branch where the hand would stall); DLS has no plan. Results: docs/retrieval.md.

    nice -n 10 python benchmarks/child_solver.py --cups 3 --seeds 300-319
"""

from __future__ import annotations

import argparse
import dataclasses
import re
import sys
import time

from seriate.config import load_config
from seriate.episode import run_episode

SOLVERS = ("qp", "dls")
_SHORT = re.compile(r"^(\w+): (unreachable|timed_out) after [\d.]+ s, ([\d.]+) mm to go")


def seeds_arg(text: str) -> list[int]:
    out: list[int] = []
    for part in text.split(","):
        a, _, b = part.partition("-")
        out.extend(range(int(a), int(b or a) + 1))
    return out


def short_segments(commands) -> list[tuple[str, str, float]]:
    """(action, primitive, mm to go) of every primitive that ended short."""
    out = []
    for cmd, _, reports in commands:
        for rep in reports:
            m = _SHORT.match(rep)
            if m:
                out.append((cmd.action, m.group(1), float(m.group(3))))
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cups", type=int, default=3)
    ap.add_argument("--seeds", type=seeds_arg, default=seeds_arg("300-319"))
    ap.add_argument("--solvers", default=",".join(SOLVERS))
    args = ap.parse_args(argv)
    base = load_config(None)
    base = dataclasses.replace(base, world=dataclasses.replace(base.world, n_cups=args.cups))
    solvers = args.solvers.split(",")
    done = {s: [] for s in solvers}
    stalls: list[str] = []
    for seed in args.seeds:
        cache: dict = {}
        res = {}
        for s in solvers:
            cfg = dataclasses.replace(base, imitation=dataclasses.replace(base.imitation, solver=s))
            t = time.perf_counter()
            r = run_episode(cfg, "mcs", seed, cache=cache)
            res[s] = r
            short = short_segments(r.commands)
            ok = sum(1 for _, ok, _ in r.commands if ok)
            print(f"seed {seed} {s}: complete={r.complete} commands {ok}/{len(r.commands)} "
                  f"short={[f'{a}/{p} {mm:.0f} mm' for a, p, mm in short]} ({time.perf_counter() - t:.0f} s)",
                  flush=True)
            if r.complete:
                done[s].append(seed)
        if len(solvers) == 2:
            a, b = solvers
            for x, y in ((a, b), (b, a)):
                far = [mm for act, p, mm in short_segments(res[x].commands) if p == "reach" and mm > 20.0]
                other = [mm for act, p, mm in short_segments(res[y].commands) if p == "reach" and mm > 20.0]
                if len(far) > len(other):
                    stalls.append(f"seed {seed}: {x} reaches >2 cm short {far}, {y} {other}")
    for s in solvers:
        print(f"{s}: complete {len(done[s])}/{len(args.seeds)} seeds {done[s]}")
    print("reaches stalled > 2 cm short under one solver only:", stalls or "none")
    return 0


if __name__ == "__main__":
    sys.exit(main())
