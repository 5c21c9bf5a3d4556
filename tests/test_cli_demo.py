"""`seriate demo`: the run folder, determinism, and one-line errors with exit code 2."""

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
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
    # the child's cups stood where it was handed them: the demonstration's initial array turned
    # into the child's area (not where the caretaker's stood)
    from seriate.config import Config
    from seriate.configbase import update
    from seriate.imitation.layout import child_layout

    cfg = update(Config(), s["config"])
    demo_xy = np.array([s["initial_state"]["cups"][f"cup{k}"]["position"][:2] for k in range(3)])
    handed = dict(zip(("cup0", "cup1", "cup2"), child_layout(cfg.world, cfg.imitation, demo_xy)))
    at_start = dict(zip(("cup0", "cup1", "cup2"), demo_xy))
    for moves, where in ((child_moves, handed), (demo_moves, at_start)):
        for m in moves:
            for cup, xyz in ((m["target"], m["target_xyz"]), (m["recipient"], m["recipient_xyz"])):
                assert np.linalg.norm(np.array(xyz[:2]) - where[cup]) < 0.005, (cup, xyz, where[cup])
    assert min(np.linalg.norm(handed[c] - at_start[c]) for c in handed) > 0.1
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


DEAD_DISPLAY = ":987"  # an X display with no server behind it (checked below)


@pytest.mark.parametrize("display, why", [(None, "DISPLAY is not set"),
                                          (DEAD_DISPLAY, f"cannot connect to the X server at DISPLAY={DEAD_DISPLAY}")])
def test_caretaker_alone_default_run_folder_and_gui_without_display(tmp_path, display, why):
    """--gui with no display, or with DISPLAY naming no X server (where PyBullet's GUI would end
    the process): the demonstration runs headless, and says so."""
    if display and Path(f"/tmp/.X11-unix/X{display[1:]}").exists():
        pytest.skip(f"an X server listens at {display}")
    env = {"DISPLAY": display} if display else None
    r = seriate("demo", "--cups", "2", "--gui", "--no-imitation", cwd=tmp_path, env=env)
    assert r.returncode == 0, r.stderr
    assert f"seriate demo: no display ({why}); running headless" in r.stdout and "child" not in r.stdout
    (folder,) = (tmp_path / "runs").iterdir()
    s = json.loads((folder / "summary.json").read_text())
    assert s["child"] is None and s["outcome"]["matches"]
    from seriate.speech.narrator import UTTERANCES_FILE  # the caretaker narrates by default

    assert sorted(p.name for p in folder.iterdir()) == sorted(FILES + ("demo_motor_targets.json", UTTERANCES_FILE))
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


def test_scene_gui_without_a_working_display_is_one_error(monkeypatch):
    from seriate.config import load_config
    from seriate.world.display import display_problem
    from seriate.world.scene import SceneError, build_scene

    monkeypatch.setenv("DISPLAY", DEAD_DISPLAY)
    if Path(f"/tmp/.X11-unix/X{DEAD_DISPLAY[1:]}").exists():
        pytest.skip(f"an X server listens at {DEAD_DISPLAY}")
    assert display_problem() == f"cannot connect to the X server at DISPLAY={DEAD_DISPLAY}"
    with pytest.raises(SceneError, match=r"no display \(cannot connect to the X server at DISPLAY=:987\)"):
        build_scene(load_config(overrides={"world.n_cups": 2}).world, gui=True)
    monkeypatch.delenv("DISPLAY")
    assert display_problem() == "DISPLAY is not set"
