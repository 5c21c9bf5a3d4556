"""Does narration recover the read-back of the demonstrated order when joint attention is off?

Issue 16's "a narrated demonstration is disambiguated by speech": with the caretaker's gaze not
followed (``model.attention.caretaker_gaze = false``), the words the child knows still tell it
what to attend to (the word cue V^T_word of eq. 4, ``seriate.words.child.watch_with_words``).

``python -m seriate.analysis.narration --seeds 600-619 --out runs/narration.csv`` trains one child
as the look acceptance does (``--train-seeds``: narrated 5-cup demonstrations, the strategies in
turn, the child's word learner carried across them), then for every seed runs the caretaker's
seriation twice, silent (``speech.enabled = false``) and narrated (the default speech, with its
pauses), and reads back the demonstrated order from each demonstration's frames:

- ``silent``: the silent demonstration, gaze off;
- ``narrated``: the narrated demonstration, gaze off, the child not using the words (the
  demonstration's own change: pauses, a longer show);
- ``words``: the narrated demonstration, gaze off, the words the child knows steering its attention;
- ``gaze``: the silent demonstration with the gaze followed (the reference the words stand in for).

Read-back: the longest common subsequence of the demonstrated (grasp, carry, nest) steps and the
steps the learned structure reads back (``LearnedStructure.demonstrated_steps``), over the number
demonstrated; ``exact`` when the two are equal. One CSV row per (seed, condition); the table gives
the means with a 95 % bootstrap interval and the paired differences words - silent, words -
narrated and narrated - silent.
"""

from __future__ import annotations

import argparse
import csv
import sys
import tempfile
from pathlib import Path

import numpy as np

from ..errors import SeriateError
from .development import parse_seeds

CONDITIONS = ("silent", "narrated", "words", "gaze")
FIELDS = ["seed", "condition", "n_cups", "source", "read_back", "exact", "steps", "demonstrated"]
STRATEGIES = ("seriation", "pairing", "pot", "subassembly")


def expected_steps(plan) -> list[tuple[str, frozenset]]:
    """(kind, cups) of each demonstrated step: grasp, carry and nest of every move (the cups held
    and the cups the nest joins)."""
    contents: dict[str, set] = {}
    steps = []
    for mv in plan.moves:
        held = {mv.target} | contents.get(mv.target, set())
        into = held | {mv.recipient} | contents.get(mv.recipient, set())
        steps += [("grasp", frozenset(held)), ("carry", frozenset(held)), ("nest", frozenset(into))]
        contents[mv.recipient] = contents.get(mv.recipient, set()) | held
    return steps


def lcs(a: list, b: list) -> int:
    """Length of the longest common subsequence of two step lists."""
    row = [0] * (len(b) + 1)
    for x in a:
        prev = 0
        for j, y in enumerate(b):
            cur = row[j + 1]
            row[j + 1] = prev + 1 if x == y else max(row[j + 1], row[j])
            prev = cur
    return row[-1]


def train_child(seeds, n_cups: int, source: str, config: str | None = None):
    """The child's word learner after narrated demonstrations of ``seeds`` (strategies in turn),
    as the look acceptance (tests/test_instruct.py) trains it."""
    from ..config import load_config
    from ..episode import Timings, demonstrate

    words = None
    for k, seed in enumerate(seeds):
        cfg = load_config(config, {"world.n_cups": n_cups, "demo.strategy": STRATEGIES[k % 4],
                                   "world.seed": seed, "camera.source": source})
        words = demonstrate(cfg, seed, Timings(), watch=True, listen=True, words=words).lexicon
    return words


def demonstration(seed: int, n_cups: int, source: str, narrated: bool, folder: Path, config: str | None = None):
    """(frames, utterances, plan) of the caretaker's seriation of ``seed``, silent or narrated."""
    from ..config import load_config
    from ..episode import Timings, demonstrate
    from ..vision.stream import load_stream, read_meta
    from ..words.child import Utterance

    cfg = load_config(config, {"world.n_cups": n_cups, "demo.strategy": "seriation", "world.seed": seed,
                               "camera.source": source, "speech.enabled": narrated})
    path = folder / f"{seed}-{'narrated' if narrated else 'silent'}.npz"
    watched = demonstrate(cfg, seed, Timings(), record_stream=str(path), watch=True)
    utterances = [Utterance(float(u["t"]), tuple(u["words"])) for u in read_meta(path).get("meta", {}).get("utterances", [])]
    return load_stream(path), utterances, watched.demo.plan, cfg


def read_back(structure, plan) -> tuple[float, bool, int, int]:
    want = expected_steps(plan)
    got = structure.demonstrated_steps()
    return lcs(want, got) / len(want), got == want, len(got), len(want)


def run_seed(seed: int, child, n_cups: int, source: str, folder: Path, config: str | None = None) -> list[dict]:
    import copy
    import dataclasses

    from ..model.observer import Observer
    from ..words.child import watch_with_words

    rows = []
    for narrated in (False, True):
        frames, utterances, plan, cfg = demonstration(seed, n_cups, source, narrated, folder, config)
        if narrated and not utterances:
            raise SeriateError(f"seed {seed}: the narrated demonstration's stream holds no utterance")
        off = dataclasses.replace(cfg.model, attention=dataclasses.replace(cfg.model.attention, caretaker_gaze=False))
        runs = {}
        if narrated:
            runs["narrated"] = observe(frames, off)
            runs["words"] = watch_with_words(frames, utterances, copy.deepcopy(child), off)
        else:
            runs["silent"] = observe(frames, off)
            runs["gaze"] = observe(frames, cfg.model)
        for name, structure in runs.items():
            share, exact, n_got, n_want = read_back(structure, plan)
            rows.append({"seed": seed, "condition": name, "n_cups": n_cups, "source": source,
                         "read_back": round(share, 6), "exact": int(exact), "steps": n_got, "demonstrated": n_want})
    return rows


def observe(frames, model_cfg):
    """The model's observer (eqs. 3-16) over ``frames``: the learned structure."""
    from ..model.observer import Observer

    obs = Observer(model_cfg, tuple(frames[0].object_ids), tuple(frames[0].kinds), record=False)
    for f in frames:
        obs.step(f)
    return obs.structure()


def bootstrap(x: np.ndarray, rng: np.random.Generator, n: int = 2000) -> tuple[float, float]:
    if x.size == 0:
        return float("nan"), float("nan")
    means = rng.choice(x, size=(n, x.size), replace=True).mean(axis=1)
    return float(np.percentile(means, 2.5)), float(np.percentile(means, 97.5))


def table(rows: list[dict]) -> list[str]:
    """Per condition: seeds, mean read-back [95 % CI], exact read-backs; and words - silent paired."""
    rng = np.random.default_rng(0)
    by = {c: {int(r["seed"]): r for r in rows if r["condition"] == c} for c in CONDITIONS}
    seeds = sorted(set.intersection(*(set(v) for v in by.values()))) if all(by.values()) else []
    lines = [f"{'condition':<10}{'seeds':>6}{'read-back':>11}{'95 % CI':>18}{'exact':>8}"]
    for c in CONDITIONS:
        x = np.array([float(by[c][s]["read_back"]) for s in seeds])
        ex = sum(int(by[c][s]["exact"]) for s in seeds)
        lo, hi = bootstrap(x, rng)
        lines.append(f"{c:<10}{len(seeds):>6}{x.mean() if x.size else float('nan'):>11.3f}"
                     f"{f'[{lo:.3f}, {hi:.3f}]':>18}{f'{ex}/{len(seeds)}':>8}")
    if seeds:
        d = np.array([float(by["words"][s]["read_back"]) - float(by["silent"][s]["read_back"]) for s in seeds])
        lo, hi = bootstrap(d, rng)
        lines.append(f"words - silent (paired): {d.mean():+.3f} [{lo:+.3f}, {hi:+.3f}]; "
                     f"better on {int((d > 0).sum())}, worse on {int((d < 0).sum())} of {len(seeds)} seeds")
        d2 = np.array([float(by["words"][s]["read_back"]) - float(by["narrated"][s]["read_back"]) for s in seeds])
        lo, hi = bootstrap(d2, rng)
        lines.append(f"words - narrated (same demonstrations, paired): {d2.mean():+.3f} [{lo:+.3f}, {hi:+.3f}]")
        d3 = np.array([float(by["narrated"][s]["read_back"]) - float(by["silent"][s]["read_back"]) for s in seeds])
        lo, hi = bootstrap(d3, rng)
        lines.append(f"narrated - silent (the pauses, paired): {d3.mean():+.3f} [{lo:+.3f}, {hi:+.3f}]; "
                     f"better on {int((d3 > 0).sum())}, worse on {int((d3 < 0).sum())} of {len(seeds)} seeds")
    return lines


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m seriate.analysis.narration", description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", default="600-619", help="demonstrations measured (default 600-619)")
    ap.add_argument("--train-seeds", default="100-109", help="the narrated demonstrations the child learns its words from")
    ap.add_argument("--cups", type=int, default=5)
    ap.add_argument("--source", default="ground_truth", choices=("ground_truth", "camera"))
    ap.add_argument("--config", default=None, metavar="FILE", help="TOML configuration")
    ap.add_argument("--out", required=True, metavar="CSV", help="rows appended as seeds finish; a rerun skips them")
    ap.add_argument("--table-only", action="store_true", help="print the table of --out and stop")
    args = ap.parse_args(argv)
    try:
        seeds, train = parse_seeds(args.seeds), parse_seeds(args.train_seeds)
        if not 2 <= args.cups <= 8:
            raise SeriateError(f"--cups {args.cups}: 2..8")
        out = Path(args.out)
        rows = list(csv.DictReader(out.open())) if out.exists() else []
        if not args.table_only:
            done = {int(r["seed"]) for r in rows}
            todo = [s for s in seeds if s not in done]
            if todo:
                child = train_child(train, args.cups, args.source, args.config)
                out.parent.mkdir(parents=True, exist_ok=True)
                with tempfile.TemporaryDirectory() as tmp:
                    for seed in todo:
                        new = run_seed(seed, child, args.cups, args.source, Path(tmp), args.config)
                        fresh = not out.exists()
                        with out.open("a", newline="") as fh:
                            w = csv.DictWriter(fh, FIELDS)
                            if fresh:
                                w.writeheader()
                            w.writerows(new)
                        rows += new
                        print(f"seed {seed}: " + ", ".join(f"{r['condition']} {r['read_back']:.3f}" for r in new),
                              flush=True)
        rows = [r for r in rows if int(r["seed"]) in set(seeds)]
    except SeriateError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    for line in table(rows):
        print(line)
    return 0


if __name__ == "__main__":
    sys.exit(main())
