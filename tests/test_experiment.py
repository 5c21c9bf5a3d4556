"""`seriate experiment` infrastructure: a one-axis sweep, episodes.csv, resume, tables, bad input.

The episode function here is a small real one: it builds a world-state sequence from a seeded
random order of nesting moves and classifies it with seriate.analysis (no physics).
"""

import csv
import io
import random

import pytest

import sys

import cloudpickle

from seriate.analysis import classify_acts, summarise, with_criteria
from seriate.commands import experiment as ex
from seriate.errors import ConfigError, DataFileError
from seriate.world.state import WorldState

cloudpickle.register_pickle_by_value(sys.modules[__name__])  # the sweep's workers run sweep_small


def _state(n, parent):
    cups = {f"cup{k}": {"index": k, "position": [0.2, -0.2 + 0.1 * k, 0.72], "orientation": [0, 0, 0, 1],
                        "tilt": 0.0, "parent": parent.get(f"cup{k}"),
                        "relation": "inside" if f"cup{k}" in parent else None, "hidden": False}
            for k in range(n)}
    return WorldState.from_dict({"t": 0.0, "cups": cups, "hidden": [], "held": {}})


def small_episode(model: str, seed: int, n: int = 4, calls: list | None = None) -> dict:
    """Nest cups k -> k+1 in an order drawn from the seed; forward stops after one move."""
    if calls is not None:
        calls.append((model, seed))
    rng = random.Random(seed)
    steps = list(range(n - 1))
    rng.shuffle(steps)
    if model == "forward":
        steps = steps[:1]
    parent, states = {}, [_state(n, {})]
    for k in steps:
        parent[f"cup{k}"] = f"cup{k + 1}"
        states.append(_state(n, dict(parent)))
    acts = [with_criteria(a, b, "left", (0.3, 0.0), -1.0) for a, b in zip(classify_acts(states), states)]
    c = summarise(acts)
    complete = states[-1].chain_in_order([f"cup{k}" for k in range(n)])
    return {"model": model, "seed": seed, "n_cups": n, "rescramble": False, "complete": complete,
            **c.as_row(with_chance=True), "actions": "; ".join(a.target + "->" + a.recipient for a in acts),
            "structure": "", "simulated_time": 1.0, "wall_time": 0.0, "error": ""}


def sweep_small(cfg, model, seed, rescramble, cache):
    """``small_episode`` as the sweep's workers call an episode function."""
    marks = __import__("os").environ.get("SERIATE_TEST_EXPERIMENT_DIR")
    if marks and seed >= 10:
        __import__("time").sleep(0.4)
    return small_episode(model, seed, n=cfg.world.n_cups)


def _plan(models, seeds):
    return ex.experiment_plan(models, seeds, 4, "ground_truth", False, code="test")


def test_rows_written_and_resumed(tmp_path):
    """The experiment is a one-axis sweep: episodes.csv in seed order, resume, new seeds only."""
    folder = tmp_path / "run"
    err = io.StringIO()
    rows = ex.run_experiment(_plan(("forward", "mcs"), [0, 1, 2]), folder, 1, sweep_small, stream=err)
    assert len(rows) == 6 and "6/6" in err.getvalue() and "\r" not in err.getvalue()
    with (folder / ex.CSV_FILE).open() as fh:
        on_disk = list(csv.DictReader(fh))
    # a seed's models run together (they share its demonstration)
    assert [(r["model"], r["seed"]) for r in on_disk] == [(m, str(s)) for s in (0, 1, 2) for m in ("forward", "mcs")]
    assert on_disk == [{k: str(v) for k, v in small_episode(r["model"], int(r["seed"])).items()
                        if k != "wall_time"} | {"wall_time": r["wall_time"]} for r in on_disk]
    # resume: only the missing pairs of the new seed run
    err = io.StringIO()
    rows = ex.run_experiment(_plan(("forward", "mcs"), [0, 1, 2, 3]), folder, 1, sweep_small, stream=err)
    assert "resuming: 6 of 8 episodes already done" in err.getvalue() and "2/2" in err.getvalue()
    assert len(rows) == 8 and (folder / "results.csv").exists() and (folder / "points.csv").exists()


def test_interrupted_experiment_keeps_finished_episodes(tmp_path, monkeypatch, capsys):
    """Ctrl-C: exit 130, episodes.csv holds every finished episode; a legacy line cut short by a
    kill mid-write is dropped on reading."""
    import os
    import signal
    import threading
    import time

    from seriate.cli import main

    monkeypatch.setenv("SERIATE_TEST_EXPERIMENT_DIR", str(tmp_path))
    monkeypatch.setattr(ex, "EPISODE_FN", sweep_small)
    folder = tmp_path / "run"

    def interrupt():
        t0 = time.time()
        while time.time() - t0 < 120 and len(list((folder / "episodes").glob("*.json"))) < 2:
            time.sleep(0.05)
        os.kill(os.getpid(), signal.SIGINT)

    threading.Thread(target=interrupt, daemon=True).start()
    argv = ["experiment", "--models", "callback", "--seed-base", "10", "-K", "8", "--cups", "3",
            "--source", "ground_truth", "--workers", "1", "--out", str(folder)]
    assert main(argv) == 130
    kept = ex.read_rows(folder / ex.CSV_FILE)
    assert 2 <= len(kept) < 8 and all(r["model"] == "callback" for r in kept)
    capsys.readouterr()
    path = tmp_path / "legacy.csv"
    ex._rewrite(path, kept)
    with path.open("a") as fh:
        fh.write("callback,7,4,False,Tr")
    assert [r["seed"] for r in ex.read_rows(path)] == [r["seed"] for r in kept]
    assert path.read_text().endswith("\n")


def test_tables_give_frequencies():
    rows = [{k: str(v) for k, v in small_episode(m, s).items()} for m in ex.MODELS for s in range(10)]
    text = ex.tables(rows, ex.MODELS)
    assert "model forward: 10 episodes, 10 combining acts" in text
    blocks = text.split("model ")
    mcs = [b for b in blocks if b.startswith("mcs")][0]
    # 3 moves per mcs episode; complete whatever the order
    assert "30 combining acts" in mcs
    assert [line for line in mcs.splitlines() if "complete seriation" in line][0].split()[-1] == "1.00"
    fwd = [b for b in blocks if b.startswith("forward")][0]
    assert [line for line in fwd.splitlines() if "method pairing" in line][0].split()[-1] == "1.00"
    assert [line for line in fwd.splitlines() if "complete seriation" in line][0].split()[-1] == "0.00"
    # each criterion beside its chance in the same world states, and the lift with its interval:
    # every mcs act nests cup k into cup k+1 (the next size up), which few possible choices do
    size = [line for line in mcs.splitlines() if "criterion size" in line][0].split()
    fits, share, chance, value = int(size[2]), float(size[3]), float(size[4]), float(size[5])
    assert fits == 30 and share == 1.0 and 0.0 < chance < 1.0 and value == pytest.approx(1.0 / chance, rel=0.02)
    lo, hi = float(size[6].strip("[,")), float(size[7].strip("]"))
    assert lo <= value <= hi
    assert "lift [95 % CI]" in mcs and set(f"chance_{c}" for c in ("proximity", "contiguity", "size")) <= set(ex.COLUMNS)


def test_bad_input():
    with pytest.raises(ConfigError, match="unknown retrieval model"):
        ex.parse_models("forward,backward")
    with pytest.raises(ConfigError, match="at least 1"):
        ex.check_k(0)
    assert ex.parse_models("mcs, callback") == ("mcs", "callback")


def test_foreign_csv_refused(tmp_path):
    path = tmp_path / ex.CSV_FILE
    path.write_text("a,b\n1,2\n")
    with pytest.raises(DataFileError, match="not an episodes file"):
        ex.read_rows(path)


def test_cli_bad_input_exit_code(capsys):
    from seriate.cli import main

    assert main(["experiment", "-K", "0", "--models", "mcs"]) == 2
    assert "at least 1" in capsys.readouterr().err
    assert main(["experiment", "--models", "nope"]) == 2
    assert "unknown retrieval model" in capsys.readouterr().err
    assert main(["experiment", "--seed-base", "-3"]) == 2
    assert "seeds must lie" in capsys.readouterr().err
    assert main(["experiment", "--stream", "/nonexistent/watched.npz", "-K", "1"]) == 2
    assert "does not exist" in capsys.readouterr().err


def test_progress_is_line_by_line_in_a_log():
    """Not a terminal: no carriage return, a line every few percent (issue 11)."""
    err = io.StringIO()
    bar = ex.Progress(60, err)
    for k in range(60):
        bar.show(f"item {k}")
        bar.step(f"item {k}", error=int(k == 30))
    bar.finish()
    text = err.getvalue()
    assert "\r" not in text
    lines = text.splitlines()
    assert 10 <= len(lines) <= 21 and lines[-1].startswith("100.0% 60/60") and "errors 1" in lines[-1]

    class Tty(io.StringIO):
        def isatty(self):
            return True

    tty = Tty()
    bar = ex.Progress(3, tty)
    for k in range(3):
        bar.step(f"item {k}")
    bar.finish()
    assert tty.getvalue().count("\r") == 3 and "3/3" in tty.getvalue()


def _settings(**changes):
    from seriate.config import load_config

    over = {"world.n_cups": changes.pop("cups", 3), "camera.source": "ground_truth"}
    over.update(changes.pop("config", {}))
    return ex.episode_settings(load_config(None, over), changes.pop("rescramble", False), None)


def test_resume_must_match_every_setting(tmp_path):
    """A resumed folder refuses a run whose settings differ, naming the setting (issue 11)."""
    ex.check_resume(tmp_path, _settings(), [])
    assert (tmp_path / ex.SETTINGS_FILE).exists()
    ex.check_resume(tmp_path, _settings(), [])  # the same settings: resumes
    with pytest.raises(ConfigError, match=r"was run with cups = 3, this run has 4"):
        ex.check_resume(tmp_path, _settings(cups=4), [])
    with pytest.raises(ConfigError, match=r"rescramble = False, this run has True"):
        ex.check_resume(tmp_path, _settings(rescramble=True), [])
    with pytest.raises(ConfigError, match=r"configuration model.assemblies.tau = 0.99, this run has 0.95"):
        ex.check_resume(tmp_path, _settings(config={"model.assemblies.tau": 0.95}), [])
    old = __import__("json").loads((tmp_path / ex.SETTINGS_FILE).read_text())
    old["code version"] = "0123456789abcdef"
    (tmp_path / ex.SETTINGS_FILE).write_text(__import__("json").dumps(old))
    with pytest.raises(ConfigError, match=r"code version = '0123456789abcdef'"):
        ex.check_resume(tmp_path, _settings(), [])
    # a folder of an earlier version (no settings file): its rows say the cups
    legacy = tmp_path / "legacy"
    rows = [{k: str(v) for k, v in small_episode("mcs", 0, n=5).items()}]
    with pytest.raises(ConfigError, match="cups = 5, this run has cups = 3"):
        ex.check_resume(legacy, _settings(), rows)
    # ... and with the same cups it has no result files to resume from: refused, not overwritten
    with pytest.raises(DataFileError, match="of an earlier seriate experiment"):
        ex.check_resume(legacy, _settings(cups=5), rows)


def _stream(path, n_cups):
    import numpy as np

    from seriate.vision.frame import FeatureFrame
    from seriate.vision.stream import save_stream

    ids = tuple(f"cup{k}" for k in range(n_cups)) + ("caretaker.right_hand",)
    n = len(ids)
    frame = FeatureFrame(0.0, ids, ("cup",) * n_cups + ("hand",), np.ones(n, bool), np.zeros((n, 6, 3)),
                         np.zeros((n, 3)), np.zeros((n, 3)), np.zeros(n, bool), np.zeros((n, 3)))
    return save_stream(path, [frame])


def test_stream_with_other_cups_refused_up_front(tmp_path, capsys):
    """--stream recorded with 5 cups plus --cups 3: refused before any episode (issue 11)."""
    from seriate.cli import main

    stream = _stream(tmp_path / "five.npz", 5)
    assert ex.stream_cups(str(stream)) == 5
    out = tmp_path / "run"
    assert main(["experiment", "--stream", str(stream), "--cups", "3", "-K", "1", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "recorded with 5 cups, not --cups 3" in err and len(err.strip().splitlines()) == 1
    assert not (out / ex.CSV_FILE).exists()


def test_cli_resume_refuses_other_cups(tmp_path, capsys):
    """The command refuses before running anything when --out holds another setting's episodes."""
    from seriate.cli import main

    out = tmp_path / "run"
    ex.check_resume(out, _settings(cups=3), [])
    assert main(["experiment", "--cups", "4", "--source", "ground_truth", "-K", "1", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "was run with cups = 3, this run has 4" in err
    assert not (out / ex.CSV_FILE).exists()


def test_real_episode_with_figures_and_resume(tmp_path, capsys):
    """One real 2-cup ground-truth episode through the command (a worker process builds its own
    PyBullet client); --figures writes its folder; the same command again runs nothing."""
    from seriate.cli import main

    out = tmp_path / "run"
    argv = ["experiment", "-K", "1", "--models", "mcs", "--cups", "2", "--source", "ground_truth",
            "--figures", "--workers", "1", "--out", str(out)]
    assert main(argv) == 0
    text = capsys.readouterr().out
    rows = ex.read_rows(out / ex.CSV_FILE)
    assert len(rows) == 1 and rows[0]["model"] == "mcs" and rows[0]["n_cups"] == "2" and not rows[0]["error"]
    assert int(rows[0]["acts"]) >= 1 and "model mcs: 1 episodes" in text
    assert (out / "mcs-seed0" / "episode.json").exists() and "figures and animation" in text
    assert main(argv) == 0
    captured = capsys.readouterr()
    assert "resuming: 1 of 1 episodes already done" in captured.err
    assert ex.read_rows(out / ex.CSV_FILE) == rows


# -- issue 6's acceptance runs (live episodes, ~15 min on 2 cores): SERIATE_ACCEPTANCE=1 ----------
@pytest.mark.skipif(not __import__("os").environ.get("SERIATE_ACCEPTANCE"),
                    reason="acceptance-size runs (20 live episodes each): set SERIATE_ACCEPTANCE=1")
@pytest.mark.parametrize("cups, rescramble, least", [(3, False, 18), (5, False, 14), (3, True, 12)])
def test_acceptance_mcs_completes_the_seriation(tmp_path, cups, rescramble, least):
    """Multiple constraint satisfaction after a full seriation demonstration, judged from the
    world state: 20 random layouts, the child nests all cups in the demonstrated order. Seeds from
    SERIATE_SEED_BASE (default 300, held out from tuning: docs/model.md)."""
    import argparse

    base = int(__import__("os").environ.get("SERIATE_SEED_BASE", "300"))
    args = argparse.Namespace(episodes=20, models="mcs", cups=cups, seed_base=base, rescramble=rescramble,
                              source=None, stream=None, figures=False, config=None, out=str(tmp_path))
    assert ex.run(args) == 0
    rows = ex.read_rows(tmp_path / ex.CSV_FILE)
    done = [int(r["seed"]) for r in rows if r["complete"] == "True"]
    assert len(rows) == 20 and len(done) >= least, f"complete on seeds {done}"


def test_a_stage_sets_its_values_and_its_retrieval_model():
    from seriate.cli import main
    from seriate.commands.experiment import experiment_plan
    from seriate.stages import STAGES

    st = STAGES["12m"]
    plan = experiment_plan((st.retrieval_model,), [0, 1], 3, "ground_truth", False, stage="12m")
    assert [e.model for e in plan.episodes] == [st.retrieval_model] * 2
    cfg = plan.episodes[0].config
    for dotted, value in st.overrides.items():
        section, *rest = dotted.split(".")
        obj = getattr(cfg, section)
        for name in rest:
            obj = getattr(obj, name)
        assert obj == value, dotted
    assert main(["experiment", "--stage", "7m", "-K", "1", "--cups", "2"]) == 2  # unknown: one line, nothing runs


def test_figures_with_rerun_records_each_episode(tmp_path, capsys):
    """--figures --rerun: episode.rrd in each episode's folder, each with the seed's watching
    (recorded once, shared by its models) and its own imitation; --rerun alone is refused."""
    rr = pytest.importorskip("rerun")
    from seriate.cli import main

    out = tmp_path / "run"
    assert main(["experiment", "--rerun", "-K", "1", "--cups", "3", "--out", str(out)]) == 2
    assert "add --figures" in capsys.readouterr().err and not out.exists()
    argv = ["experiment", "-K", "1", "--models", "mcs,forward", "--cups", "3", "--source", "ground_truth",
            "--figures", "--rerun", "--workers", "1", "--out", str(out)]
    assert main(argv) == 0
    assert "figures and animation and recording" in capsys.readouterr().out
    for model in ("mcs", "forward"):
        path = out / f"{model}-seed0" / "episode.rrd"
        assert path.exists() and (out / f"{model}-seed0" / "fig4_structure.png").exists()
        entities = {chunk.entity_path for chunk in rr.chunk.RrdReader(path).store().stream()}
        for e in ("/world/cups/cup2", "/world/caretaker_gaze", "/log/caretaker", "/log/child",
                  "/retrieval/commands", "/structure/graph", "/attention/saliency/cup0"):
            assert e in entities, (model, e)
