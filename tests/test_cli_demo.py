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


def seriate(*args, env=None, cwd=None):
    e = dict(os.environ)
    e.pop("DISPLAY", None)
    e.update(env or {})
    return subprocess.run([sys.executable, "-m", "seriate", *args], capture_output=True, text=True,
                          env=e, cwd=cwd, timeout=300)


def test_demo_writes_the_run_folder(tmp_path):
    r = seriate("demo", "--cups", "3", "--strategy", "pairing", "--seed", "4", "--out", str(tmp_path / "a"))
    assert r.returncode == 0, r.stderr
    assert "run folder:" in r.stdout and "matches" in r.stdout
    for f in FILES:
        assert (tmp_path / "a" / f).is_file()
    s = json.loads((tmp_path / "a" / "summary.json").read_text())
    assert s["config"]["world"]["n_cups"] == 3 and s["config"]["demo"]["strategy"] == "pairing"
    assert s["outcome"]["matches"] is True
    assert set(s["final_state"]["cups"]) == {"cup0", "cup1", "cup2"}
    assert s["final_state"]["forest"] == s["outcome"]["structure"]


def test_same_seed_gives_bit_identical_logs(tmp_path):
    for d in ("a", "b"):
        r = seriate("demo", "--cups", "3", "--strategy", "seriation", "--seed", "5", "--out", str(tmp_path / d))
        assert r.returncode == 0, r.stderr
    for f in FILES:
        assert (tmp_path / "a" / f).read_bytes() == (tmp_path / "b" / f).read_bytes(), f


def test_default_run_folder_and_gui_without_display(tmp_path):
    r = seriate("demo", "--cups", "2", "--gui", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert "no display" in r.stdout
    (folder,) = (tmp_path / "runs").iterdir()
    assert (folder / "summary.json").is_file()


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
