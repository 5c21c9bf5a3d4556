"""``seriate experiment``: K episodes per retrieval model over random layouts; strategy tables.

Each episode (``seriate.episode.run_episode``: the caretaker demonstrates, the child watches
through its camera and learns, then imitates with the retrieval model) gives one result row. The
experiment is a sweep with one axis, the retrieval model (``seriate.sweep``): the episodes run on
an embedded Dask cluster (``--workers N``, default one per core), a seed's models share its
demonstration, and each result is one file under ``episodes/`` written as it finishes, so an
interrupted experiment loses no finished episode; re-running with the same ``--out`` skips them
("resuming: N of M episodes already done"). ``episodes.csv`` (one row per episode, this
command's own columns) is rewritten from those files at the end, with the sweep's
``results.csv`` and ``points.csv`` beside it. A table per model gives the frequency of each
method (share of combining acts), of each criterion (share of choices, its chance share in the
same world states and its lift, observed / chance with a bootstrap 95 % interval) and of complete
seriation (share of episodes); it is also written to ``tables.txt``. Progress goes to stderr (a
bar on a terminal, a line every 5 % in a log).

A resumed folder must have been run with the same settings that shape an episode (cups, frame
source, rescramble, stream, the whole configuration and the code version, kept in
``settings.json``); a difference is refused naming the setting. A ``--stream`` decides the
number of cups; a ``--cups`` that differs from it is refused before any episode runs.
"""

from __future__ import annotations

import csv
import io
import math
import os
import sys
import time
from pathlib import Path
from typing import Iterable, TextIO

from ..analysis import CRITERIA, METHODS, lift
from ..errors import ConfigError, DataFileError, SeriateError
from ..sweep.progress import Progress  # noqa: F401  (a bar on a terminal, lines in a log)

HELP = "K imitation episodes per retrieval model over random layouts; strategy tables and CSV"
MODELS = ("forward", "callback", "mcs")
CSV_FILE = "episodes.csv"
TABLES_FILE = "tables.txt"
COLUMNS = ("model", "seed", "n_cups", "rescramble", "complete", "acts", *METHODS, *CRITERIA,
           *(f"chance_{c}" for c in CRITERIA), "actions", "structure", "simulated_time", "wall_time", "error")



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
    if rows and not (folder / "episodes").is_dir():
        # episodes.csv of an earlier version, without the result files it is now collected from:
        # resuming would rerun its episodes and rewrite it without them
        raise DataFileError(f"--out {str(folder)!r} holds {CSV_FILE} of an earlier seriate experiment "
                            f"(no episodes/ folder of results): use another --out folder")
    if old is not None:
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
def episode(cfg, model: str, seed: int, rescramble: bool, cache: dict, stream: str | None = None,
            figures: str | None = None, rerun: bool = False) -> dict:
    """One experiment episode in a worker (``seriate.sweep.tasks`` episode function): its row;
    ``figures``: write its folder ``<figures>/<model>-seed<seed>/`` (Figures 3-5, animation);
    ``rerun`` (with ``figures``): episode.rrd there too, a Rerun recording of the episode."""
    from ..episode import run_episode, write_outputs
    from ..quiet import quiet_import_pybullet

    quiet_import_pybullet()
    tape = _episode_tape(cache, seed, stream) if rerun and figures is not None else None
    try:
        res = run_episode(cfg, model, seed, rescramble=rescramble, cache=cache, stream=stream,
                          keep_images=figures is not None, keep_log=tape is not None, tape=tape)
    except SeriateError as exc:  # one episode's failure (a layout, a solver) is a row, not the end
        return {"model": model, "seed": seed, "n_cups": cfg.world.n_cups, "rescramble": rescramble,
                "complete": False, "acts": 0, "error": str(exc)[:300]}
    finally:
        if tape is not None and "watching" in tape.phases and cache.get("learned_seed") == seed:
            cache["tape_seed"], cache["tape"] = seed, tape.phases["watching"]  # the seed's other models reuse it
    if figures is not None:
        folder = Path(figures) / f"{model}-seed{seed}"
        write_outputs(res, folder)
        if tape is not None:
            from ..recording.rerun_log import RECORDING_FILE, write_recording

            write_recording(folder / RECORDING_FILE, tape, res, res.watched)
    return res.row()


def _episode_tape(cache: dict, seed: int, stream: str | None):
    """A Tape for one episode; the watching phase of the seed's demonstration when a model before
    it recorded it (the seed's models share that demonstration through ``cache``)."""
    from ..recording import Tape

    tape = Tape()
    if stream is None and cache.get("learned_seed") == seed:
        if cache.get("tape_seed") == seed:
            tape.phases["watching"] = cache["tape"]
        else:  # a demonstration watched without a tape: watch it again, recorded
            cache.pop("learned_seed", None)
    return tape


def experiment_rows(episodes: list, results: list[dict]) -> list[dict]:
    """episodes.csv rows (COLUMNS, as text) of the episodes' (``seriate.sweep.spec.Episode``)
    result data."""
    out = []
    for e, d in zip(episodes, results):
        row = dict(d.get("row") or {})
        row.setdefault("model", e.model)
        row.setdefault("seed", e.seed)
        row.setdefault("n_cups", e.config.world.n_cups)
        row.setdefault("rescramble", e.rescramble)
        row.setdefault("complete", False)
        row.setdefault("acts", 0)
        if d.get("error") and not row.get("error"):
            row["error"] = d["error"]
        out.append({k: str(row.get(k, "")) for k in COLUMNS})
    return out


def experiment_plan(models: Iterable[str], seeds: list[int], cups: int, source: str, rescramble: bool,
                    config: str | None = None, extra: dict | None = None, code: str | None = None,
                    stage: str | None = None):
    """The sweep of an experiment: one axis, the retrieval model; a seed's models side by side
    (they share its demonstration). ``stage``: a developmental stage's settings under it
    (``seriate.stages``)."""
    from ..sweep.spec import build_plan

    plan = build_plan([("retrieval_model", list(models))], seeds, config=config, stage=stage,
                      settings={"cups": cups, "source": source, "rescramble": rescramble}, extra=extra, code=code)
    order = sorted(range(len(plan.episodes)), key=lambda i: (plan.episodes[i].seed, i))
    plan.episodes = [plan.episodes[i] for i in order]
    return plan


EPISODE_FN = None  # the episode function the workers run (None: ``episode`` above)


def run_experiment(plan, folder: Path, workers: int | None = None, episode_fn=None,
                   stream: TextIO | None = None) -> list[dict]:
    """Run the plan's episodes not yet in ``folder`` on the sweep machinery; write episodes.csv;
    return its rows."""
    from ..sweep.runner import Where, done_results, run_sweep

    stream = stream if stream is not None else sys.stderr
    try:
        run_sweep(plan, folder, Where(workers=workers), episode_fn, stream=stream,
                  done_words="episodes already done")
    finally:  # also after Ctrl-C: episodes.csv holds every finished episode
        have = done_results(plan, folder)
        done = [e for e in plan.episodes if e.key in have]
        rows = experiment_rows(done, [have[e.key] for e in done])
        _rewrite(folder / CSV_FILE, rows)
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
        out.append(f"  {'':<22}{'count':>7}{'freq':>8}{'chance':>8}{'lift [95 % CI]':>22}")
        for k in METHODS:
            c = sum(int(r[k] or 0) for r in rs)
            out.append(f"  method {k:<15}{c:>7}{c / acts if acts else 0.0:>8.2f}")
        lifts = lift([r for r in rs if all(r.get(f"chance_{c}") not in ("", None) for c in CRITERIA)])
        for k in CRITERIA:
            c = sum(int(r[k] or 0) for r in rs)
            lf = lifts[k]
            ci = f"{lf.lift:.2f} [{lf.lo:.2f}, {lf.hi:.2f}]" if math.isfinite(lf.lift) else "-"
            ch = f"{lf.chance:.2f}" if math.isfinite(lf.chance) else "-"
            out.append(f"  criterion {k:<12}{c:>7}{c / acts if acts else 0.0:>8.2f}{ch:>8}{ci:>22}")
        done = sum(_truthy(r["complete"]) for r in rs)
        out.append(f"  {'complete seriation':<22}{done:>7}{done / len(rs):>8.2f}")
    return "\n".join(out)


# ------------------------------------------------------------------------------------------ CLI
def add_arguments(parser) -> None:
    parser.add_argument("-K", "--episodes", type=int, default=20, metavar="K",
                        help="episodes per model (default 20), seeds seed-base .. seed-base + K - 1")
    parser.add_argument("--models", default=None,
                        help="comma-separated retrieval models: forward, callback, mcs (default all; with"
                             " --stage, the stage's own)")
    parser.add_argument("--stage", default=None, metavar="NAME",
                        help="a developmental stage of seriate.stages (12m, 20m, 30m): its parameter values"
                             " and retrieval model (docs/development.md)")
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
    parser.add_argument("--rerun", action="store_true",
                        help="with --figures: also episode.rrd in each episode's folder, a Rerun recording "
                             "(seriate view FOLDER; needs the viewer extra)")
    parser.add_argument("--config", default=None, metavar="FILE", help="TOML configuration file")
    parser.add_argument("--out", default=None, metavar="DIR",
                        help="run folder (default runs/experiment-<timestamp>/); re-use it to resume")
    parser.add_argument("--workers", type=int, default=None, metavar="N",
                        help="worker processes of the embedded Dask cluster (default one per core)")


def run(args) -> int:
    from functools import partial

    from ..config import load_config

    stage = getattr(args, "stage", None)
    if stage is not None:
        from ..stages import STAGES, StageError

        if stage not in STAGES:
            raise StageError(f"--stage {stage!r}: unknown stage; known stages: {', '.join(STAGES)}")
    if args.models is not None:
        models = parse_models(args.models)
    else:
        models = (STAGES[stage].retrieval_model,) if stage is not None else tuple(MODELS)
    k = check_k(args.episodes)
    if args.seed_base < 0 or args.seed_base + k - 1 > 2**31 - 1:
        raise ConfigError(f"--seed-base {args.seed_base}: seeds must lie in 0 .. 2**31 - 1")
    workers = getattr(args, "workers", None)
    if workers is not None and workers < 1:
        raise ConfigError(f"--workers {workers}: at least 1")
    if args.figures:
        try:
            import matplotlib  # noqa: F401
        except ImportError:
            raise SeriateError("--figures needs matplotlib: pip install 'seriate[plots]'") from None
    rerun = bool(getattr(args, "rerun", False))
    if rerun:
        if not args.figures:
            raise ConfigError("--rerun writes episode.rrd into each episode's figure folder: add --figures")
        from ..recording.rerun_log import require_rerun

        require_rerun()  # a missing extra: one line, before any episode
    cups = args.cups
    if args.stream is not None:
        # a missing or truncated file: DataFileError before any episode; its cups decide
        n = stream_cups(args.stream)
        if cups is not None and cups != n:
            raise ConfigError(f"--stream {args.stream!r} was recorded with {n} cups, not --cups {cups}: "
                              f"leave out --cups or give --cups {n}")
        cups = n
    cfg = load_config(args.config, {"world.n_cups": cups, "camera.source": args.source})
    if stage is not None:  # the stage's values shape every episode: part of the resume check
        from ..stages import apply_stage

        cfg = apply_stage(cfg, stage)
    folder = Path(args.out) if args.out else Path("runs") / time.strftime("experiment-%Y%m%d-%H%M%S")
    seeds = list(range(args.seed_base, args.seed_base + k))
    rescramble = bool(args.rescramble or args.stream is not None)  # a stream's cups come rescrambled
    settings = episode_settings(cfg, rescramble, args.stream)
    check_resume(folder, settings, read_rows(folder / CSV_FILE))
    plan = experiment_plan(models, seeds, cfg.world.n_cups, cfg.camera.source, rescramble, args.config,
                           {"stream": settings["stream"]} if args.stream else None, stage=stage)
    fn = EPISODE_FN or partial(episode, stream=str(Path(args.stream).resolve()) if args.stream else None,
                               figures=str(folder.resolve()) if args.figures else None, rerun=rerun)
    rows = run_experiment(plan, folder, workers, fn)
    if args.figures:
        for r in rows:
            print(f"\n{r['model']}, seed {r['seed']}: {r['actions'] or 'no action'}\n"
                  f"  structure built: {r['structure']} ({'complete seriation' if _truthy(r['complete']) else 'not complete'})"
                  f"\n  figures and animation{' and recording' if rerun else ''}: "
                  f"{folder / (r['model'] + '-seed' + r['seed'])}", flush=True)
    text = tables(rows, models)
    try:
        (folder / TABLES_FILE).write_text(text + "\n")
    except OSError as exc:
        raise SeriateError(f"cannot write {str(folder / TABLES_FILE)!r}: {exc.strerror}") from None
    print(text)
    print(f"run folder: {folder}")
    return 0
