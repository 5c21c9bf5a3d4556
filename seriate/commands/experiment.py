"""``seriate experiment``: K episodes per retrieval model over random layouts; strategy tables.

Each episode (``seriate.episode.run_episode``: the caretaker demonstrates, the child watches
through its camera and learns, then imitates with the retrieval model) gives one result row.
Rows are appended to ``episodes.csv`` in the run folder as each episode finishes (flushed and
synced), so an interrupted experiment loses no finished episode; ``--resume`` (or re-running
with the same ``--out``) skips the (model, seed) pairs already in the file. At the end a table
per model gives the frequency of each method (share of combining acts), of each criterion
(share of choices) and of complete seriation (share of episodes); it is also written to
``tables.txt``. Progress goes to stderr (a bar on a terminal, a line every 5 % in a log).

A resumed folder must have been run with the same settings that shape an episode (cups, frame
source, rescramble, stream, the whole configuration and the code version, kept in
``settings.json``); a difference is refused naming the setting. A ``--stream`` decides the
number of cups; a ``--cups`` that differs from it is refused before any episode runs.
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
from ..sweep.progress import Progress  # noqa: F401  (a bar on a terminal, lines in a log)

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


# ------------------------------------------------------------------------------------- resume
SETTINGS_FILE = "settings.json"


def episode_settings(cfg, rescramble: bool, stream: str | None) -> dict:
    """Every setting that shapes an episode of this experiment (compared when it resumes)."""
    from ..sweep.version import code_version

    return {"cups": cfg.world.n_cups, "source": cfg.camera.source, "rescramble": bool(rescramble),
            "stream": _stream_id(stream), "code version": code_version(), "configuration": cfg.to_dict()}


def _stream_id(stream: str | None) -> str | None:
    if stream is None:
        return None
    import hashlib

    return f"{Path(stream).name} (sha256 {hashlib.sha256(Path(stream).read_bytes()).hexdigest()[:16]})"


def _first_difference(old, new, prefix: str = "") -> tuple[str, object, object] | None:
    if isinstance(old, dict) and isinstance(new, dict):
        for k in [*new, *(k for k in old if k not in new)]:  # the named settings before the configuration
            d = _first_difference(old.get(k), new.get(k), f"{prefix}{'.' if prefix else ''}{k}")
            if d is not None:
                return d
        return None
    if isinstance(old, (list, tuple)) and isinstance(new, (list, tuple)):
        old, new = list(old), list(new)
    return None if old == new else (prefix, old, new)


def check_resume(folder: Path, settings: dict, rows: list[dict]) -> None:
    """Refuse to resume ``folder`` when a setting that shapes an episode differs from its first
    run's (ConfigError naming the setting); record the settings of a new folder."""
    import json

    path = folder / SETTINGS_FILE
    old = None
    if path.exists():
        try:
            old = json.loads(path.read_text())
        except (OSError, ValueError) as exc:
            raise DataFileError(f"cannot read {str(path)!r}: {exc}") from None
    elif rows:  # a folder of an earlier version: its rows say the cups and rescramble
        for r in rows:
            for name, col, want in (("cups", "n_cups", str(settings["cups"])),
                                    ("rescramble", "rescramble", str(settings["rescramble"]))):
                if r.get(col) and r[col] != want:
                    raise ConfigError(f"--out {str(folder)!r} holds episodes run with {name} = {r[col]}, "
                                      f"this run has {name} = {want}: use another --out folder")
    if old is not None:
        d = _first_difference(old, settings)
        if d is not None:
            name, a, b = d
            what = name if name in ("cups", "source", "rescramble", "stream", "code version") else \
                "configuration " + name.removeprefix("configuration.")
            raise ConfigError(f"--out {str(folder)!r} was run with {what} = {a!r}, this run has {b!r}: "
                              f"a resumed experiment must match every setting that shapes an episode; "
                              f"use another --out folder")
        return
    try:
        folder.mkdir(parents=True, exist_ok=True)
        tmp = path.with_name(path.name + ".part")
        tmp.write_text(json.dumps(settings, indent=1, sort_keys=True))
        os.replace(tmp, path)
    except OSError as exc:
        raise SeriateError(f"cannot write {str(path)!r}: {exc.strerror}") from None


def stream_cups(stream: str) -> int:
    """The number of cups in a recorded FeatureFrame stream (DataFileError if unreadable)."""
    from ..vision.stream import read_meta

    return sum(1 for k in read_meta(stream)["kinds"] if k == "cup")


# -------------------------------------------------------------------------------------- running
def run_experiment(episode: EpisodeFn, models: Iterable[str], seeds: list[int], csv_path: Path,
                   stream: TextIO = sys.stderr) -> list[dict]:
    """Run ``episode(model, seed)`` for every pair not yet in ``csv_path``; return all rows."""
    rows = read_rows(csv_path)
    have = {(r["model"], int(r["seed"])) for r in rows}
    models = tuple(models)
    todo = [(m, s) for s in seeds for m in models if (m, s) not in have]  # a seed's models together
    total = len(seeds) * len(models)
    if len(todo) < total:
        stream.write(f"resuming: {total - len(todo)} of {total} episodes already done\n")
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
            bar.step(f"{m} seed {s}", error=bool(row.get("error")))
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
    cups = args.cups
    if args.stream is not None:
        # a missing or truncated file: DataFileError before any episode; its cups decide
        n = stream_cups(args.stream)
        if cups is not None and cups != n:
            raise ConfigError(f"--stream {args.stream!r} was recorded with {n} cups, not --cups {cups}: "
                              f"leave out --cups or give --cups {n}")
        cups = n
    cfg = load_config(args.config, {"world.n_cups": cups, "camera.source": args.source})
    folder = Path(args.out) if args.out else Path("runs") / time.strftime("experiment-%Y%m%d-%H%M%S")
    seeds = list(range(args.seed_base, args.seed_base + k))
    check_resume(folder, episode_settings(cfg, args.rescramble or args.stream is not None, args.stream),
                 read_rows(folder / CSV_FILE))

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
