"""What a Dask worker runs: the episodes of one demonstration group, each result one file.

A task gets only plain data (configurations, seeds, keys, the results folder) and builds its
own PyBullet DIRECT clients inside the worker process (``seriate.episode.run_episode``; a client
does not survive pickling). The episodes of a group share one demonstration and what the child
learned from it (``run_episode``'s ``cache``): they differ only in settings that act after it
(the retrieval model, rescramble, the child's imitation settings). Before each episode the task
looks for its result file and skips a finished one, so a group rerun after its worker died
(the scheduler reschedules a lost worker's tasks) redoes only what was not finished.

Each result is written as ``<results>/<key>.json`` by a temp name and a rename in the same
folder (atomic on POSIX): a reader sees the whole file or none. An exception inside an episode
becomes that episode's error row; the other episodes go on.
"""

from __future__ import annotations

import json
import os
import socket
import time
import traceback
from pathlib import Path
from typing import Callable

EpisodeFn = Callable[..., dict]


def learning_key(cfg) -> str:
    """What shapes what the child learns from a given demonstration: the model's and the
    retrieval's settings (less the retrieval model, which acts only in imitation)."""
    d = cfg.to_dict()
    return json.dumps({"model": d["model"], "retrieval": {k: v for k, v in d["retrieval"].items() if k != "model"}},
                      sort_keys=True)


def real_episode(cfg, model: str, seed: int, rescramble: bool, cache: dict) -> dict:
    """One whole episode (demonstration, watching, imitation), its result row.

    The episodes of a group share the demonstration (the same world, caretaker, camera and
    seed: ``spec.episode_keys``), which the child's settings cannot change; ``cache`` keeps it
    for ``run_episode``. The first episode records the FeatureFrames the child saw; an episode
    with other model or retrieval settings learns again from those frames (the same frames in
    the same order: what it learns is what it would learn watching live), so the physics of the
    demonstration runs once per group."""
    from ..quiet import quiet_import_pybullet

    quiet_import_pybullet()
    from ..episode import Watched, run_episode, sections
    from ..imitation.learning import learn_from_stream

    lk = learning_key(cfg)
    record = None
    if cache.get("learned_seed") == seed and cache.get("learning") != lk and cache.get("frames"):
        w = cache["watched"]
        learned = learn_from_stream(cache["frames"], cfg.model, sections(cfg)[0])
        cache["watched"] = Watched(learned, w.demo, w.xy, w.initial, None, w.frames)
        cache["learning"] = lk
    elif cache.get("learned_seed") != seed and cache.get("need_frames", True):
        import tempfile

        _drop_frames(cache)
        fd, record = tempfile.mkstemp(prefix="seriate-frames-", suffix=".npz")
        os.close(fd)
        cache["frames"], cache["learning"] = record, lk
    res = run_episode(cfg, model, seed, rescramble=rescramble, cache=cache, record_stream=record)
    row = res.row()
    row["demo_ok"] = res.demo_ok
    row["demonstration_time"] = round(res.timings.demonstration, 3)
    return row


def _drop_frames(cache: dict) -> None:
    path = cache.pop("frames", None)
    if path:
        try:
            os.remove(path)
        except OSError:
            pass


def result_path(results: str | Path, key: str) -> Path:
    return Path(results) / f"{key}.json"


def read_result(path: Path) -> dict | None:
    """A result file's content, or None when it is missing or unreadable (then rerun)."""
    try:
        data = json.loads(path.read_text())
    except (OSError, ValueError):
        return None
    return data if isinstance(data, dict) and "row" in data else None


def write_result(results: str | Path, key: str, data: dict) -> Path:
    """Write one result atomically: a temp file in the same folder, flushed, then renamed."""
    path = result_path(results, key)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.{socket.gethostname()}.part")
    with tmp.open("w") as fh:
        json.dump(data, fh, sort_keys=True)
        fh.flush()
        os.fsync(fh.fileno())
    os.replace(tmp, path)
    return path


def run_group(episodes: list[dict], results: str, code: str, episode_fn: EpisodeFn | None = None,
              check_code: bool = False) -> list[dict]:
    """Run the episodes (dicts: key, point, seed, model, rescramble, config) that are not yet
    in ``results``; return every episode's result data, in order. ``check_code``: refuse to
    run (error rows) when this worker's code version is not ``code`` (a remote worker with
    another seriate installed; the embedded cluster's workers run the driver's files)."""
    from .version import code_version

    fn = episode_fn or real_episode
    # record the frames the child saw only when some episode will learn again from them
    cache: dict = {"need_frames": len({learning_key(ep["config"]) for ep in episodes}) > 1}
    out = []
    mine = code_version() if check_code else code
    for ep in episodes:
        path = result_path(results, ep["key"])
        done = read_result(path)
        if done is not None and not ep.get("retry"):
            out.append(done)
            continue
        t0 = time.perf_counter()
        data = {"key": ep["key"], "point": ep["point"], "seed": ep["seed"], "model": ep["model"],
                "rescramble": ep["rescramble"], "code": code, "host": socket.gethostname(),
                "pid": os.getpid()}
        if mine != code:
            data.update(outcome="exception", row={}, wall_time=0.0,
                        error=f"the worker's seriate code ({mine}) is not the driver's ({code}): "
                              f"install the same version on every worker")
        else:
            try:
                row = dict(fn(ep["config"], ep["model"], ep["seed"], ep["rescramble"], cache))
                data.update(outcome="ok", row=row, error=str(row.get("error", "") or ""))
            except Exception as exc:  # one episode's failure is its row; the others go on
                tb = traceback.extract_tb(exc.__traceback__)
                where = f" ({Path(tb[-1].filename).name}:{tb[-1].lineno})" if tb else ""
                data.update(outcome="exception", row={},
                            error=f"{type(exc).__name__}: {exc}"[:300] + where)
                _drop_frames(cache)
                cache.clear()
            data["wall_time"] = round(time.perf_counter() - t0, 3)
        try:
            write_result(results, ep["key"], data)
        except OSError:
            pass  # a results folder the worker cannot reach: the driver writes the returned data
        out.append(data)
    _drop_frames(cache)
    return out
