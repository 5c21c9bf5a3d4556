"""Calibration: the file's validation and atomic writing, the procedure, the tool, verification."""

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from seriate.paths import calibration_dir
from seriate.robota_driver import calibrate as C
from seriate.robota_driver.calibration import (
    find_calibration,
    from_dict,
    load_calibration,
    save_calibration,
)
from seriate.robota_driver.config import RobotaConfig
from seriate.robota_driver.driver import RobotaDriver
from seriate.robota_driver.emulator import ROBOTA_SERVOS, RobotaEmulator
from seriate.robota_driver.errors import CalibrationError
from seriate.robota_driver.pty_server import PtyServer
from seriate.robots.robota import ROBOTA_JOINTS

REPO = Path(__file__).resolve().parent.parent
SHIPPED = calibration_dir() / "robota_emulator.json"


@pytest.fixture
def server():
    with PtyServer(RobotaEmulator()) as srv:
        yield srv


def test_shipped_file_is_valid_and_found_by_device_id():
    cal = load_calibration(SHIPPED)
    assert cal.device_id == 0x52B07A01 and [j.name for j in cal.joints] == list(ROBOTA_JOINTS)
    assert find_calibration(0x52B07A01) == SHIPPED
    with pytest.raises(CalibrationError, match="no calibration for device 0x00000007"):
        find_calibration(7)


def test_angles_and_raw_roundtrip():
    cal = load_calibration(SHIPPED)
    q = np.array([0.3, 1.0, -1.2, 2.0, 0.7])
    np.testing.assert_allclose(cal.to_q(cal.to_raw(q)), q)
    assert np.all(cal.q_min < cal.q_max)
    j = cal.joints[1]  # direction -1: the largest reading is the smallest angle
    assert j.q_min == pytest.approx(j.to_q(j.raw_max))


def test_validation_names_the_field():
    good = json.loads(SHIPPED.read_text())
    for change, msg in [
        (lambda d: d.update(format="other"), "'format'"),
        (lambda d: d.update(device_id="x"), "device_id"),
        (lambda d: d.update(joints=[]), "non-empty"),
        (lambda d: d["joints"][0].update(raw_min=5000), "raw_min < raw_max <= 4095"),
        (lambda d: d["joints"][0].update(raw_zero=1.5), "whole number"),
        (lambda d: d["joints"][0].pop("direction"), "missing keys"),
        (lambda d: d["joints"][0].update(extra=1), "unknown keys"),
        (lambda d: d["joints"][1].update(name="shoulder_flexion"), "repeat"),
        (lambda d: d["joints"][3].update(rad_per_count=-0.1), "rad_per_count"),
    ]:
        d = json.loads(json.dumps(good))
        change(d)
        with pytest.raises(CalibrationError, match=msg):
            from_dict(d)
    assert from_dict(good) == load_calibration(SHIPPED)


def test_rad_per_count_limits():
    """rad_per_count lies in [2 pi/65536, 2 pi/1024] (a turn read with 16 to 10 bits), ends included."""
    import math

    good = json.loads(SHIPPED.read_text())
    for value, ok in [(2 * math.pi / 65536, True), (2 * math.pi / 1024, True), (2 * math.pi / 4096, True),
                      (2 * math.pi / 65536 * 0.999, False), (2 * math.pi / 1024 * 1.001, False),
                      (360 / 4096, False),  # degrees per count, not radians
                      (0, False), (-0.0015, False), (float("inf"), False), (True, False), ("0.0015", False)]:
        d = json.loads(json.dumps(good))
        d["joints"][2]["rad_per_count"] = value
        if ok:
            assert from_dict(d).joints[2].rad_per_count == pytest.approx(float(value))
        else:
            with pytest.raises(CalibrationError, match=r"joints\[2\] \(shoulder_rotation\) rad_per_count must be a number of radians in \[9.587e-05, 0.006136\]"):
                from_dict(d)


def test_urdf_joint_order_is_the_kinematic_models(tmp_path):
    from seriate.control.robot_model import RobotModel
    from seriate.robota_driver.calibration import robota_urdf_path, urdf_joint_names

    assert urdf_joint_names() == tuple(RobotModel.from_urdf(robota_urdf_path()).joint_names) == ROBOTA_JOINTS
    # the order is the chain's, root to tip, not the order the <joint> elements appear in the file
    text = robota_urdf_path().read_text()
    start = text.index('<joint name="shoulder_flexion"')
    end = text.index("</joint>", start) + len("</joint>")
    moved = text[:start] + text[end:].replace("</robot>", text[start:end] + "\n</robot>")
    (tmp_path / "moved.urdf").write_text(moved)
    assert urdf_joint_names(tmp_path / "moved.urdf") == ROBOTA_JOINTS


def test_atomic_write_keeps_the_old_file_on_failure(tmp_path, monkeypatch):
    cal = load_calibration(SHIPPED)
    out = tmp_path / "cal.json"
    out.write_text("old contents")

    def broken_replace(a, b):
        raise OSError("disk full")

    monkeypatch.setattr(os, "replace", broken_replace)
    with pytest.raises(OSError):
        save_calibration(cal, out)
    assert out.read_text() == "old contents" and os.listdir(tmp_path) == ["cal.json"]
    monkeypatch.undo()
    save_calibration(cal, out)
    assert load_calibration(out) == cal and os.listdir(tmp_path) == ["cal.json"]


def test_procedure_on_the_emulator_finds_the_truth(server):
    with RobotaDriver(server.path) as arm:
        cal = C.calibrate(arm, C.EmulatorOperator(server.emulator), ROBOTA_JOINTS)
    for j, spec in zip(cal.joints, ROBOTA_SERVOS):
        assert (j.raw_min, j.raw_max) == (spec.hard_min + C.MARGIN, spec.hard_max - C.MARGIN)
        assert (j.raw_zero, j.direction) == (spec.zero, spec.direction)
    assert cal == load_calibration(SHIPPED)  # the shipped file is this procedure's output
    assert server.emulator.torque_mask == 0


def test_verification_reports_the_error_of_a_sloppy_zero_pose(server):
    emu = server.emulator
    with RobotaDriver(server.path, config=RobotaConfig(max_speed=8.0, max_step=1.0)) as arm:
        cal = C.calibrate(arm, C.EmulatorOperator(emu, zero_error=4, seed=5), ROBOTA_JOINTS)
        arm.set_calibration(cal)
        checks = C.verify(arm, C.verification_poses(cal)[:2], settle=0.4, truth=emu.true_angles)
    assert emu.torque_mask == 0
    for c in checks:
        assert np.max(np.abs(c.error)) < 2e-3  # the servos reach what the calibration calls the goal
        truth = np.abs(c.truth_error)
        assert np.max(truth) <= 5 * C.RAD_PER_COUNT and np.max(truth) > 0.5 * C.RAD_PER_COUNT
    text = C.report(checks, ROBOTA_JOINTS)
    assert "true error" in text and "max |error|" in text


class _Lazy(C.EmulatorOperator):
    def sweep(self, joint, name, sample):
        sample()  # does not move the joint


class _Doubtful(C.EmulatorOperator):
    def confirm(self, question):
        return False


def test_procedure_refuses_bad_operation(server):
    with RobotaDriver(server.path) as arm:
        with pytest.raises(CalibrationError, match="moved only 0 counts during its sweep"):
            C.calibrate(arm, _Lazy(server.emulator), ROBOTA_JOINTS)
        with pytest.raises(CalibrationError, match="not confirmed"):
            C.calibrate(arm, _Doubtful(server.emulator), ROBOTA_JOINTS)
        with pytest.raises(CalibrationError, match="4 joint names"):
            C.calibrate(arm, C.EmulatorOperator(server.emulator), ROBOTA_JOINTS[:4])


def _tool(*args):
    return subprocess.run([sys.executable, str(REPO / "tools" / "calibrate_robota.py"), *args],
                          capture_output=True, text=True, timeout=60)


def test_tool_non_interactive_on_the_emulator(tmp_path):
    out = tmp_path / "emu.json"
    r = _tool("--port", "emulator", "--non-interactive", "--out", str(out), "--settle", "0.3")
    assert r.returncode == 0, r.stderr
    assert load_calibration(out) == load_calibration(SHIPPED)
    assert f"wrote {out}" in r.stdout and "true error" in r.stdout
    r = _tool("--port", "emulator", "--verify-only", str(tmp_path / "missing.json"))
    assert r.returncode == 2 and "does not exist" in r.stderr
    r = _tool("--port", "/dev/ttyUSB9", "--non-interactive")
    assert r.returncode == 2 and "only the emulator" in r.stderr


class _Person:
    """Reads the console prompts and moves the emulated arm by hand, then presses Enter."""

    def __init__(self, emu):
        self.emu, self.prompt, self.shown = emu, "", []
        self.hands = C.EmulatorOperator(emu)

    def show(self, text):
        self.shown.append(text)
        self.prompt = text

    def ask(self, question):
        import time

        if question:  # a yes/no question: directions are right
            return "y"
        p = self.prompt
        if p.startswith("Joint "):
            j = int(p.split()[1]) - 1
            spec = self.emu.specs[j]
            for raw in (spec.hard_min - 100, spec.hard_max + 100, spec.start):  # to each stop, held there
                self.emu.move_by_hand(j, raw)
                time.sleep(0.06)
        elif p.startswith("Hold the arm"):
            self.hands.hold_zero_pose(lambda: None)
        elif p.startswith("From the zero pose"):
            j = int(p.split()[6]) - 1
            self.hands.move_positive(j, "", lambda: None)
        time.sleep(0.05)  # the person holds still while the driver samples
        return ""


def test_interactive_procedure_with_a_person_at_the_console(server):
    person = _Person(server.emulator)
    with RobotaDriver(server.path) as arm:
        cal = C.calibrate(arm, C.ConsoleOperator(show=person.show, ask=person.ask), ROBOTA_JOINTS)
    assert cal == load_calibration(SHIPPED)
    assert any("zero pose" in s for s in person.shown) and server.emulator.torque_mask == 0


def test_console_closed_abandons_the_calibration(server):
    def closed(_question):
        raise EOFError

    with RobotaDriver(server.path) as arm:
        with pytest.raises(CalibrationError, match="no answer from the console"):
            C.calibrate(arm, C.ConsoleOperator(show=lambda s: None, ask=closed), ROBOTA_JOINTS)


def _emulator_process(link):
    proc = subprocess.Popen([sys.executable, "-m", "seriate", "robota-emulator", "--link", str(link)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    assert proc.stdout.readline().strip().startswith("/dev/pts/")
    return proc


def test_tool_verify_only_without_a_console_stops_cleanly(tmp_path):
    """stdin not a terminal (/dev/null): one error line, exit 2, the arm never moved."""
    r = subprocess.run([sys.executable, str(REPO / "tools" / "calibrate_robota.py"), "--port", "emulator",
                        "--verify-only", str(SHIPPED)], stdin=subprocess.DEVNULL, capture_output=True, text=True,
                       timeout=60)
    assert r.returncode == 2, r.stderr
    assert r.stderr.splitlines() == [r.stderr.strip()] and "Traceback" not in r.stderr
    assert r.stderr.startswith("calibrate_robota: error: no answer from the console (EOFError) to 'Torque goes on")
    link = tmp_path / "robota"  # the same on an arm that outlives the tool: nothing moved, torque off
    emu = _emulator_process(link)
    try:
        r = subprocess.run([sys.executable, str(REPO / "tools" / "calibrate_robota.py"), "--port", str(link),
                            "--verify-only", str(SHIPPED)], stdin=subprocess.DEVNULL, capture_output=True,
                           text=True, timeout=60)
        assert r.returncode == 2 and "no answer from the console" in r.stderr
        with RobotaDriver(str(link)) as arm:
            s = arm.read_state()
            assert s.torque_mask == 0 and s.faults == 0
            assert s.raw.astype(int).tolist() == [spec.start for spec in ROBOTA_SERVOS]
        r = subprocess.run([sys.executable, str(REPO / "tools" / "calibrate_robota.py"), "--port", str(link),
                            "--verify-only", str(SHIPPED), "--settle", "0.2"], input="y\n", capture_output=True,
                           text=True, timeout=60)  # an answer piped in is an answer
        assert r.returncode == 0, r.stderr
        assert "max |error|" in r.stdout
    finally:
        emu.terminate()
        emu.communicate(timeout=10)
