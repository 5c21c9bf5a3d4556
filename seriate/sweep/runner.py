"""Running a sweep's episodes on Dask distributed, resumably.

Where: by default an embedded ``LocalCluster`` started here and shut down at the end: worker
processes (PyBullet is not thread-safe and holds the GIL while it steps), one thread each, one
per core unless told; the scheduler, the workers' nannies and the dashboard listen on
127.0.0.1 only (a Dask scheduler runs whatever a connected client sends it). Or an existing
cluster at ``tcp://host:8786`` / ``tls://host:8786`` (``distributed.security.Security`` with
the given certificates).

What: one task per demonstration group (``spec.groups``), with an explicit key (Dask would
merge tasks of identical arguments). A task writes each result itself
(``tasks.write_result``); the driver also writes any returned result whose file is missing
(workers without the driver's filesystem). Resume: every episode whose result file exists is
skipped. A worker killed mid-task: the scheduler reruns its tasks elsewhere
(``distributed.scheduler.allowed-failures`` times, then the group's unfinished episodes are
recorded as lost, not as results, and the next run retries them). Ctrl-C: the tasks are
cancelled, the cluster is shut down, the finished results are collected, KeyboardInterrupt goes
on to the command line (exit 130).
"""

from __future__ import annotations

import json
import logging
import os
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import TextIO

from ..errors import SeriateError
from . import results as R
from .progress import Progress
from .spec import Episode, Plan, _task_data, groups
from .tasks import read_result, result_path, run_group, write_result

RESULTS_DIR = "episodes"
SWEEP_FILE = "sweep.json"
LOCALHOST = "127.0.0.1"


class SchedulerError(SeriateError):
    """The Dask scheduler cannot be reached or refused the connection."""


@dataclass
class Where:
    """Where the episodes run: an embedded cluster of ``workers`` processes or ``scheduler``."""

    scheduler: str | None = None
    workers: int | None = None
    tls_ca_file: str | None = None
    tls_cert: str | None = None
    tls_key: str | None = None

    def check(self) -> None:
        """Refuse a bad address or missing certificates before anything runs."""
        if self.scheduler is None:
            if self.tls_ca_file or self.tls_cert or self.tls_key:
                raise SchedulerError("--tls-* options are for --scheduler tls://...; the embedded "
                                     "cluster listens on 127.0.0.1 only")
            return
        addr = self.scheduler
        if not (addr.startswith("tcp://") or addr.startswith("tls://")):
            raise SchedulerError(f"--scheduler {addr!r}: expected tcp://HOST:PORT or tls://HOST:PORT")
        if addr.startswith("tls://") and not (self.tls_ca_file or self.tls_cert or self.tls_key):
            raise SchedulerError(f"--scheduler {addr!r}: a tls:// scheduler needs --tls-ca-file, "
                                 f"--tls-cert and --tls-key")
        self.security()

    def security(self):
        if not (self.tls_ca_file or self.tls_cert or self.tls_key):
            return None
        from distributed.security import Security

        for name, path in (("--tls-ca-file", self.tls_ca_file), ("--tls-cert", self.tls_cert),
                           ("--tls-key", self.tls_key)):
            if path is None or not Path(path).is_file():
                raise SchedulerError(f"{name} {path!r}: a TLS connection needs the CA, the client "
                                     f"certificate and its key as existing files")
        return Security(tls_ca_file=self.tls_ca_file, tls_client_cert=self.tls_cert,
                        tls_client_key=self.tls_key, require_encryption=True)


def default_workers() -> int:
    return max(1, len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1))


def local_cluster(workers: int):
    """The embedded cluster: processes, one thread each, everything on 127.0.0.1."""
    from distributed import LocalCluster

    return LocalCluster(n_workers=workers, processes=True, threads_per_worker=1, host=LOCALHOST,
                        scheduler_port=0, dashboard_address=f"{LOCALHOST}:0", silence_logs=logging.ERROR,
                        preload=["seriate.sweep.preload"])


def open_client(where: Where):
    """(client, cluster or None)."""
    from distributed import Client

    if where.scheduler is None:
        cluster = local_cluster(where.workers or default_workers())
        return Client(cluster), cluster
    where.check()
    addr, sec = where.scheduler, where.security()
    try:
        return Client(addr, security=sec, timeout="15s"), None
    except (OSError, TimeoutError) as exc:
        raise SchedulerError(f"cannot reach the Dask scheduler at {addr}: {exc}") from None


def done_results(plan: Plan, folder: Path, retry_errors: bool = False) -> dict[str, dict]:
    """Results already in the folder, by episode key."""
    out = {}
    rdir = Path(folder) / RESULTS_DIR
    for e in plan.episodes:
        d = read_result(result_path(rdir, e.key))
        if d is not None and not (retry_errors and d.get("outcome") != "ok"):
            out[e.key] = d
    return out


def collect(plan: Plan, folder: Path, have: dict[str, dict], lost: dict[str, dict] | None = None) -> list[dict]:
    """Write results.csv and points.csv for the plan's episodes that have a result (or were
    lost); return the results.csv rows."""
    lost = lost or {}
    rows = [R.episode_row(plan.axis_names, have.get(e.key) or lost[e.key])
            for e in plan.episodes if e.key in have or e.key in lost]
    R.write_results(folder, plan.axis_names, rows)
    axes, rows = R.read_results(folder)  # as text, as every reader sees them
    R.write_points(folder, axes, R.point_rows(axes, rows))
    return rows


def write_plan(plan: Plan, folder: Path) -> None:
    path = Path(folder) / SWEEP_FILE
    tmp = path.with_name(path.name + ".part")
    tmp.write_text(json.dumps(plan.describe(), indent=1, default=str))
    os.replace(tmp, path)


def run_sweep(plan: Plan, folder: str | Path, where: Where | None = None, episode_fn=None,
              stream: TextIO | None = None, retry_errors: bool = False, client=None,
              done_words: str = "done") -> list[dict]:
    """Run every episode of ``plan`` that has no result in ``folder``; collect; return the
    results.csv rows (in the plan's order). ``client``: a connected ``distributed.Client`` to
    use (left open) instead of the cluster ``where`` names. ``done_words``: the end of the
    "resuming: N of M ..." line."""
    stream = stream if stream is not None else sys.stderr
    folder = Path(folder).resolve()
    rdir = folder / RESULTS_DIR
    try:
        rdir.mkdir(parents=True, exist_ok=True)
        write_plan(plan, folder)
    except OSError as exc:
        raise SeriateError(f"cannot write the sweep folder {str(folder)!r}: {exc.strerror}") from None
    have = done_results(plan, folder, retry_errors)
    total = len(plan.episodes)
    todo = [e for e in plan.episodes if e.key not in have]
    if have:
        stream.write(f"resuming: {len(have)} of {total} {done_words}\n")
        stream.flush()
    lost: dict[str, dict] = {}
    own = client is None
    cluster = None
    try:
        if todo and own:
            client, cluster = open_client(where or Where())
            if cluster is not None:
                stream.write(f"embedded Dask cluster: {len(cluster.workers)} worker processes, scheduler "
                             f"{cluster.scheduler_address}, dashboard {cluster.dashboard_link}\n")
                stream.flush()
        if todo:
            _run(client, plan, todo, rdir, episode_fn, have, lost, stream, retry_errors, own and cluster is None)
    except KeyboardInterrupt:
        if own:
            _close(client, cluster)
            client = cluster = None
        have.update(done_results(plan, folder))  # written by tasks the driver had not heard of yet
        stream.write(f"\ninterrupted: {len(have)} of {total} episodes finished, kept in {folder}\n")
        stream.flush()
        raise
    finally:
        if own:
            _close(client, cluster)
        have.update({k: v for k, v in done_results(plan, folder).items() if k not in have})
        rows = collect(plan, folder, have, lost)
    return rows


def _close(client, cluster) -> None:
    for obj in (client, cluster):
        if obj is None:
            continue
        try:
            obj.close()
        except Exception:  # shutting down after an interruption: nothing more to save
            pass


def _run(client, plan: Plan, todo: list[Episode], rdir: Path, episode_fn, have: dict, lost: dict,
         stream: TextIO, retry_errors: bool, remote: bool) -> None:
    from distributed import as_completed

    bar = Progress(len(todo), stream)
    futures = {}
    for g in groups(todo):
        key = f"seriate-episodes-{g[0].demo_key}-{len(g)}-{g[-1].key[:8]}"
        data = [dict(_task_data(e), retry=retry_errors) for e in g]
        fut = client.submit(run_group, data, str(rdir), plan.code, episode_fn, remote, key=key, pure=False)
        futures[fut] = g
    try:
        for fut in as_completed(list(futures)):
            g = futures[fut]
            try:
                out = fut.result()
            except Exception as exc:  # the worker died too often (KilledWorker), or the task broke
                msg = f"{type(exc).__name__}: {exc}"[:300]
                for e in g:
                    d = read_result(result_path(rdir, e.key))
                    if d is not None:
                        have[e.key] = d
                    else:
                        lost[e.key] = {"key": e.key, "point": [list(p) for p in e.point], "seed": e.seed,
                                       "outcome": "lost", "row": {}, "error": msg}
                bar.step(f"{g[0].label} lost", error=len(g), n=len(g))
                continue
            for e, d in zip(g, out):
                if not result_path(rdir, e.key).exists():
                    write_result(rdir, e.key, d)  # a worker without this filesystem
                have[e.key] = d
            errors = sum(1 for d in out if d.get("outcome") != "ok" or d.get("error"))
            bar.step(g[0].label + (f" ({len(g)} episodes)" if len(g) > 1 else ""), error=errors, n=len(g))
    except BaseException:
        for f in futures:
            f.cancel()
        raise
    finally:
        bar.finish()
