"""``seriate run --robot robota``: motor targets -> workspace map -> IK -> the emulated arm over a pty."""

import json

import numpy as np
import pytest

from seriate.cli import main
from seriate.robota_driver.calibration import load_calibration
from seriate.robota_driver.config import PlayConfig
from seriate.paths import calibration_dir
from seriate.robota_driver.workspace import WorkspaceMap, waypoints
from seriate.world.config import WorldConfig
from seriate.world.layout import cups_area

MOVES = [
    {"action": "carry", "target": "cup1", "target_xyz": [-0.30, -0.20, 0.72], "recipient": "cup3",
     "recipient_xyz": [-0.21, 0.12, 0.72], "hand": "right"},
    {"action": "carry", "target": "cup3", "target_xyz": [-0.21, 0.12, 0.72], "recipient": "cup4",
     "recipient_xyz": [-0.28, 0.25, 0.74], "hand": "right"},
]


@pytest.fixture
def run_folder(tmp_path):
    folder = tmp_path / "runs" / "demo-0001"
    folder.mkdir(parents=True)
    (folder / "motor_targets.json").write_text(json.dumps(MOVES))
    (tmp_path / "fast.toml").write_text("[robota.play]\nreturn_time = 0.3\n")
    return folder


def test_workspace_map_sends_the_table_area_onto_the_arm_box():
    world, play = WorldConfig(), PlayConfig()
    wmap = WorkspaceMap.from_config(world, play)
    x0, x1, y0, y1 = cups_area(world)
    lo = wmap([x0, y0, world.table_height])
    hi = wmap([x1, y1, world.table_height + play.world_z_span])
    np.testing.assert_allclose(lo, [play.arm_x_min, play.arm_y_min, play.arm_z_min])
    np.testing.assert_allclose(hi, [play.arm_x_max, play.arm_y_max, play.arm_z_max])
    np.testing.assert_allclose(wmap([(x0 + x1) / 2, 0.0, world.table_height]), [0.11, -0.05, -0.11])
    np.testing.assert_allclose(wmap([10.0, -10.0, 5.0]), [play.arm_x_max, play.arm_y_min, play.arm_z_max])
    wps = waypoints(MOVES[:1], wmap, play)
    assert [w.label for w in wps] == ["over cup1", "at cup1", "over cup1", "over cup3", "at cup3", "over cup3"]
    assert wps[0].arm[2] > wps[1].arm[2]  # hovering is above touching


def test_run_plays_motor_targets_on_the_emulator(run_folder, capsys):
    rc = main(["run", "--robot", "robota", "--port", "emulator", "--from", str(run_folder),
               "--config", str(run_folder.parent.parent / "fast.toml")])
    out = capsys.readouterr()
    assert rc == 0, out.err
    summary = json.loads((run_folder / "robota_run.json").read_text())
    assert summary["waypoints"] == 12 and summary["reached"] == 12 and summary["missed"] == []
    log = np.load(run_folder / "robota_log.npz")
    cal = load_calibration(calibration_dir() / "robota_emulator.json")
    q_meas, q_cmd, wp = log["q_meas"], log["q_cmd"], log["waypoint"]
    assert np.all(q_meas >= cal.q_min - 1e-9) and np.all(q_meas <= cal.q_max + 1e-9)
    for k in range(12):  # at the end of each waypoint the IK hand is on its target
        last = np.flatnonzero(wp == k)[-1]
        assert np.linalg.norm(log["hand_ik"][last] - log["target"][last]) < PlayConfig().position_tolerance
        assert np.max(np.abs(q_meas[last] - q_cmd[last])) < PlayConfig().tracking_tolerance
    period = np.median(np.diff(log["t"]))
    assert 0.5 / 100 < period < 1.5 / 100  # streamed at 100 Hz
    csv_lines = (run_folder / "robota_log.csv").read_text().splitlines()
    assert csv_lines[0].startswith("t_s,waypoint,torque_mask,cmd_shoulder_flexion_rad")
    assert len(csv_lines) == len(log["t"]) + 1


def test_run_without_a_run_folder_says_what_to_do(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    assert main(["run", "--robot", "robota", "--port", "emulator"]) == 2
    err = capsys.readouterr().err
    assert "no run folder with motor_targets.json" in err and "seriate demo" in err


def test_run_picks_the_latest_run_folder(run_folder, monkeypatch):
    from seriate.commands.run import find_run_folder

    monkeypatch.chdir(run_folder.parent.parent)
    assert find_run_folder(None).resolve() == run_folder.resolve()


def test_run_refuses_bad_inputs(run_folder, tmp_path, capsys):
    bad = tmp_path / "bad"
    bad.mkdir()
    (bad / "motor_targets.json").write_text(json.dumps([{"action": "carry", "target_xyz": [0, 0], "recipient_xyz": [0, 0, 0]}]))
    assert main(["run", "--port", "emulator", "--from", str(bad)]) == 2
    assert "target_xyz as three finite numbers" in capsys.readouterr().err
    assert main(["run", "--port", "/dev/nonexistent-robota", "--from", str(run_folder)]) == 2
    assert "cannot open serial port" in capsys.readouterr().err
    other = tmp_path / "other.json"
    data = json.loads((calibration_dir() / "robota_emulator.json").read_text())
    data["device_id"] = 1
    other.write_text(json.dumps(data))
    assert main(["run", "--port", "emulator", "--from", str(run_folder), "--calibration", str(other)]) == 2
    assert "is for device id 0x00000001" in capsys.readouterr().err


def test_run_fresh_records_an_episode_then_plays_it(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "two.toml").write_text("[world]\nn_cups = 2\n[robota.play]\nreturn_time = 0.2\n")
    rc = main(["run", "--port", "emulator", "--fresh", "--config", "two.toml"])
    out = capsys.readouterr()
    assert rc == 0, out.err
    (folder,) = [p.parent for p in (tmp_path / "runs").glob("*/motor_targets.json")]
    assert "run folder:" in out.out and "playing 1 moves (6 waypoints)" in out.out
    summary = json.loads((folder / "robota_run.json").read_text())
    assert summary["moves"] == 1 and summary["reached"] == 6
    assert main(["run", "--port", "emulator", "--fresh", "--from", str(folder)]) == 2
    assert "cannot be combined with --from" in capsys.readouterr().err


def test_run_refuses_a_latched_fault_unless_told_to_clear_it(run_folder, capsys, monkeypatch):
    from seriate.robota_driver import emulator as E

    class Tripped(E.RobotaEmulator):  # the arm's last session ended with its watchdog tripping
        def __init__(self, *a, **k):
            super().__init__(*a, **k)
            self._faults = E.P.Fault.WATCHDOG

    monkeypatch.setattr(E, "RobotaEmulator", Tripped)
    fast = str(run_folder.parent.parent / "fast.toml")
    assert main(["run", "--port", "emulator", "--from", str(run_folder), "--moves", "1", "--config", fast]) == 2
    assert "latched fault (WATCHDOG)" in capsys.readouterr().err
    assert main(["run", "--port", "emulator", "--from", str(run_folder), "--moves", "1", "--config", fast,
                 "--clear-fault"]) == 0
    assert "cleared the latched fault (WATCHDOG)" in capsys.readouterr().out
