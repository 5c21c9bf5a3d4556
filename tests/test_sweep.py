"""`seriate sweep`: validation, episode keys, the embedded cluster on 127.0.0.1, results that
survive an exception, a killed worker and Ctrl-C, resume and a changed axis, determinism.

Most runs use a small real episode function (``nest_episode``: a seeded random order of nesting
moves classified by seriate.analysis, no physics) on a real Dask LocalCluster, so that the
machinery is tested in seconds; one test runs real 2-cup ground-truth episodes with 1 and with 2
workers and compares results.csv.
"""

import csv
import io
import json
import os
import random
import signal
import threading
import time
from pathlib import Path

import cloudpickle
import psutil
import pytest

import sys

from seriate.analysis import classify_acts, summarise, with_criteria
from seriate.cli import main
from seriate.errors import ConfigError
from seriate.sweep import results as R
from seriate.sweep.runner import RESULTS_DIR, Where, local_cluster, run_sweep
from seriate.sweep.spec import build_plan, groups, parse_seeds
from seriate.world.state import WorldState

cloudpickle.register_pickle_by_value(sys.modules[__name__])  # the workers run this module's functions
MARKS = "SERIATE_TEST_SWEEP_DIR"  # a folder the episode functions below use to talk to the test


def _state(n, parent):
    cups = {f"cup{k}": {"index": k, "position": [0.2, -0.2 + 0.1 * k, 0.72], "orientation": [0, 0, 0, 1],
                        "tilt": 0.0, "parent": parent.get(f"cup{k}"),
                        "relation": "inside" if f"cup{k}" in parent else None, "hidden": False}
            for k in range(n)}
    return WorldState.from_dict({"t": 0.0, "cups": cups, "hidden": [], "held": {}})


def nest_episode(cfg, model, seed, rescramble, cache):
    """Nest cups k -> k+1 in an order drawn from the seed (forward: one move only); the
    "demonstration" (the order) is drawn once per group and shared through ``cache``."""
    n = cfg.world.n_cups
    marks = os.environ.get(MARKS)
    if seed == 13:
        raise RuntimeError("a layout that cannot be built")
    if marks and seed == 7 and not Path(marks, "killed").exists():  # the worker is killed here
        Path(marks, "pid").write_text(str(os.getpid()))
        time.sleep(60)
    if marks and seed >= 20:
        time.sleep(0.4)
    fresh = cache.get("seed") != seed
    if fresh:
        cache.clear()
        steps = list(range(n - 1))
        random.Random(seed).shuffle(steps)
        cache.update(seed=seed, steps=steps)
    steps = cache["steps"][:1] if model == "forward" else cache["steps"]
    parent, states = {}, [_state(n, {})]
    for k in steps:
        parent[f"cup{k}"] = f"cup{k + 1}"
        states.append(_state(n, dict(parent)))
    acts = [with_criteria(a, b, "left", (0.3, 0.0), -1.0) for a, b in zip(classify_acts(states), states)]
    row = {"complete": states[-1].chain_in_order([f"cup{k}" for k in range(n)]), **summarise(acts).as_row(),
           "actions": f"demonstration {'computed' if fresh else 'reused'}", "simulated_time": 1.0, "error": ""}
    return row


def _plan(axes, seeds="0-3", **kw):
    kw.setdefault("settings", {"cups": 4})
    return build_plan(axes, seeds, code="test", **kw)


def _rows(folder):
    with open(Path(folder) / R.RESULTS_FILE) as fh:
        return list(csv.DictReader(fh))


# ------------------------------------------------------------------------------- validation
def _sweep_file(tmp_path, text, name="s.toml"):
    p = tmp_path / name
    p.write_bytes(text if isinstance(text, bytes) else text.encode())
    return str(p)


@pytest.mark.parametrize("text, message", [
    ('seeds = "0-3"\n[axes]\nmodel.assemblies.taux = [0.9]\n', "axis model.assemblies.taux: unknown configuration key"),
    ('[axes]\nmodel.assemblies.tau = [0.95, 1.0]\n', "axis model.assemblies.tau: model.assemblies.tau = 1.0 is out of range"),
    ('[axes]\nretrieval_model = []\n', "axis retrieval_model is empty"),
    ('[axes]\ncups = [3, 9]\n', "axis cups: world.n_cups = 9 is out of range"),
    ('[axes]\nretrieval_model = ["mcs", "backward"]\n', "retrieval_model = 'backward' is not allowed"),
    ('[axes]\nrescramble = [false, "yes"]\n', "rescramble = 'yes': expected true or false"),
    ('[axes]\nworld.seed = [1, 2]\n', "world.seed is set by the sweep's seeds"),
    ('[axes]\n"demo.strategy" = ["pot", "pot"]\n', "axis demo.strategy repeats a value"),
    ('combine = "zip"\n[axes]\ncups = [2, 3]\nrescramble = [true]\n', "needs axes of one length: cups has 2"),
    ('seeds = "9-3"\n', "seeds: '9-3'"),
    ('seeds = ""\n', "seeds is empty"),
    ('sedes = "0-3"\n', "unknown key 'sedes'"),
    ('[base]\nmodel.assemblies.tua = 0.9\n', "base: unknown configuration key 'model.assemblies.tua'"),
    ('stage = "toddler"\n', "unknown stage 'toddler'"),
    ('[axes\n', "is not valid TOML"),
    (b'[axes]\ncups = [3]\n# caf\xe9\n', "is not UTF-8"),
    # a point whose whole configuration breaks a cross-field rule
    ('[axes]\n"world.layout_depth" = [0.36, 0.9]\n', "parameter point world.layout_depth = 0.9: world.layout_near"),
])
def test_bad_sweep_files(tmp_path, capsys, text, message):
    path = _sweep_file(tmp_path, text)
    assert main(["sweep", path, "--dry-run", "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip()
    assert message in err and len(err.splitlines()) == 1, err
    assert not (tmp_path / "out").exists()


def test_bad_flags(capsys):
    for argv, message in [(["--param", "model.assemblies.tau"], "expected NAME=VALUE"),
                          (["--param", "model.assemblies.tau=0.9,0.9"], "repeats a value"),
                          (["--models", "forward,nope"], "'nope' is not allowed"),
                          (["--workers", "0"], "--workers 0: at least 1"),
                          (["--seeds", "0-x"], "is not a seed or a range"),
                          (["--stage", "infant"], "unknown stage 'infant'"),

                          (["--report", "/nonexistent/sweep"], "holds no results.csv")]:
        assert main(["sweep", "--cups", "2", "--seeds", "0", "--dry-run", *argv]) == 2, argv
        err = capsys.readouterr().err.strip()
        assert message in err and len(err.splitlines()) == 1, (argv, err)


def test_bad_scheduler_options(tmp_path, capsys):
    """Refused before anything runs (no episode, no connection attempt)."""
    base = ["sweep", "--cups", "2", "--seeds", "0", "--out", str(tmp_path / "s")]
    for argv, message in [(["--tls-cert", "c.pem"], "--tls-* options are for --scheduler"),
                          (["--scheduler", "tls://127.0.0.1:1", "--tls-ca-file", "/nonexistent"],
                           "--tls-ca-file '/nonexistent'"),
                          (["--scheduler", "tls://127.0.0.1:1"], "needs --tls-ca-file"),
                          (["--scheduler", "http://x:8786"], "expected tcp://HOST:PORT")]:
        assert main([*base, *argv]) == 2, argv
        err = capsys.readouterr().err.strip()
        assert message in err and len(err.splitlines()) == 1, (argv, err)


def test_dry_run_counts_and_estimates(tmp_path, capsys):
    sweep = _sweep_file(tmp_path, 'seeds = "0-9"\ncups = 3\n[axes]\nmodel.assemblies.tau = [0.95, 0.98, 0.99]\n'
                                  'retrieval_model = ["forward", "mcs"]\n')
    assert main(["sweep", sweep, "--dry-run"]) == 0
    out = capsys.readouterr().out
    assert "6 parameter points x 10 seeds = 60 episodes" in out
    assert "60 to run in 10 demonstrations" in out  # a seed's six child variants share one
    assert "estimated CPU time" in out
    assert main(["sweep", "--param", "model.assemblies.tau=0.95,0.99", "--models", "forward,mcs",
                 "--cups", "3,5", "--seeds", "0-9", "--dry-run"]) == 0
    assert "8 parameter points x 10 seeds = 80 episodes" in capsys.readouterr().out


def test_stage_as_base_and_as_axis(monkeypatch):
    """A named developmental stage (seriate.stages.STAGES: configuration values and a retrieval
    model) as the base or as an axis, the other axes over it; an unknown one is refused."""
    import types

    import seriate

    stage = types.SimpleNamespace
    fake = types.ModuleType("seriate.stages")
    fake.STAGES = {"young": stage(retrieval_model="forward", overrides={"model.assemblies.tau": 0.95}),
                   "old": stage(retrieval_model="mcs", overrides={"model.assemblies.tau": 0.99,
                                                                   "retrieval.theta_p": 0.7})}
    monkeypatch.setitem(sys.modules, "seriate.stages", fake)
    monkeypatch.setattr(seriate, "stages", fake, raising=False)
    p = _plan([], seeds="0", stage="young")
    assert p.model == "forward" and p.base.model.assemblies.tau == 0.95
    p = _plan([("stage", ["young", "old"]), ("retrieval.theta_p", [0.9])], seeds="0")
    assert [(e.model, e.config.model.assemblies.tau, e.config.retrieval.theta_p) for e in p.episodes] == \
        [("forward", 0.95, 0.9), ("mcs", 0.99, 0.9)]
    assert len(groups(p.episodes)) == 1  # the stage changes the child, not the demonstration
    with pytest.raises(ConfigError, match="axis stage: unknown stage 'baby'; known stages: young, old"):
        _plan([("stage", ["young", "baby"])])
    fake.STAGES["bad"] = stage(retrieval_model="mcs", overrides={"model.assemblies.tau": 2.0})
    with pytest.raises(ConfigError, match="stage 'bad': model.assemblies.tau = 2.0 is out of range"):
        _plan([], stage="bad")


def test_seeds_and_keys():
    assert parse_seeds("0-3,7,2") == [0, 1, 2, 3, 7] and parse_seeds(5) == [5] and parse_seeds([4, 1]) == [4, 1]
    with pytest.raises(ConfigError):
        parse_seeds("1-")
    a = _plan([("retrieval_model", ["forward", "mcs"]), ("rescramble", [False, True]),
               ("imitation.max_acts", [6, 12]), ("model.assemblies.tau", [0.95, 0.99])], seeds="0-1")
    assert len(a.episodes) == 32 and len({e.key for e in a.episodes}) == 32
    # the child's settings cannot change the demonstration: one group per seed, those that
    # learn alike (model.assemblies.tau) side by side
    g = groups(a.episodes)
    assert [len(x) for x in g] == [16, 16] and [{e.seed for e in x} for x in g] == [{0}, {1}]
    assert [e.config.model.assemblies.tau for e in g[0]] == [0.95] * 8 + [0.99] * 8
    w = _plan([("world.cup_friction", [0.5, 0.6]), ("camera.fps", [30.0, 20.0])], seeds="0")
    assert len(groups(w.episodes)) == 4  # the world and the camera shape what the child sees
    b = _plan([("retrieval_model", ["forward", "mcs"]), ("rescramble", [False, True]),
               ("imitation.max_acts", [6, 12]), ("model.assemblies.tau", [0.95, 0.99])], seeds="0-1")
    assert [e.key for e in a.episodes] == [e.key for e in b.episodes]  # a key is reproducible
    c = build_plan([("retrieval_model", ["forward"])], "0", settings={"cups": 4}, code="other")
    d = build_plan([("retrieval_model", ["forward"])], "0", settings={"cups": 4}, code="test")
    e = build_plan([("retrieval_model", ["forward"])], "0", settings={"cups": 3}, code="test")
    assert len({c.episodes[0].key, d.episodes[0].key, e.episodes[0].key}) == 3  # code version, cups


# -------------------------------------------------------------------------- the local cluster
def test_embedded_cluster_listens_on_localhost_only():
    from distributed import Client

    def listening():
        procs = [psutil.Process()] + psutil.Process().children(recursive=True)
        return {(p.pid, c.laddr) for p in procs for c in p.net_connections(kind="inet")
                if c.status == psutil.CONN_LISTEN}

    before = listening()  # (sockets another test of this process may have left open)
    cluster = local_cluster(1)
    try:
        with Client(cluster) as client:
            assert client.submit(os.getpid, pure=False).result() != os.getpid()  # a worker process
            assert cluster.scheduler_address.startswith("tcp://127.0.0.1:")
            assert cluster.dashboard_link.startswith("http://127.0.0.1:")
            new = listening() - before
            assert len({pid for pid, _ in new}) >= 2 and len(new) >= 3  # scheduler, dashboard; the worker
            assert all(a.ip == "127.0.0.1" for _, a in new), new
    finally:
        cluster.close()


def test_existing_scheduler_and_its_workers_code(tmp_path):
    """--scheduler tcp://...: the episodes run on that cluster, which stays up; a worker whose
    seriate code is not the driver's records error rows, not results."""
    from distributed import Client

    from seriate.sweep.version import code_version

    cluster = local_cluster(1)
    try:
        where = Where(scheduler=cluster.scheduler_address)
        other = run_sweep(_plan([("cups", [3])], seeds="0-1"), tmp_path / "a", where, nest_episode,
                          stream=io.StringIO())
        assert [r["outcome"] for r in other] == ["exception"] * 2
        assert "is not the driver's" in other[0]["error"]
        with Client(cluster.scheduler_address) as c:  # still up; its worker's code version:
            assert len(c.scheduler_info()["workers"]) == 1
            theirs = c.submit(code_version, pure=False).result()  # (this tree may change under a test)
        same = build_plan([("cups", [3])], "0-1", code=theirs)
        rows = run_sweep(same, tmp_path / "b", where, nest_episode, stream=io.StringIO())
        assert [r["outcome"] for r in rows] == ["ok"] * 2
    finally:
        cluster.close()


# ------------------------------------------------------------------ results that survive anything
def test_error_row_resume_and_changed_axis(tmp_path):
    from distributed import Client

    cluster = local_cluster(2)
    try:
        with Client(cluster) as client:
            _error_row_resume_and_changed_axis(tmp_path, client)
    finally:
        cluster.close()


def _error_row_resume_and_changed_axis(tmp_path, client):
    """(on one cluster, the client handed to run_sweep)"""
    folder = tmp_path / "sweep"
    plan = _plan([("retrieval_model", ["forward", "mcs"])], seeds=[11, 12, 13])
    err = io.StringIO()
    rows = run_sweep(plan, folder, None, nest_episode, stream=err, client=client)
    assert len(rows) == 6 and "\r" not in err.getvalue() and "errors 2" in err.getvalue()
    bad = [r for r in rows if r["outcome"] == "exception"]
    assert [r["seed"] for r in bad] == ["13", "13"]
    assert "RuntimeError: a layout that cannot be built" in bad[0]["error"]
    good = [r for r in rows if r["outcome"] == "ok"]
    # a seed's models share one demonstration: computed by the first, reused by the second
    assert [r["actions"] for r in good] == ["demonstration computed"] * 2 + ["demonstration reused"] * 2
    points = list(csv.DictReader(open(folder / R.POINTS_FILE)))
    assert [(p["retrieval_model"], p["episodes"], p["failed"]) for p in points] == [("forward", "3", "1"), ("mcs", "3", "1")]
    assert [p["complete"] for p in points] == ["0.0000", "1.0000"]  # 4 cups: forward stops after one move
    files = {p.name: p.stat().st_mtime_ns for p in (folder / RESULTS_DIR).iterdir()}
    assert len(files) == 6 and not any(n.endswith(".part") for n in files)

    # the same sweep again: nothing runs
    err = io.StringIO()
    assert _rows_equal(run_sweep(plan, folder, Where(workers=1), nest_episode, stream=err), rows)
    assert "resuming: 6 of 6 done" in err.getvalue() and "embedded Dask cluster" not in err.getvalue()  # none started
    # a value added to an axis: only its episodes run
    wider = _plan([("retrieval_model", ["forward", "mcs", "callback"])], seeds=[11, 12, 13])
    err = io.StringIO()
    rows3 = run_sweep(wider, folder, None, nest_episode, stream=err, client=client)
    assert "resuming: 6 of 9 done" in err.getvalue() and "3/3" in err.getvalue()
    assert len(rows3) == 9 and {p.name: p.stat().st_mtime_ns for p in (folder / RESULTS_DIR).iterdir()
                                if p.name in files} == files
    # a result file cut short (or foreign) is rerun
    victim = folder / RESULTS_DIR / f"{wider.episodes[0].key}.json"
    victim.write_text('{"key": "abc", "ro')
    err = io.StringIO()
    run_sweep(wider, folder, None, nest_episode, stream=err, client=client)
    assert "resuming: 8 of 9 done" in err.getvalue() and json.loads(victim.read_text())["outcome"] == "ok"


def _rows_equal(a, b, skip=R.TIMING_COLUMNS):
    strip = lambda rs: [{k: str(v) for k, v in r.items() if k not in skip} for r in rs]  # noqa: E731
    return strip(a) == strip(b)


def test_killed_worker_reruns_its_task_elsewhere(tmp_path, monkeypatch):
    """kill -9 of the worker running seed 7: the scheduler reruns its task, nothing finished
    is lost or rerun, the sweep completes."""
    marks = tmp_path / "marks"
    marks.mkdir()
    monkeypatch.setenv(MARKS, str(marks))  # before the workers start: they inherit it
    folder = tmp_path / "sweep"
    plan = _plan([("retrieval_model", ["mcs"])], seeds=[1, 2, 3, 7, 20, 21, 22, 23])
    killed = {}

    def killer():
        t0 = time.time()
        while time.time() - t0 < 120 and not (marks / "pid").exists():
            time.sleep(0.05)
        time.sleep(0.2)
        pid = int((marks / "pid").read_text())
        done = sorted(p.name for p in (folder / RESULTS_DIR).glob("*.json"))
        killed.update(pid=pid, done={n: (folder / RESULTS_DIR / n).read_text() for n in done})
        (marks / "killed").write_text("")
        os.kill(pid, signal.SIGKILL)

    t = threading.Thread(target=killer, daemon=True)
    t.start()
    rows = run_sweep(plan, folder, Where(workers=2), nest_episode, stream=io.StringIO())
    t.join(5)
    assert killed, "the episode to kill never started"
    assert not psutil.pid_exists(killed["pid"]) or psutil.Process(killed["pid"]).status() == psutil.STATUS_ZOMBIE
    assert [r["outcome"] for r in rows] == ["ok"] * 8, [r["error"] for r in rows]
    seven = json.loads((folder / RESULTS_DIR / f"{plan.episodes[3].key}.json").read_text())
    assert seven["pid"] != killed["pid"]
    for name, text in killed["done"].items():  # finished before the kill: kept as they were
        assert (folder / RESULTS_DIR / name).read_text() == text


def test_ctrl_c_keeps_finished_episodes_and_resumes(tmp_path, monkeypatch, capsys):
    """SIGINT during `seriate sweep`: exit 130, finished results kept (results.csv written),
    the workers shut down; the same command then runs only what was left."""
    from seriate.commands import sweep as cmd

    marks = tmp_path / "marks"
    marks.mkdir()
    monkeypatch.setenv(MARKS, str(marks))
    monkeypatch.setattr(cmd, "EPISODE_FN", nest_episode)
    folder = tmp_path / "sweep"
    argv = ["sweep", "--cups", "3", "--models", "mcs", "--seeds", "20-29", "--workers", "1", "--out", str(folder)]
    before = {p.pid for p in psutil.Process().children(recursive=True)}

    def interrupt():
        t0 = time.time()
        while time.time() - t0 < 120 and len(list((folder / RESULTS_DIR).glob("*.json"))) < 2:
            time.sleep(0.05)
        os.kill(os.getpid(), signal.SIGINT)

    threading.Thread(target=interrupt, daemon=True).start()
    assert main(argv) == 130
    err = capsys.readouterr().err
    assert "interrupted:" in err and "kept in" in err
    kept = _rows(folder)
    assert 2 <= len(kept) < 10 and all(r["outcome"] == "ok" for r in kept)
    time.sleep(0.5)
    left = [" ".join(p.cmdline()) for p in psutil.Process().children(recursive=True)
            if p.pid not in before and p.is_running() and p.status() != psutil.STATUS_ZOMBIE]
    # multiprocessing's resource tracker stays for the life of this process; no worker may
    assert not [c for c in left if "resource_tracker" not in c], left
    assert main(argv) == 0
    out, err = capsys.readouterr()
    assert f"resuming: {len(kept)} of 10 done" in err
    assert len(_rows(folder)) == 10 and "mcs" not in out.splitlines()[0]


# ------------------------------------------------------------------------ real episodes, 1 vs 2
def test_real_episodes_same_results_with_one_and_two_workers(tmp_path, capsys):
    """2-cup ground-truth episodes (mcs, seeds 0 and 1, one task each): results.csv is the same
    with 1 and 2 workers apart from wall times; --report redraws the table and figures."""
    argv = ["sweep", "--cups", "2", "--source", "ground_truth", "--param", "retrieval_model=mcs",
            "--seeds", "0-1"]
    assert main([*argv, "--workers", "1", "--out", str(tmp_path / "one")]) == 0
    out1 = capsys.readouterr().out
    assert main([*argv, "--workers", "2", "--out", str(tmp_path / "two")]) == 0
    capsys.readouterr()
    one, two = _rows(tmp_path / "one"), _rows(tmp_path / "two")
    assert len(one) == 2 and all(r["outcome"] == "ok" for r in one), [r["error"] for r in one]
    assert _rows_equal(one, two)
    assert [r["seed"] for r in one] == ["0", "1"] and any(r["complete"] == "True" for r in one)
    assert all(int(r["acts"]) >= 1 and r["structure"] for r in one)
    assert out1.splitlines()[0].split()[:4] == ["retrieval_model", "n", "err", "complete"]
    (tmp_path / "one" / R.POINTS_FILE).unlink()
    assert main(["sweep", "--report", str(tmp_path / "one")]) == 0
    assert capsys.readouterr().out.splitlines()[:3] == out1.splitlines()[:3]
    assert (tmp_path / "one" / R.POINTS_FILE).exists()


def test_learning_again_from_a_shared_demonstration_is_learning_live(tmp_path):
    """What tasks.real_episode does for a child variant with other model settings: learn from the
    frames recorded while another variant watched. It must learn what it would have learned
    watching the demonstration live (2-cup ground truth, seed 3, model.assemblies.tau 0.99 / 0.9)."""
    import numpy as np

    from seriate.config import load_config
    from seriate.episode import Timings, demonstrate, sections
    from seriate.imitation.learning import learn_from_stream

    base = {"world.n_cups": 2, "camera.source": "ground_truth"}
    a = load_config(None, {**base, "model.assemblies.tau": 0.99})
    b = load_config(None, {**base, "model.assemblies.tau": 0.9})
    frames = str(tmp_path / "frames.npz")
    demonstrate(a, 3, Timings(), record_stream=frames)
    again = learn_from_stream(frames, b.model, sections(b)[0])
    live = demonstrate(b, 3, Timings()).learned
    assert again.frames == live.frames > 100
    assert again.structure.summary() == live.structure.summary()
    assert [g.describe() for g in again.goals] == [g.describe() for g in live.goals]
    assert np.array_equal(np.asarray(again.structure.weights), np.asarray(live.structure.weights))


def test_report_figures_along_axes(tmp_path, capsys):
    """Strategy and criterion shares along each varied axis, completion over two; --report
    redraws them from results.csv alone (episodes run in this process, no cluster)."""
    from seriate.sweep.runner import collect
    from seriate.sweep.spec import _task_data
    from seriate.sweep.tasks import run_group

    plan = _plan([("retrieval_model", ["forward", "mcs"]), ("cups", [3, 4]), ("rescramble", [False])],
                 seeds="0-2", settings={})
    rdir = tmp_path / RESULTS_DIR
    have = {}
    for g in groups(plan.episodes):
        for e, d in zip(g, run_group([_task_data(e) for e in g], str(rdir), "test", nest_episode)):
            have[e.key] = d
    collect(plan, tmp_path, have)
    assert main(["sweep", "--report", str(tmp_path)]) == 0
    out = capsys.readouterr().out.splitlines()
    assert out[0].split()[:4] == ["retrieval_model", "cups", "rescramble", "n"] and len(out) == 1 + 4 + 2  # header, points, note, folder
    assert out[1].split()[:5] == ["forward", "3", "False", "3", "0"]
    figs = sorted(p.name for p in tmp_path.glob("*.png"))
    assert figs == ["completion_retrieval_model_cups.png", "criteria_cups.png", "criteria_retrieval_model.png",
                    "strategies_cups.png", "strategies_retrieval_model.png"]
    points = list(csv.DictReader(open(tmp_path / R.POINTS_FILE)))
    mcs4 = [p for p in points if p["retrieval_model"] == "mcs" and p["cups"] == "4"][0]
    assert (mcs4["complete"], mcs4["episodes"], mcs4["acts"]) == ("1.0000", "3", "3.000")
    assert float(mcs4["complete_lo"]) < 1.0 == float(mcs4["complete_hi"])


def test_lift_against_chance_in_results_points_and_table():
    """results.csv carries each criterion's chance; points.csv and the table its lift with a
    bootstrap interval: fits over the count expected if choices were drawn among the possible ones."""
    def data(seed, prox, chance_prox, outcome="ok"):
        row = {"acts": 2, "complete": True, "pairing": 2, "pot": 0, "subassembly": 0,
               "proximity": prox, "contiguity": 1, "size": 0,
               "chance_proximity": chance_prox, "chance_contiguity": 1.0, "chance_size": 0.5}
        return {"row": row, "point": [("model.x", 1)], "outcome": outcome, "seed": seed, "key": f"k{seed}"}

    rows = [R.episode_row(["model.x"], data(s, p, c)) for s, p, c in ((0, 2, 0.5), (1, 1, 0.5), (2, 2, 1.0))]
    assert rows[0]["chance_proximity"] == 0.5 and rows[2]["chance_size"] == 0.5
    assert "chance_proximity" in R.EPISODE_COLUMNS
    (p,) = R.point_rows(["model.x"], rows)
    assert float(p["lift_proximity"]) == pytest.approx(5 / 2.0)  # 5 fitting, 2.0 expected
    assert float(p["lift_contiguity"]) == pytest.approx(1.0)
    assert float(p["lift_size"]) == pytest.approx(0.0)
    lo, hi = float(p["lift_proximity_lo"]), float(p["lift_proximity_hi"])
    assert lo <= 2.5 <= hi and lo < hi
    assert {"lift_proximity", "lift_size_hi"} <= set(R.point_columns(["model.x"]))
    assert "lift proximity [95% CI]" in R.table(["model.x"], [p]) and "2.500 [" in R.table(["model.x"], [p])
    # an episode without chance columns (a result of an older version) is left out of the lift
    old = R.episode_row(["model.x"], {**data(3, 2, 0.5), "row": {"acts": 2, "proximity": 2}})
    (p2,) = R.point_rows(["model.x"], rows + [old])
    assert p2["lift_proximity"] == p["lift_proximity"]
