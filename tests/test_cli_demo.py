"""`seriate demo`: the run folder, determinism, and one-line errors with exit code 2."""

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from seriate.paths import urdf_dir

FILES = ("summary.json", "demo_log.npz", "events.json", "motor_targets.json")
CHILD_FILES = ("demo_motor_targets.json", "episode.json", "fig3_attention.png", "fig4_structure.png",
               "fig5_timeline.png")


def seriate(*args, env=None, cwd=None):
    e = dict(os.environ)
    e.pop("DISPLAY", None)
    e.update(env or {})
    return subprocess.run([sys.executable, "-m", "seriate", *args], capture_output=True, text=True,
                          env=e, cwd=cwd, timeout=300)


def test_demo_is_the_whole_episode(tmp_path):
    """Caretaker, child watching (ground truth here: the camera is test_episode's), child imitating;
    the run folder holds the demonstration's files, the child's, the figures; `seriate run` plays it."""
    from seriate.cli import main

    out = tmp_path / "a"
    r = seriate("demo", "--cups", "3", "--source", "ground_truth", "--out", str(out))
    assert r.returncode == 0, r.stderr
    assert "demonstration: matches" in r.stdout and "run folder:" in r.stdout
    assert ("the child imitates (mcs, cups handed back as the demonstration began): shape the hand, grasp cup0, "
            "carry cup0 to cup1; shape the hand, grasp cup1, carry cup1 to cup2") in r.stdout, r.stdout
    assert "child's structure: cup2[cup1[cup0]] (complete seriation" in r.stdout
    for f in FILES + CHILD_FILES:
        assert (out / f).is_file(), f
    s = json.loads((out / "summary.json").read_text())
    assert s["outcome"]["matches"] is True and s["config"]["retrieval"]["model"] == "mcs"
    assert set(s["final_state"]["cups"]) == {"cup0", "cup1", "cup2"}
    assert s["final_state"]["forest"] == s["outcome"]["structure"]
    child = s["child"]
    assert child["goals"] == ["cup0 into cup1", "cup0+cup1 into cup2"]
    assert child["complete"] and child["same_structure_as_demonstration"] and child["structure"] == "cup2[cup1[cup0]]"
    assert [a["method"] for a in child["acts"]] == ["pairing", "subassembly"]
    assert child["final_state"]["forest"][0]["cup"] == "cup2" and child["frames_watched"] > 100
    assert set(s["files"]) == {p.name for p in out.iterdir()}
    child_moves = json.loads((out / "motor_targets.json").read_text())
    demo_moves = json.loads((out / "demo_motor_targets.json").read_text())
    assert [(m["target"], m["recipient"]) for m in child_moves] == [("cup0", "cup1"), ("cup1", "cup2")]
    assert [(m["target"], m["recipient"]) for m in demo_moves] == [("cup0", "cup1"), ("cup1", "cup2")]
    assert child_moves != demo_moves  # the child's cups stood where it was handed them
    assert main(["run", "--robot", "robota", "--port", "emulator", "--from", str(out)]) == 0
    assert json.loads((out / "robota_run.json").read_text())["reached"] == 12


def test_same_seed_gives_bit_identical_logs(tmp_path):
    for d in ("a", "b"):
        r = seriate("demo", "--cups", "3", "--strategy", "pairing", "--seed", "4", "--source", "ground_truth",
                    "--model", "callback", "--rescramble", "--out", str(tmp_path / d))
        assert r.returncode == 0, r.stderr
        assert "demonstration: matches" in r.stdout and "(callback, cups handed back in a new scrambled array)" in r.stdout
    s = json.loads((tmp_path / "a" / "summary.json").read_text())
    assert s["outcome"]["strategy"] == "pairing" and s["child"]["rescramble"] and s["child"]["model"] == "callback"
    for f in FILES + ("demo_motor_targets.json",):
        assert (tmp_path / "a" / f).read_bytes() == (tmp_path / "b" / f).read_bytes(), f


def test_caretaker_alone_default_run_folder_and_gui_without_display(tmp_path):
    r = seriate("demo", "--cups", "2", "--gui", "--no-imitation", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert "no display" in r.stdout and "child" not in r.stdout
    (folder,) = (tmp_path / "runs").iterdir()
    s = json.loads((folder / "summary.json").read_text())
    assert s["child"] is None and s["outcome"]["matches"]
    assert sorted(p.name for p in folder.iterdir()) == sorted(FILES + ("demo_motor_targets.json",))
    assert (folder / "motor_targets.json").read_bytes() == (folder / "demo_motor_targets.json").read_bytes()


def test_a_failing_imitation_loses_nothing_of_the_demonstration(tmp_path, monkeypatch, capsys):
    import seriate.episode
    from seriate.cli import main
    from seriate.errors import SeriateError

    def fails(*a, **k):
        raise SeriateError("the child's arm cannot reach its cups")
    monkeypatch.setattr(seriate.episode, "run_episode", fails)
    out = tmp_path / "a"
    assert main(["demo", "--cups", "2", "--source", "ground_truth", "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "cannot reach its cups" in err[0]
    for f in FILES + ("demo_motor_targets.json",):
        assert (out / f).is_file(), f
    s = json.loads((out / "summary.json").read_text())
    assert s["outcome"]["matches"] and s["child"] is None


def _broken_copy(tmp_path, what):
    d = tmp_path / "urdf"
    shutil.copytree(urdf_dir(), d)
    f = d / "humanoid_child.urdf"
    if what == "missing":
        f.unlink()
    else:
        f.write_text(f.read_text()[: len(f.read_text()) // 2])
    return str(d)


@pytest.mark.parametrize(
    "args,env,needle",
    [
        (("--cups", "0"), None, "n_cups"),
        (("--cups", "20"), None, "n_cups"),
        (("--strategy", "juggle"), None, "strategy"),
        (("--model", "sideways"), None, "retrieval.model"),
        (("--layout", "circle"), None, "layout"),
        (("--cups", "8", "--config", "LAYOUT"), None, "do not fit"),
        ((), "missing", "does not exist"),
        ((), "malformed", "malformed"),
        (("--config", "NOFILE"), None, "does not exist"),
    ],
)
def test_bad_input_one_line_exit_2(tmp_path, args, env, needle):
    toml = tmp_path / "small.toml"
    toml.write_text("[world]\nlayout_width = 0.2\nlayout_depth = 0.1\n")
    args = tuple(str(toml) if a == "LAYOUT" else str(tmp_path / "none.toml") if a == "NOFILE" else a for a in args)
    e = {"SERIATE_URDF_DIR": _broken_copy(tmp_path, env)} if env else None
    r = seriate("demo", *args, "--out", str(tmp_path / "out"), env=e)
    assert r.returncode == 2, (r.stdout, r.stderr)
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1, r.stderr
    assert needle in lines[0]
    assert "Traceback" not in r.stderr
