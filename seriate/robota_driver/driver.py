"""Host-side driver of the Robota arm: joint angles in radians over the serial protocol.

Use it as a context manager; torque goes off when the block ends, whatever ends it (normal
exit, an error in the control loop, Ctrl-C)::

    with RobotaDriver("/dev/ttyUSB0", calibration="calibration/robota_1234abcd.json") as arm:
        arm.torque_on()                 # goals first set to the present position: no jump
        for q in trajectory:            # [rad], URDF joint order
            state = arm.command(q)      # clamped into the calibrated limits, step and speed capped
            time.sleep(0.01)

Every request flushes the input first and waits for the reply with its sequence number; a missing
or corrupted reply is retried ``config.retries`` times (every command is idempotent: goals and
torque masks are absolute). While torque is on, a background thread sends GET_STATE whenever the
host has been silent for a third of the watchdog period, so a slow control loop does not trip the
device's watchdog; a control loop that stops altogether (process killed) does trip it.
"""

from __future__ import annotations

import os
import termios
import threading
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from . import protocol as P
from .calibration import RobotaCalibration, load_calibration, robota_urdf_path, urdf_joint_names
from .config import RobotaConfig
from .errors import (
    CalibrationError,
    RobotaDeviceFault,
    RobotaDisconnected,
    RobotaGoalError,
    RobotaTimeout,
)

_STATUS_TEXT = {
    P.Status.BAD_VERSION: "it speaks another protocol version",
    P.Status.UNKNOWN_COMMAND: "it does not know the command",
    P.Status.BAD_LENGTH: "the arguments have the wrong size",
    P.Status.BAD_ARGUMENT: "a value is out of its allowed range",
    P.Status.TORQUE_IS_ON: "torque is on (switch it off first)",
    P.Status.FAULT_IS_LATCHED: "a fault is latched (clear_fault() after removing its cause)",
    P.Status.OUTSIDE_LIMITS: "a joint is outside its stored limits (with torque off, move it back by hand)",
}
POLL = 0.01  # [s] longest single blocking read on the port; the reply deadline is config.timeout


def fault_names(faults: int) -> str:
    return ", ".join(f.name for f in P.Fault if faults & f) or "none"


@dataclass(frozen=True)
class RobotaState:
    raw: np.ndarray  # (n,) [count] present positions
    q: np.ndarray  # (n,) [rad] present positions through the calibration (NaN without one)
    torque_mask: int
    faults: int  # bits of protocol.Fault
    clamp_mask: int  # joints whose last goal the device clamped
    counters: P.Counters
    time: float  # [s] time.monotonic() when the reply arrived


class RobotaDriver:
    def __init__(
        self,
        port,
        calibration: RobotaCalibration | str | os.PathLike | None = None,
        config: RobotaConfig | None = None,
        urdf: str | os.PathLike | None = None,
    ) -> None:
        """Open ``port`` (a device path, a pyserial URL, or a port object), ping, set the watchdog.

        With a calibration, check it before anything is written to the device (its file, that its
        records name the joints of ``urdf`` - default urdf/robota_arm.urdf - in order, that it is
        for this device), then write its limits to the device.
        """
        self.config = config or RobotaConfig()
        self.urdf = Path(urdf) if urdf is not None else robota_urdf_path()
        self._joint_names: tuple[str, ...] | None = None
        self._lock = threading.RLock()
        self._seq = 0
        self._deframer = P.Deframer()
        self._keepalive: threading.Thread | None = None
        self._keepalive_stop = threading.Event()
        self._background_error: BaseException | None = None
        self._last_request = 0.0
        self._closed = False
        self.torque_off_confirmed = False  # close() sent TORQUE 0 and the device acknowledged it
        self.fault_latched = False
        self._torque_expected = 0  # joints the driver switched torque on for
        self._calibration: RobotaCalibration | None = None
        self.state: RobotaState | None = None
        cal = self._checked_calibration(calibration) if calibration is not None else None  # before the port opens
        self._port = self._open(port)
        self.port_name = str(getattr(self._port, "port", port))
        try:
            self.info = self.ping()
            if self.info.protocol != P.PROTOCOL_VERSION:
                raise RobotaDeviceFault(f"the arm on {self.port_name} speaks protocol {self.info.protocol}; this driver speaks {P.PROTOCOL_VERSION}")
            self.read_state()
            if cal is not None:
                cal.check_device(self.info.device_id, self.info.n_joints)  # before the first write
            self.set_watchdog(self.config.watchdog_period)
            if cal is not None:
                self.set_calibration(cal)
        except BaseException:
            self._close_port()
            raise

    # --- connection -----------------------------------------------------------------------

    def _open(self, port):
        if not isinstance(port, (str, os.PathLike)):
            port.timeout = POLL  # already a port object (an EmulatorPort, an open serial.Serial)
            return port
        import serial

        try:
            p = serial.serial_for_url(os.fspath(port), baudrate=self.config.baudrate, timeout=POLL, write_timeout=1.0)
        except (serial.SerialException, OSError, ValueError) as exc:
            raise RobotaDisconnected(f"cannot open serial port {os.fspath(port)!r}: {exc}") from None
        return p

    def _close_port(self) -> None:
        try:
            self._port.close()
        except Exception:
            pass

    def close(self) -> None:
        """Torque off (best effort: the port may already be gone), then close the port."""
        if self._closed:
            return
        self._stop_keepalive()
        try:
            self._transact(P.Command.TORQUE, P.MASK.pack(0))
            self.torque_off_confirmed = True
        except (RobotaDisconnected, RobotaTimeout, RobotaDeviceFault):
            pass
        finally:
            self._closed = True
            self._close_port()

    def __enter__(self) -> "RobotaDriver":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    # --- requests -------------------------------------------------------------------------

    def _io(self, fn, *args):
        import serial

        try:
            return fn(*args)
        except RobotaDisconnected:
            raise
        except (serial.SerialException, OSError, termios.error) as exc:
            raise RobotaDisconnected(f"the Robota arm on {self.port_name} went away: {exc}") from None

    def _transact(self, command: P.Command, args: bytes = b"") -> bytes:
        """Send one request and return the reply's payload after its status byte."""
        if self._closed:
            raise RobotaDisconnected(f"the connection to {self.port_name} is closed")
        with self._lock:
            problem = "no reply"
            for _attempt in range(self.config.retries + 1):
                self._seq = (self._seq + 1) & 0xFF
                self._io(self._port.reset_input_buffer)
                self._deframer.reset()
                frame = P.encode_frame(P.Frame(self._seq, int(command), args))
                self._io(self._port.write, b"\x00" + frame)  # leading delimiter: ends any line noise
                self._last_request = time.monotonic()
                reply, problem = self._await(self._seq, int(command) | P.REPLY_BIT)
                if reply is not None:
                    break
            else:
                raise RobotaTimeout(
                    f"no valid reply to {command.name} from the Robota arm on {self.port_name} in "
                    f"{self.config.retries + 1} attempts of {self.config.timeout * 1000:.0f} ms ({problem})"
                )
        status, self.fault_latched = P.split_status(reply.args[0])
        if status != P.Status.OK:
            text = _STATUS_TEXT.get(status, f"unknown status {status}")
            faults = self.state.faults if self.state is not None else 0
            raise RobotaDeviceFault(f"the Robota arm refused {command.name}: {text}", status=status, faults=faults)
        return reply.args[1:]

    def _await(self, seq: int, command: int) -> tuple[P.Frame | None, str]:
        deadline = time.monotonic() + self.config.timeout
        problem = "no reply"
        port = self._port
        while time.monotonic() < deadline:
            waiting = self._io(lambda: port.in_waiting)
            data = self._io(port.read, waiting or 1)
            if not data:
                continue
            before = self._deframer.crc_errors + self._deframer.frame_errors
            for frame in self._deframer.feed(data):
                if frame.seq == seq and frame.command == command and frame.version == P.PROTOCOL_VERSION and frame.args:
                    return frame, ""
                problem = "a reply to another request"
            if self._deframer.crc_errors + self._deframer.frame_errors > before:
                problem = f"corrupted reply: {self._deframer.last_error}"
        return None, problem

    def _raise_background(self) -> None:
        if self._background_error is not None:
            err, self._background_error = self._background_error, None
            raise err

    # --- device information and state -----------------------------------------------------

    def ping(self) -> P.DeviceInfo:
        try:
            return P.unpack_info(self._transact(P.Command.PING))
        except P.FrameError as exc:
            raise RobotaDeviceFault(f"the device on {self.port_name} answered PING with {exc}; is it a Robota arm?") from None

    def _parse_state(self, payload: bytes) -> RobotaState:
        try:
            raw = P.unpack_state(payload, self.info.n_joints)
        except P.FrameError as exc:
            raise RobotaDeviceFault(f"the Robota arm sent a malformed state: {exc}") from None
        pos = np.array(raw.positions, dtype=float)
        q = self.calibration.to_q(pos) if self.calibration is not None else np.full(len(pos), np.nan)
        self.state = RobotaState(pos, q, raw.torque_mask, raw.faults, raw.clamp_mask, raw.counters, time.monotonic())
        return self.state

    def read_state(self) -> RobotaState:
        self._raise_background()
        return self._parse_state(self._transact(P.Command.GET_STATE))

    @property
    def n_joints(self) -> int:
        return self.info.n_joints

    # --- configuration of the device ------------------------------------------------------

    def set_watchdog(self, period: float) -> None:
        """Device watchdog period [s] (0 = off, refused by the device while torque is on)."""
        ms = int(round(period * 1000))
        if ms and not P.WATCHDOG_MIN_MS <= ms <= P.WATCHDOG_MAX_MS:
            raise RobotaGoalError(f"watchdog period {period} s is outside {P.WATCHDOG_MIN_MS}..{P.WATCHDOG_MAX_MS} ms")
        self._transact(P.Command.SET_WATCHDOG, P.WATCHDOG.pack(ms))
        self.watchdog_period = ms / 1000.0

    def device_limits(self) -> tuple[tuple[int, int], ...]:
        """Joint limits [count] stored on the device."""
        try:
            return P.unpack_limits(self._transact(P.Command.GET_LIMITS), self.n_joints)
        except P.FrameError as exc:
            raise RobotaDeviceFault(f"the Robota arm sent malformed limits: {exc}") from None

    def set_device_limits(self, limits) -> None:
        """Store joint limits [count] on the device (it refuses while torque is on)."""
        self._transact(P.Command.SET_LIMITS, P.pack_limits(limits))

    @property
    def calibration(self) -> RobotaCalibration | None:
        """The adopted calibration (set only through :meth:`set_calibration`, which checks it)."""
        return self._calibration

    @property
    def joint_names(self) -> tuple[str, ...]:
        """The arm's joints in URDF order (from ``self.urdf``): what a calibration must list."""
        if self._joint_names is None:
            self._joint_names = urdf_joint_names(self.urdf)
        return self._joint_names

    def _checked_calibration(self, calibration: RobotaCalibration | str | os.PathLike) -> RobotaCalibration:
        """Load (if a path) and check against the URDF: no I/O on the port."""
        if isinstance(calibration, RobotaCalibration):
            cal, source = calibration, "calibration"
        else:
            cal, source = load_calibration(calibration), f"calibration file {os.fspath(calibration)!r}"
        cal.check_urdf(self.joint_names, source, urdf=str(self.urdf))
        return cal

    def set_calibration(self, calibration: RobotaCalibration | str | os.PathLike) -> None:
        """Adopt a calibration: check its records against the URDF (names, one per joint, in
        order) and that it is this device's, and only then store its limits on the device."""
        cal = self._checked_calibration(calibration)
        cal.check_device(self.info.device_id, self.info.n_joints)
        if self.device_limits() != cal.raw_limits:
            if self.read_state().torque_mask:
                raise CalibrationError("the device's joint limits differ from the calibration and torque is on; switch torque off first")
            self.set_device_limits(cal.raw_limits)
        self._calibration = cal
        self.read_state()

    def _require_calibration(self) -> RobotaCalibration:
        if self.calibration is None:
            raise CalibrationError(
                "no valid calibration is loaded, so torque stays off; pass calibration=FILE "
                "(make one with tools/calibrate_robota.py --port PORT)"
            )
        return self.calibration

    # --- torque and motion ----------------------------------------------------------------

    def _speed_counts(self, max_speed: float | None) -> int:
        cal = self._require_calibration()
        speed = self.config.max_speed if max_speed is None else min(float(max_speed), self.config.max_speed)
        if not np.isfinite(speed) or speed <= 0:
            raise RobotaGoalError(f"maximum speed {max_speed!r} must be a positive number [rad/s]")
        rpc = min(j.rad_per_count for j in cal.joints)
        return int(np.clip(speed / rpc, 1, 0xFFFF))

    def torque_on(self) -> RobotaState:
        """Hold every joint where it is (goal = present position), then switch torque on.

        Refused (RobotaGoalError, nothing sent) while a joint is outside its calibrated range, as
        the device refuses it (OUTSIDE_LIMITS): holding it there would break the limits, pulling
        it inside would make it jump.
        """
        cal = self._require_calibration()
        state = self.read_state()
        if state.faults:
            raise RobotaDeviceFault(
                f"the Robota arm has a latched fault ({fault_names(state.faults)}); remove its cause and call clear_fault()",
                status=P.Status.FAULT_IS_LATCHED, faults=state.faults)
        lo, hi = np.array(cal.raw_limits).T
        outside = [cal.joints[j].name for j in range(cal.n_joints) if not lo[j] <= state.raw[j] <= hi[j]]
        if outside:
            raise RobotaGoalError(
                f"joints {outside} are outside their calibrated range; with torque off, move them back "
                f"by hand (raw now {state.raw.astype(int).tolist()}, ranges {list(cal.raw_limits)})")
        goals = np.clip(state.raw, lo, hi).astype(int)
        self._parse_state(self._transact(P.Command.SET_GOALS, P.pack_goals(goals.tolist(), self._speed_counts(None))))
        mask = (1 << self.n_joints) - 1
        self._transact(P.Command.TORQUE, P.MASK.pack(mask))
        self._torque_expected = mask
        self._start_keepalive()
        return self.read_state()

    def torque_off(self) -> None:
        self._stop_keepalive()
        self._torque_expected = 0
        self._transact(P.Command.TORQUE, P.MASK.pack(0))

    def emergency_stop(self) -> None:
        """Torque off on every joint and a latched fault, until clear_fault()."""
        self._stop_keepalive()
        self._torque_expected = 0
        self._transact(P.Command.EMERGENCY_STOP)

    def clear_fault(self) -> None:
        self._transact(P.Command.CLEAR_FAULT)
        self.read_state()

    def safe_goal(self, q, strict: bool | None = None) -> np.ndarray:
        """The goal [rad] that :meth:`command` would send for ``q``; raises RobotaGoalError if refused."""
        cal = self._require_calibration()
        strict = self.config.strict_limits if strict is None else strict
        try:
            goal = np.array(q, dtype=float).reshape(-1)
        except (TypeError, ValueError):
            raise RobotaGoalError(f"goal {q!r} is not a list of {self.n_joints} numbers [rad]") from None
        if goal.shape != (self.n_joints,):
            raise RobotaGoalError(f"goal has {goal.size} values; the arm has {self.n_joints} joints")
        bad = ~np.isfinite(goal)
        if bad.any():
            raise RobotaGoalError(f"goal {goal.tolist()} has NaN or infinite values at joints {np.flatnonzero(bad).tolist()}; nothing was sent")
        lo, hi = cal.q_min, cal.q_max
        outside = (goal < lo) | (goal > hi)
        if outside.any() and strict:
            j = int(np.flatnonzero(outside)[0])
            raise RobotaGoalError(f"goal {goal[j]:.4f} rad for joint {cal.joints[j].name} is outside its calibrated range [{lo[j]:.4f}, {hi[j]:.4f}] rad")
        goal = np.clip(goal, lo, hi)
        present = self.state.q
        step = self.config.max_step  # [rad] cap on the distance from the present position
        return np.clip(goal, present - step, present + step)

    def command(self, q, max_speed: float | None = None, strict: bool | None = None) -> RobotaState:
        """Send joint goals ``q`` [rad] (URDF order) and return the state the device replies with.

        NaN or infinite values are refused; values outside the calibrated limits are clamped
        (refused with ``strict``); each goal is at most ``config.max_step`` from the present
        position and the servos move at most ``max_speed`` (<= ``config.max_speed``) [rad/s].
        """
        self._raise_background()
        cal = self._require_calibration()
        goal = self.safe_goal(q, strict)
        lo, hi = np.array(cal.raw_limits).T
        raw = np.clip(np.rint(cal.to_raw(goal)), lo, hi).astype(int)
        payload = self._transact(P.Command.SET_GOALS, P.pack_goals(raw.tolist(), self._speed_counts(max_speed)))
        state = self._parse_state(payload)
        lost = self._torque_expected & ~state.torque_mask
        if lost:  # the device dropped torque by itself (reset, brown-out): do not stream into a limp arm
            self._torque_expected = 0
            self._stop_keepalive()
            raise RobotaDeviceFault(
                f"torque went off on joints {[j for j in range(self.n_joints) if lost >> j & 1]} without a "
                f"request (latched faults: {fault_names(state.faults)}); check the arm's power", faults=state.faults)
        return state

    # --- watchdog feeding -----------------------------------------------------------------

    def _start_keepalive(self) -> None:
        if self._keepalive is not None and self._keepalive.is_alive():
            return
        self._keepalive_stop.clear()
        self._keepalive = threading.Thread(target=self._feed_watchdog, name="robota-keepalive", daemon=True)
        self._keepalive.start()

    def _stop_keepalive(self) -> None:
        self._keepalive_stop.set()
        t = self._keepalive
        if t is not None and t is not threading.current_thread():
            t.join(timeout=2.0)
        self._keepalive = None

    def _feed_watchdog(self) -> None:
        third = self.watchdog_period / 3 if self.watchdog_period else 0.1  # [s]
        while not self._keepalive_stop.wait(third / 2):
            if time.monotonic() - self._last_request < third:
                continue
            try:
                self._parse_state(self._transact(P.Command.GET_STATE))
            except BaseException as exc:  # the control thread re-raises it on its next call
                self._background_error = exc
                return
