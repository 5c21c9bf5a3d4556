"""SIGTERM, SIGHUP and Ctrl-C during ``seriate run`` (and the calibration tool's verification
moves): TORQUE 0 is sent, exit code 128 + signal.

A real ``seriate run`` process drives an emulator served by another process
(``seriate robota-emulator``) over a pseudo-terminal; after the signal the test connects to the
same emulator and reads what the arm was left in. Killed without TORQUE 0, the arm would stay
powered until its watchdog tripped, which latches the WATCHDOG fault and counts a trip.
"""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from seriate.paths import calibration_dir
from seriate.robota_driver.driver import RobotaDriver
from seriate.robota_driver.emulator import ROBOTA_SERVOS

MOVES = [
    {"action": "carry", "target": "cup1", "target_xyz": [-0.30, -0.20, 0.72], "recipient": "cup3",
     "recipient_xyz": [-0.21, 0.12, 0.72], "hand": "right"},
] * 4


@pytest.fixture
def emulator(tmp_path):
    link = tmp_path / "robota"
    proc = subprocess.Popen([sys.executable, "-m", "seriate", "robota-emulator", "--link", str(link)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    assert proc.stdout.readline().strip().startswith("/dev/pts/")
    yield link
    proc.terminate()
    proc.communicate(timeout=10)


@pytest.mark.parametrize("signum", [signal.SIGTERM, signal.SIGHUP, signal.SIGINT])
def test_stop_signal_during_run_sends_torque_off(emulator, tmp_path, signum):
    folder = tmp_path / "runs" / "demo-0001"
    folder.mkdir(parents=True)
    (folder / "motor_targets.json").write_text(json.dumps(MOVES))
    run = subprocess.Popen(
        [sys.executable, "-m", "seriate", "run", "--port", str(emulator), "--from", str(folder),
         "--calibration", str(calibration_dir() / "robota_emulator.json")],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env={**os.environ, "PYTHONUNBUFFERED": "1"})
    try:
        lines = []
        while not any(line.startswith("torque on: streaming") for line in lines):
            line = run.stdout.readline()
            assert line, (lines, run.stderr.read())
            lines.append(line)
        time.sleep(0.5)  # torque on, the arm moving
        assert run.poll() is None
        run.send_signal(signum)
        out, err = run.communicate(timeout=20)
    finally:
        if run.poll() is None:
            run.kill()
    assert run.returncode == 128 + signum, err
    name = signal.Signals(signum).name
    assert err.strip() == f"seriate run: stopped by {name}; torque is off (the arm acknowledged TORQUE 0)"
    time.sleep(0.7)  # longer than the watchdog period the driver set (0.5 s): a powered arm would trip it
    with RobotaDriver(str(emulator)) as arm:
        s = arm.read_state()
    assert s.torque_mask == 0
    assert s.faults == 0 and s.counters.watchdog_trips == 0  # torque went off by request, not by the watchdog
    assert not (folder / "robota_run.json").exists()  # not a finished run
    assert f"cycles played before {name} are logged in" in out, (out, err)
    log = np.load(folder / "robota_log.npz")  # what was played is kept
    assert len(log["t"]) > 10 and log["torque"][-1] == 0x1F and (folder / "robota_log.csv").is_file()


def test_sigterm_during_calibration_verification_sends_torque_off(emulator):
    """tools/calibrate_robota.py moves the arm under torque to verify: SIGTERM there switches it off too."""
    tool = Path(__file__).resolve().parent.parent / "tools" / "calibrate_robota.py"
    proc = subprocess.Popen(
        [sys.executable, str(tool), "--port", str(emulator), "--verify-only",
         str(calibration_dir() / "robota_emulator.json"), "--settle", "3"],
        stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        env={**os.environ, "PYTHONUNBUFFERED": "1"})
    try:
        assert proc.stdout.readline().startswith("connected:")
        proc.stdin.write("y\n")  # the area is clear: torque on, moving to the first pose
        proc.stdin.flush()
        time.sleep(1.5)  # torque on, the arm on its way to or at its first pose (3 s each)
        assert proc.poll() is None
        proc.send_signal(signal.SIGTERM)
        out, err = proc.communicate(timeout=20)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 143, err
    assert "stopped by SIGTERM; torque is off (the arm acknowledged TORQUE 0)" in err
    time.sleep(0.7)  # longer than the watchdog period: an arm left powered would trip it
    with RobotaDriver(str(emulator)) as arm:
        s = arm.read_state()
    assert s.torque_mask == 0 and s.faults == 0 and s.counters.watchdog_trips == 0
    assert s.raw.astype(int).tolist() != [spec.start for spec in ROBOTA_SERVOS]  # it had moved under torque
