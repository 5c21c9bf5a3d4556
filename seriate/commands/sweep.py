"""``seriate sweep``: a developmental parameter study, many episodes over axes of settings on Dask.

From a sweep file (``seriate/sweep/spec.py`` shows its form) or flags::

    seriate sweep study.toml --out runs/tau
    seriate sweep --param model.assemblies.tau=0.95,0.99 --models forward,mcs --cups 3,5 \\
        --seeds 0-9 --out runs/tau

Everything is validated before any episode runs. The episodes run on an embedded Dask
``LocalCluster`` on 127.0.0.1 (``--workers N``, default one per core) or on an existing
cluster (``--scheduler tcp://HOST:8786``, ``tls://`` with ``--tls-*``). Each result is one
file in ``DIR/episodes/``; re-running the same command resumes. At the end: ``results.csv``,
``points.csv``, a table per parameter point on stdout and the figures in ``DIR``;
``--report DIR`` redraws them from the files.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

from ..errors import ConfigError, DataFileError, SeriateError

HELP = "a parameter study: episodes over axes of settings x seeds on Dask; results.csv, points.csv, figures"
TABLE_FILE = "table.txt"


def add_arguments(parser) -> None:
    parser.add_argument("file", nargs="?", default=None, metavar="SWEEP.toml",
                        help="sweep file: base configuration, [axes], seeds, combine (flags add to it)")
    parser.add_argument("--param", action="append", default=[], metavar="NAME=V1,V2",
                        help="an axis: a configuration field by dotted name and its values "
                             "(repeatable), e.g. model.assemblies.tau=0.95,0.99")
    parser.add_argument("--models", default=None, metavar="M1,M2",
                        help="retrieval models forward, callback, mcs (two or more: an axis)")
    parser.add_argument("--cups", default=None, metavar="N1,N2", help="numbers of cups, 2..8 (two or more: an axis)")
    parser.add_argument("--source", default=None, metavar="S1,S2",
                        help="the child's frame source: camera, ground_truth (two or more: an axis)")
    parser.add_argument("--rescramble", action="store_true",
                        help="hand the cups back rescrambled (an axis: --param rescramble=false,true)")
    parser.add_argument("--seeds", default=None, metavar="SEEDS", help="e.g. 0-29 or 0-9,20 (default 0-9)")
    parser.add_argument("--combine", default=None, choices=("grid", "zip"),
                        help="grid: every combination of the axes (default); zip: their i-th values together")
    parser.add_argument("--config", default=None, metavar="FILE", help="TOML configuration file: the base")
    parser.add_argument("--stage", default=None, metavar="NAME", help="a named developmental stage as the base")
    parser.add_argument("--out", default=None, metavar="DIR",
                        help="sweep folder (default runs/sweep-<timestamp>/); re-use it to resume")
    parser.add_argument("--workers", type=int, default=None, metavar="N",
                        help="worker processes of the embedded cluster (default one per core)")
    parser.add_argument("--scheduler", default=None, metavar="ADDR",
                        help="an existing Dask scheduler, tcp://HOST:8786 or tls://HOST:8786")
    parser.add_argument("--tls-ca-file", default=None, metavar="FILE", help="CA certificate for tls://")
    parser.add_argument("--tls-cert", default=None, metavar="FILE", help="client certificate for tls://")
    parser.add_argument("--tls-key", default=None, metavar="FILE", help="client key for tls://")
    parser.add_argument("--dry-run", action="store_true",
                        help="print the number of episodes and an estimate of the CPU time; run nothing")
    parser.add_argument("--retry-errors", action="store_true",
                        help="rerun finished episodes whose task raised an error")
    parser.add_argument("--report", default=None, metavar="DIR",
                        help="redraw the table and figures of a sweep folder from its files; run nothing")


def _list(text: str | None, flag: str) -> list | None:
    from ..sweep.spec import parse_value

    if text is None:
        return None
    vals = [parse_value(v) for v in text.split(",") if v.strip()]
    if not vals:
        raise ConfigError(f"{flag} {text!r} is empty")
    return vals


def plan_from_args(args):
    """The validated plan of the sweep file and flags (ConfigError naming what is wrong)."""
    from ..sweep.spec import build_plan, parse_param, read_sweep_file

    data = read_sweep_file(args.file) if args.file else {"axes": []}
    axes: list[tuple[str, object]] = list(data.get("axes", []))
    settings = {k: data[k] for k in ("cups", "source", "retrieval_model", "rescramble") if k in data}

    def put(name: str, values: list) -> None:
        nonlocal axes
        axes = [(a, v) for a, v in axes if a != name]
        axes.append((name, values))

    for text in args.param:
        put(*parse_param(text))
    for name, flag, text in (("retrieval_model", "--models", args.models), ("cups", "--cups", args.cups),
                             ("source", "--source", args.source)):
        vals = _list(text, flag)
        if vals is None:
            continue
        if len(vals) == 1:
            settings[name] = vals[0]
            axes = [(a, v) for a, v in axes if a != name]
        else:
            put(name, vals)
    if args.rescramble:
        settings["rescramble"] = True
    if args.workers is not None and args.workers < 1:
        raise ConfigError(f"--workers {args.workers}: at least 1")
    seeds = args.seeds if args.seeds is not None else data.get("seeds", "0-9")
    return build_plan(axes, seeds, args.combine or data.get("combine", "grid"),
                      config=args.config or data.get("config"), base=data.get("base"),
                      settings=settings, stage=args.stage or data.get("stage"))


def report(folder: Path, out=None) -> str:
    """The table of a sweep folder (from results.csv) and its figures, redrawn."""
    from ..sweep import results as R
    from ..sweep.figures import write_figures

    out = out or sys.stdout
    if not (folder / R.RESULTS_FILE).is_file():
        raise DataFileError(f"{str(folder)!r} holds no {R.RESULTS_FILE}: not a sweep folder, or nothing finished")
    axes, rows = R.read_results(folder)
    points = R.point_rows(axes, rows)
    R.write_points(folder, axes, points)
    text = R.table(axes, points)
    try:
        (folder / TABLE_FILE).write_text(text + "\n")
    except OSError as exc:
        raise SeriateError(f"cannot write {str(folder / TABLE_FILE)!r}: {exc.strerror}") from None
    figs = write_figures(folder, axes, rows)
    print(text, file=out)
    note = f"{len(figs)} figures" if figs or _has_mpl() else "no figures: pip install 'seriate[plots]'"
    print(f"sweep folder: {folder} ({len(rows)} episodes; {note})", file=out)
    return text


def _has_mpl() -> bool:
    try:
        import matplotlib  # noqa: F401
    except ImportError:
        return False
    return True


EPISODE_FN = None  # the episode function the workers run (None: seriate.sweep.tasks.real_episode)


def run(args) -> int:
    from ..sweep.runner import Where, default_workers, done_results, run_sweep
    from ..sweep.spec import estimate_cpu, groups

    if args.report is not None:
        report(Path(args.report))
        return 0
    plan = plan_from_args(args)
    Where(args.scheduler, args.workers, args.tls_ca_file, args.tls_cert, args.tls_key).check()
    folder = Path(args.out) if args.out else Path("runs") / time.strftime("sweep-%Y%m%d-%H%M%S")
    if folder.exists() and not folder.is_dir():
        raise SeriateError(f"--out {str(folder)!r} is a file, not a sweep folder")
    if args.dry_run:
        have = done_results(plan, folder) if folder.is_dir() else {}
        todo = [e for e in plan.episodes if e.key not in have]
        cpu = estimate_cpu(todo)
        workers = args.workers or (None if args.scheduler else default_workers())
        print(f"{len(plan.points)} parameter points x {len(plan.seeds)} seeds = {len(plan.episodes)} episodes"
              + (f", {len(have)} already done" if have else "") + f"; {len(todo)} to run in "
              f"{len(groups(todo))} demonstrations")
        print(f"estimated CPU time: {cpu / 3600:.2f} h ({cpu:.0f} s; from per-cup costs measured on this "
              f"project's 2-core machine)" + (f", about {cpu / workers / 60:.1f} min on {workers} workers"
                                               if workers else ""))
        return 0
    where = Where(args.scheduler, args.workers, args.tls_ca_file, args.tls_cert, args.tls_key)
    where.check()  # a bad address, missing certificate files: one line before anything runs
    run_sweep(plan, folder, where, EPISODE_FN, retry_errors=args.retry_errors)
    report(folder)
    return 0
