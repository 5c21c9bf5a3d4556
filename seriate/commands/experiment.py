"""``seriate experiment``: K episodes per retrieval model over random layouts; strategy tables.

Each episode (``seriate.episode.run_episode``: the caretaker demonstrates, the child watches
through its camera and learns, then imitates with the retrieval model) gives one result row.
Rows are appended to ``episodes.csv`` in the run folder as each episode finishes (flushed and
synced), so an interrupted experiment loses no finished episode; ``--resume`` (or re-running
with the same ``--out``) skips the (model, seed) pairs already in the file. At the end a table
per model gives the frequency of each method (share of combining acts), of each criterion
(share of choices) and of complete seriation (share of episodes); it is also written to
``tables.txt``. Progress goes to stderr.
"""

from __future__ import annotations

import csv
import io
import os
import sys
import time
from pathlib import Path
from typing import Callable, Iterable, TextIO

from ..analysis import CRITERIA, METHODS
from ..errors import ConfigError, DataFileError, SeriateError

HELP = "K imitation episodes per retrieval model over random layouts; strategy tables and CSV"
MODELS = ("forward", "callback", "mcs")
CSV_FILE = "episodes.csv"
TABLES_FILE = "tables.txt"
COLUMNS = ("model", "seed", "n_cups", "rescramble", "complete", "acts", *METHODS, *CRITERIA,
           "actions", "structure", "simulated_time", "wall_time", "error")

EpisodeFn = Callable[[str, int], dict]


def parse_models(text: str) -> tuple[str, ...]:
    names = tuple(m.strip() for m in text.split(",") if m.strip())
    bad = [m for m in names if m not in MODELS]
    if not names or bad:
        raise ConfigError(f"unknown retrieval model {', '.join(bad) or repr(text)}: allowed {', '.join(MODELS)}")
    return names


def check_k(k: int) -> int:
    if k < 1:
        raise ConfigError(f"-K {k}: the number of episodes per model must be at least 1")
    return k


# ------------------------------------------------------------------------------------- CSV file
def read_rows(path: Path) -> list[dict]:
    """Rows of a results file; a last line cut short by an interruption is dropped (and cut off)."""
    if not path.exists():
        return []
    try:
        text = path.read_text()
    except OSError as exc:
        raise DataFileError(f"cannot read {str(path)!r}: {exc.strerror}") from None
    if not text:
        return []
    lines = text.splitlines(keepends=True)
    if not lines[0].rstrip("\r\n").split(",") == list(COLUMNS):
        raise DataFileError(f"{str(path)!r} is not an episodes file of this version (header "
                            f"{lines[0].strip()[:80]!r}); use another --out folder")
    complete = lines if lines[-1].endswith("\n") else lines[:-1]
    rows = [r for r in csv.DictReader(io.StringIO("".join(complete)))]
    good = [r for r in rows if None not in r.values() and len(r) == len(COLUMNS)]
    if len(complete) != len(lines) or len(good) != len(rows):
        _rewrite(path, good)
    return good


def _rewrite(path: Path, rows: list[dict]) -> None:
    tmp = path.with_name(path.name + ".part")
    with tmp.open("w", newline="") as fh:
        w = csv.DictWriter(fh, COLUMNS)
        w.writeheader()
        w.writerows(rows)
    os.replace(tmp, path)


class RowWriter:
    """Appends rows to the CSV file, flushed and synced after each one."""

    def __init__(self, path: Path):
        self.path = path
        new = not path.exists() or path.stat().st_size == 0
        try:
            path.parent.mkdir(parents=True, exist_ok=True)
            self.fh = path.open("a", newline="")
        except OSError as exc:
            raise SeriateError(f"cannot write {str(path)!r}: {exc.strerror}") from None
        self.w = csv.DictWriter(self.fh, COLUMNS, extrasaction="ignore")
        if new:
            self.w.writeheader()
            self._sync()

    def write(self, row: dict) -> None:
        self.w.writerow({k: row.get(k, "") for k in COLUMNS})
        self._sync()

    def _sync(self) -> None:
        self.fh.flush()
        os.fsync(self.fh.fileno())

    def close(self) -> None:
        self.fh.close()


# ------------------------------------------------------------------------------------ progress
class Progress:
    """A one-line progress bar on a text stream (stderr): done/total, current item, ETA."""

    def __init__(self, total: int, stream: TextIO = sys.stderr, width: int = 30):
        self.total, self.stream, self.width = total, stream, width
        self.done = 0
        self.t0 = time.perf_counter()

    def show(self, label: str) -> None:
        frac = self.done / self.total if self.total else 1.0
        bar = "#" * int(round(frac * self.width))
        el = time.perf_counter() - self.t0
        eta = f"{el / self.done * (self.total - self.done):.0f}s" if self.done else "?"
        self.stream.write(f"\r[{bar:<{self.width}}] {self.done}/{self.total} {label:<24} ETA {eta}  ")
        self.stream.flush()

    def step(self, label: str) -> None:
        self.done += 1
        self.show(label)

    def finish(self) -> None:
        self.stream.write("\n")
        self.stream.flush()


# -------------------------------------------------------------------------------------- running
def run_experiment(episode: EpisodeFn, models: Iterable[str], seeds: list[int], csv_path: Path,
                   stream: TextIO = sys.stderr) -> list[dict]:
    """Run ``episode(model, seed)`` for every pair not yet in ``csv_path``; return all rows."""
    rows = read_rows(csv_path)
    have = {(r["model"], int(r["seed"])) for r in rows}
    todo = [(m, s) for s in seeds for m in models if (m, s) not in have]  # a seed's models together
    bar = Progress(len(todo), stream)
    writer = RowWriter(csv_path)
    try:
        for m, s in todo:
            bar.show(f"{m} seed {s}")
            row = dict(episode(m, s))
            row.setdefault("model", m)
            row.setdefault("seed", s)
            writer.write(row)
            rows.append({k: str(row.get(k, "")) for k in COLUMNS})
            bar.step(f"{m} seed {s}")
    finally:
        writer.close()
        bar.finish()
    return rows


def _truthy(v) -> bool:
    return str(v).strip().lower() in ("1", "true", "yes")


def tables(rows: list[dict], models: Iterable[str]) -> str:
    """One table per model: method and criterion frequencies per act, complete seriation."""
    out = []
    for m in models:
        rs = [r for r in rows if r["model"] == m]
        if not rs:
            continue
        acts = sum(int(r["acts"] or 0) for r in rs)
        errors = sum(1 for r in rs if r.get("error"))
        out.append(f"model {m}: {len(rs)} episodes, {acts} combining acts"
                   + (f", {errors} episodes with errors" if errors else ""))
        out.append(f"  {'':<22}{'count':>7}{'freq':>8}")
        for k in METHODS:
            c = sum(int(r[k] or 0) for r in rs)
            out.append(f"  method {k:<15}{c:>7}{c / acts if acts else 0.0:>8.2f}")
        for k in CRITERIA:
            c = sum(int(r[k] or 0) for r in rs)
            out.append(f"  criterion {k:<12}{c:>7}{c / acts if acts else 0.0:>8.2f}")
        done = sum(_truthy(r["complete"]) for r in rs)
        out.append(f"  {'complete seriation':<22}{done:>7}{done / len(rs):>8.2f}")
    return "\n".join(out)


# ------------------------------------------------------------------------------------------ CLI
def add_arguments(parser) -> None:
    parser.add_argument("-K", "--episodes", type=int, default=20, metavar="K",
                        help="episodes per model (default 20), seeds seed-base .. seed-base + K - 1")
    parser.add_argument("--models", default=",".join(MODELS),
                        help="comma-separated retrieval models: forward, callback, mcs (default all)")
    parser.add_argument("--cups", type=int, default=None, metavar="N", help="number of cups, 2..8 (default 5)")
    parser.add_argument("--seed-base", type=int, default=0, help="first seed (default 0)")
    parser.add_argument("--rescramble", action="store_true",
                        help="hand the cups back in a new scrambled array before the child imitates")
    parser.add_argument("--source", default=None, choices=("camera", "ground_truth"),
                        help="the child's frame source (default camera)")
    parser.add_argument("--stream", default=None, metavar="FILE",
                        help="learn from this recorded FeatureFrame stream (.npz) instead of a live "
                             "demonstration; the cups are then handed over rescrambled")
    parser.add_argument("--figures", action="store_true",
                        help="per episode, write <model>-seed<seed>/: episode.json, Figures 3, 4 and the "
                             "Figure 5 timeline, child_camera.gif")
    parser.add_argument("--config", default=None, metavar="FILE", help="TOML configuration file")
    parser.add_argument("--out", default=None, metavar="DIR",
                        help="run folder (default runs/experiment-<timestamp>/); re-use it to resume")


def run(args) -> int:
    from ..config import load_config

    models = parse_models(args.models)
    k = check_k(args.episodes)
    if args.seed_base < 0 or args.seed_base + k - 1 > 2**31 - 1:
        raise ConfigError(f"--seed-base {args.seed_base}: seeds must lie in 0 .. 2**31 - 1")
    from ..episode import run_episode, write_outputs

    if args.figures:
        try:
            import matplotlib  # noqa: F401
        except ImportError:
            raise SeriateError("--figures needs matplotlib: pip install 'seriate[plots]'") from None
    if args.stream is not None:
        from ..vision.stream import read_meta

        read_meta(args.stream)  # a missing or truncated file: DataFileError before any episode
    cfg = load_config(args.config, {"world.n_cups": args.cups, "camera.source": args.source})
    folder = Path(args.out) if args.out else Path("runs") / time.strftime("experiment-%Y%m%d-%H%M%S")
    seeds = list(range(args.seed_base, args.seed_base + k))

    cache: dict = {}

    def episode(model: str, seed: int) -> dict:
        # the demonstration and what the child learned from it are shared by a seed's models
        if cache.get("seed") != seed:
            cache.clear()
            cache["seed"] = seed
        try:
            res = run_episode(cfg, model, seed, rescramble=args.rescramble, cache=cache,
                              stream=args.stream, keep_images=args.figures)
            if args.figures:
                out = folder / f"{model}-seed{seed}"
                write_outputs(res, out)
                print(f"\n{model}, seed {seed}: {res.actions_text() or 'no action'}\n"
                      f"  structure built: {res.structure_text()} ({'complete seriation' if res.complete else 'not complete'})"
                      f"\n  figures and animation: {out}", flush=True)
            return res.row()
        except SeriateError as exc:  # one episode's failure (a layout, a solver) is a row, not the end
            return {"model": model, "seed": seed, "n_cups": cfg.world.n_cups, "rescramble": args.rescramble,
                    "complete": False, "acts": 0, "error": str(exc)[:300]}

    rows = run_experiment(episode, models, seeds, folder / CSV_FILE)
    text = tables([r for r in rows if int(r["seed"]) in set(seeds)], models)
    try:
        (folder / TABLES_FILE).write_text(text + "\n")
    except OSError as exc:
        raise SeriateError(f"cannot write {str(folder / TABLES_FILE)!r}: {exc.strerror}") from None
    print(text)
    print(f"run folder: {folder}")
    return 0
