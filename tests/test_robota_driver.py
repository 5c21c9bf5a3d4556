"""The driver end to end through a real pseudo-terminal, with the emulator on the other side."""

import json
import os
import threading
import time

import numpy as np
import pytest

from seriate.errors import SeriateError
from seriate.robota_driver import protocol as P
from seriate.robota_driver.calibration import load_calibration
from seriate.robota_driver.config import EmulatorConfig, RobotaConfig
from seriate.robota_driver.driver import RobotaDriver
from seriate.robota_driver.emulator import EmulatorPort, RobotaEmulator
from seriate.robota_driver.errors import (
    CalibrationError,
    RobotaDeviceFault,
    RobotaDisconnected,
    RobotaGoalError,
    RobotaTimeout,
)
from seriate.robota_driver.pty_server import PtyServer
from seriate.paths import calibration_dir

CAL_FILE = calibration_dir() / "robota_emulator.json"


@pytest.fixture
def server():
    srv = PtyServer(RobotaEmulator())
    srv.start()
    yield srv
    srv.stop()


@pytest.fixture
def cal():
    return load_calibration(CAL_FILE)


def test_errors_are_seriate_errors():
    for e in (CalibrationError, RobotaDeviceFault, RobotaDisconnected, RobotaGoalError, RobotaTimeout):
        assert issubclass(e, SeriateError)


def test_connect_ping_state_over_pty(server, cal):
    assert server.path.startswith("/dev/pts/")
    with RobotaDriver(server.path, calibration=CAL_FILE) as arm:
        assert arm.info.device_id == cal.device_id and arm.n_joints == 5
        assert server.emulator.limits == cal.raw_limits  # calibrated limits written to the device
        np.testing.assert_allclose(arm.read_state().q, server.emulator.true_angles(), atol=1e-3)
        assert arm.state.torque_mask == 0


def test_commands_reach_goals_in_radians(server, cal):
    goal = np.array([0.6, 0.4, -0.5, 1.2, 0.3])
    with RobotaDriver(server.path, calibration=cal) as arm:
        arm.torque_on()
        t0 = time.monotonic()
        while time.monotonic() - t0 < 1.5:
            s = arm.command(goal)
            time.sleep(0.005)
        np.testing.assert_allclose(s.q, goal, atol=2e-3)
        np.testing.assert_allclose(server.emulator.true_angles(), goal, atol=2e-3)
    assert server.emulator.torque_mask == 0  # off when the block ends


def test_torque_on_without_jump(server, cal):
    emu = server.emulator
    rng = np.random.default_rng(3)
    for j, (lo, hi) in enumerate(cal.raw_limits):
        emu.move_by_hand(j, rng.uniform(lo + 50, hi - 50))
    before = emu.positions()
    with RobotaDriver(server.path, calibration=cal) as arm:
        arm.torque_on()
        for _ in range(30):
            arm.read_state()
            assert np.max(np.abs(emu.positions() - before)) < 0.51  # rounding of the goal only
            time.sleep(0.005)
        assert emu.torque_mask == 0x1F


def test_step_and_speed_are_capped(server, cal):
    cfg = RobotaConfig(max_step=0.1, max_speed=1.0)
    with RobotaDriver(server.path, calibration=cal, config=cfg) as arm:
        s0 = arm.torque_on()
        far = s0.q + 2.0
        goal = arm.safe_goal(far)
        np.testing.assert_allclose(np.abs(goal - s0.q), np.minimum(0.1, cal.q_max - s0.q), atol=1e-9)
        t0, q0 = time.monotonic(), server.emulator.true_angles()
        while time.monotonic() - t0 < 0.3:
            arm.command(far)
        speed = np.abs(server.emulator.true_angles() - q0) / (time.monotonic() - t0)
        assert np.all(speed <= 1.0 * 1.05)


def test_nan_and_inf_goals_refused_and_nothing_sent(server, cal):
    with RobotaDriver(server.path, calibration=cal) as arm:
        arm.torque_on()
        n = server.emulator.requests
        for bad in ([np.nan, 0, 0, 0, 0], [0, 0, np.inf, 0, 0], [0, 0, 0, 0], "abc"):
            with pytest.raises(RobotaGoalError):
                arm.command(bad)
        assert server.emulator.requests == n


def test_out_of_range_clamped_or_refused(server, cal):
    with RobotaDriver(server.path, calibration=cal, config=RobotaConfig(max_step=3.2)) as arm:
        arm.torque_on()
        with pytest.raises(RobotaGoalError, match="outside its calibrated range"):
            arm.command([0, 0, 0, 9.0, 0], strict=True)
        np.testing.assert_allclose(arm.safe_goal([-9, 9, -9, 9, -9])[[1, 3]], cal.q_max[[1, 3]])


def test_retries_dropped_corrupted_and_late_replies(server, cal):
    emu = server.emulator
    with RobotaDriver(server.path, calibration=cal, config=RobotaConfig(retries=4, timeout=0.05)) as arm:
        emu.inject.drop = 2
        arm.read_state()
        emu.inject.corrupt = 3
        arm.read_state()
        emu.inject.delay, emu.inject.delay_count = 0.07, 1  # arrives after the first attempt gave up
        arm.read_state()
        emu.inject.garbage = b"\x17\x00\xff\xfe"
        arm.ping()
        emu.inject.drop = 5
        with pytest.raises(RobotaTimeout, match="no valid reply to GET_STATE"):
            arm.read_state()
        assert arm.read_state().torque_mask == 0


def test_unplug_mid_motion_raises_disconnected_within_100ms(server, cal):
    arm = RobotaDriver(server.path, calibration=cal)
    arm.torque_on()
    unplugged_at = []

    def pull():
        time.sleep(0.2)
        unplugged_at.append(time.monotonic())
        server.emulator.unplug()

    threading.Thread(target=pull).start()
    q = arm.state.q
    with pytest.raises(RobotaDisconnected, match="went away"):
        for k in range(1000):
            arm.command(q + 0.3 * np.sin(k / 20.0))
            time.sleep(0.01)  # 100 Hz
    raised_at = time.monotonic()
    assert raised_at - unplugged_at[0] < 0.1
    arm.close()  # torque off is best effort on a dead port: no second error


def test_host_silent_watchdog_trips_within_two_periods(server, cal):
    emu = server.emulator
    period = 0.2  # [s]
    arm = RobotaDriver(server.path, calibration=cal, config=RobotaConfig(watchdog_period=period))
    arm.torque_on()
    arm._stop_keepalive()  # the host goes silent (as if its process hung)
    last = arm._last_request
    while emu.torque_mask and time.monotonic() - last < 1.0:
        time.sleep(0.001)
    tripped = time.monotonic() - last
    assert emu.torque_mask == 0 and emu.faults == P.Fault.WATCHDOG
    assert period <= tripped <= 2 * period
    with pytest.raises(RobotaDeviceFault, match="fault is latched") as exc:
        arm.command(arm.state.q)
    assert exc.value.status == P.Status.FAULT_IS_LATCHED and arm.fault_latched
    with pytest.raises(RobotaDeviceFault, match="WATCHDOG"):
        arm.torque_on()
    arm.clear_fault()
    arm.torque_on()
    assert emu.torque_mask == 0x1F
    arm.close()
    assert emu.torque_mask == 0


def test_keepalive_feeds_the_watchdog(server, cal):
    with RobotaDriver(server.path, calibration=cal, config=RobotaConfig(watchdog_period=0.3)) as arm:
        arm.torque_on()
        time.sleep(1.0)  # the control loop is idle for three periods; the keepalive thread speaks for it
        s = arm.read_state()
        assert s.torque_mask == 0x1F and s.faults == 0 and s.counters.watchdog_trips == 0


def test_torque_off_on_error_and_ctrl_c(server, cal):
    emu = server.emulator
    for exc in (ValueError("bug in the control loop"), KeyboardInterrupt()):
        with pytest.raises(type(exc)):
            with RobotaDriver(server.path, calibration=cal) as arm:
                arm.torque_on()
                assert emu.torque_mask == 0x1F
                raise exc
        assert emu.torque_mask == 0


def test_emergency_stop(server, cal):
    with RobotaDriver(server.path, calibration=cal) as arm:
        arm.torque_on()
        arm.emergency_stop()
        assert server.emulator.torque_mask == 0
        with pytest.raises(RobotaDeviceFault):
            arm.command(arm.state.q)
        assert arm.read_state().faults == P.Fault.EMERGENCY_STOP


def test_limits_cannot_change_under_torque(server, cal):
    with RobotaDriver(server.path, calibration=cal) as arm:
        arm.torque_on()
        with pytest.raises(RobotaDeviceFault, match="torque is on"):
            arm.set_device_limits(cal.raw_limits)


def test_bad_ports():
    with pytest.raises(RobotaDisconnected, match="cannot open serial port '/dev/nonexistent-robota'"):
        RobotaDriver("/dev/nonexistent-robota")
    with pytest.raises(RobotaTimeout, match="no valid reply to PING"):  # loop:// echoes; requests are not replies
        RobotaDriver("loop://", config=RobotaConfig(retries=1, timeout=0.01))


# --- calibration problems: a clear error, and torque is never enabled -------------------------


def _bad_files(tmp_path, cal):
    good = json.loads(CAL_FILE.read_text())
    files = {"missing": tmp_path / "nope.json"}
    (tmp_path / "corrupt.json").write_text(CAL_FILE.read_text()[:100])
    files["corrupt"] = tmp_path / "corrupt.json"
    for name, change in [
        ("other_device", lambda d: d.update(device_id=d["device_id"] ^ 1)),
        ("min_above_max", lambda d: d["joints"][2].update(raw_min=3000, raw_max=2000)),
        ("zero_outside", lambda d: d["joints"][1].update(raw_zero=4000)),
        ("bad_direction", lambda d: d["joints"][0].update(direction=0)),
        ("four_joints", lambda d: d["joints"].pop()),
        ("future_version", lambda d: d.update(version=2)),
        ("nan_scale", lambda d: d["joints"][0].update(rad_per_count=float("nan"))),
    ]:
        d = json.loads(json.dumps(good))
        change(d)
        (tmp_path / f"{name}.json").write_text(json.dumps(d))
        files[name] = tmp_path / f"{name}.json"
    return files


EXPECT = {
    "missing": "does not exist", "corrupt": "not valid JSON", "other_device": "is for device id",
    "min_above_max": "raw_min < raw_max", "zero_outside": "outside its range", "bad_direction": "direction",
    "four_joints": "4 joints but the arm has 5", "future_version": "version 2", "nan_scale": "rad_per_count",
}


def test_bad_calibration_clear_error_torque_never_on(server, cal, tmp_path):
    emu = server.emulator
    for name, path in _bad_files(tmp_path, cal).items():
        with pytest.raises(CalibrationError, match=EXPECT[name]):
            RobotaDriver(server.path, calibration=path)
        assert emu.torque_mask == 0, name
    with RobotaDriver(server.path) as arm:  # no calibration at all
        with pytest.raises(CalibrationError, match="torque stays off"):
            arm.torque_on()
        with pytest.raises(CalibrationError):
            arm.command([0.0] * 5)
    assert emu.torque_mask == 0


def test_torque_refused_when_a_joint_is_outside_its_calibrated_range(server, cal):
    server.emulator.move_by_hand(0, cal.joints[0].raw_min - 15)
    with RobotaDriver(server.path, calibration=cal) as arm:
        with pytest.raises(RobotaGoalError, match="shoulder_flexion"):
            arm.torque_on()
    assert server.emulator.torque_mask == 0


def test_device_refuses_torque_on_outside_its_limits_too(server, cal):
    """The driver's check and the device's agree; a joint pushed out between them is refused, not jumped."""
    emu = server.emulator
    with RobotaDriver(server.path, calibration=cal) as arm:
        raw_min = cal.joints[2].raw_min
        emu.move_by_hand(2, raw_min - 20)  # shoulder_rotation below its calibrated 1070
        with pytest.raises(RobotaGoalError, match="shoulder_rotation"):
            arm.torque_on()  # the driver: nothing sent
        with pytest.raises(RobotaDeviceFault, match="outside its stored limits") as e:
            arm._transact(P.Command.TORQUE, P.MASK.pack(0x1F))  # as if it had been moved after the driver looked
        assert e.value.status == P.Status.OUTSIDE_LIMITS
        time.sleep(0.1)
        assert emu.torque_mask == 0 and emu.positions()[2] == raw_min - 20  # no jump to 1070
        emu.move_by_hand(2, raw_min + 5)
        arm.torque_on()
        time.sleep(0.1)
        assert emu.positions()[2] == pytest.approx(raw_min + 5, abs=0.5)


# --- in process: many random commands, never past a limit -------------------------------------


def test_10000_random_commands_never_pass_the_limits(cal):
    t = [0.0]
    emu = RobotaEmulator(EmulatorConfig(watchdog_period=0.0), clock=lambda: t[0])
    lo, hi = np.array(cal.raw_limits, dtype=float).T
    rng = np.random.default_rng(11)
    arm = RobotaDriver(EmulatorPort(emu), calibration=cal, config=RobotaConfig(max_step=3.2, max_speed=20.0))
    arm.torque_on()
    refused = 0
    for _ in range(10_000):
        kind = rng.integers(4)
        q = rng.uniform(cal.q_min - 0.5, cal.q_max + 0.5)
        if kind == 0:
            q[rng.integers(5)] = rng.choice([np.nan, np.inf, -np.inf])
        elif kind == 1:
            q *= rng.choice([10.0, 1e6, -1e9])
        try:
            arm.command(q)
        except RobotaGoalError:
            refused += 1
        t[0] += 0.01
        x = emu.positions()
        assert np.all(x >= lo - 1e-9) and np.all(x <= hi + 1e-9)
        assert np.all(arm.state.q >= cal.q_min - 1e-9) and np.all(arm.state.q <= cal.q_max + 1e-9)
    assert 2000 < refused < 3000  # the NaN/inf quarter, and nothing else
    assert emu.torque_mask == 0x1F
    arm.close()
    assert emu.torque_mask == 0


@pytest.mark.parametrize("stop", ["SIGTERM", "SIGHUP"])
def test_robota_emulator_subcommand_serves_until_stopped(tmp_path, stop):
    import signal
    import subprocess
    import sys

    link = tmp_path / "robota"
    proc = subprocess.Popen([sys.executable, "-m", "seriate", "robota-emulator", "--link", str(link)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        path = proc.stdout.readline().strip()
        assert path.startswith("/dev/pts/") and os.path.realpath(link) == path
        with RobotaDriver(str(link), calibration=CAL_FILE) as arm:
            assert arm.info.device_id == 0x52B07A01
            arm.torque_on()
            arm.command(arm.state.q + 0.1)
    finally:
        proc.send_signal(getattr(signal, stop))
        out, err = proc.communicate(timeout=10)
    assert proc.returncode == 0, err
    assert not link.exists()


def test_torque_lost_without_a_request_stops_the_stream(server, cal):
    emu = server.emulator
    with RobotaDriver(server.path, calibration=cal) as arm:
        arm.torque_on()
        arm.command(arm.state.q)
        with emu._lock:  # the board browns out and restarts: torque off, no fault latched
            for s in emu._servos:
                s.torque = False
        with pytest.raises(RobotaDeviceFault, match="torque went off on joints \\[0, 1, 2, 3, 4\\]"):
            arm.command(arm.state.q)


# --- the calibration's records against the URDF, checked before anything is written ----------

_WRITES = {P.Command.SET_GOALS, P.Command.TORQUE, P.Command.SET_LIMITS, P.Command.SET_WATCHDOG,
           P.Command.CLEAR_FAULT, P.Command.EMERGENCY_STOP}


class _Recording(RobotaEmulator):
    """The emulator, keeping the command of every request it handles."""

    def __init__(self, *a, **k):
        super().__init__(*a, **k)
        self.seen = []

    def _handle(self, frame):
        self.seen.append(frame.command)
        super()._handle(frame)

    def writes(self):
        return [P.Command(c).name for c in self.seen if c in _WRITES]


def _reordered(tmp_path, change, name):
    d = json.loads(CAL_FILE.read_text())
    change(d["joints"])
    path = tmp_path / f"{name}.json"
    path.write_text(json.dumps(d))
    return path


def test_permuted_or_misnamed_calibration_refused_before_any_write(cal, tmp_path):
    def swap(js):  # the file: shoulder_rotation's and elbow_flexion's records swapped
        js[2], js[3] = js[3], js[2]

    def rotate(js):
        js.append(js.pop(0))

    cases = {
        "swapped": (swap, "record 2 is 'elbow_flexion' but joint 2 of .*robota_arm.urdf is 'shoulder_rotation'"),
        "rotated": (rotate, "out of order: record 0 is 'shoulder_abduction'"),
        "misnamed": (lambda js: js[3].update(name="elbow"), r"records \['elbow'\] name no joint of"),
        "repeated": (lambda js: js[4].update(name="elbow_flexion"), "joint names repeat"),
    }
    emu = _Recording()
    with PtyServer(emu) as srv:
        limits0 = emu.limits
        for name, (change, msg) in cases.items():
            path = _reordered(tmp_path, change, name)
            with pytest.raises(CalibrationError, match=msg):  # the constructor: the port is not even opened
                RobotaDriver(srv.path, calibration=path)
            assert emu.seen == [], name
            with RobotaDriver(srv.path) as arm:  # the API on a connected arm
                emu.seen.clear()
                for bad in _file_and_object(path):
                    with pytest.raises(CalibrationError, match=msg):
                        arm.set_calibration(bad)
                assert arm.calibration is None and emu.writes() == [], name
                with pytest.raises(CalibrationError, match="torque stays off"):
                    arm.torque_on()
                assert emu.writes() == [] and emu.limits == limits0 and emu.torque_mask == 0
            emu.seen.clear()
        with pytest.raises(AttributeError):  # no way around the check
            RobotaDriver(srv.path).calibration = cal
        emu.seen.clear()
        with RobotaDriver(srv.path, calibration=CAL_FILE) as arm:  # the right file still goes through
            assert emu.writes() == ["SET_WATCHDOG", "SET_LIMITS"] and emu.limits == cal.raw_limits
            arm.torque_on()


def _file_and_object(path):
    """The file, and a RobotaCalibration built from it (field checks only) as API users may pass."""
    from seriate.robota_driver.calibration import from_dict

    try:
        return [path, from_dict(json.loads(path.read_text()))]
    except CalibrationError:  # from_dict itself refuses repeated names
        return [path]


def test_calibration_for_another_urdf_is_refused(cal, tmp_path, server):
    urdf = tmp_path / "other.urdf"
    text = (calibration_dir().parent / "urdf" / "robota_arm.urdf").read_text()
    urdf.write_text(text.replace('"wrist_rotation"', '"wrist_pronation"'))
    with pytest.raises(CalibrationError, match=r"records \['wrist_rotation'\] name no joint of .*other.urdf"):
        RobotaDriver(server.path, calibration=cal, urdf=urdf)
    from seriate.errors import ModelFileError

    with pytest.raises(ModelFileError, match="does not exist"):
        RobotaDriver(server.path, calibration=cal, urdf=tmp_path / "none.urdf")
    assert server.emulator.torque_mask == 0
