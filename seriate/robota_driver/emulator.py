"""A stateful model of the Robota arm's controller board, speaking the protocol of protocol.py.

The device has five servos with first-order dynamics (time constant ``tau``, speed capped),
mechanical stops, joint limits stored on the device and enforced there (goals are clamped into
them; torque-on is refused for a joint outside them), per-joint torque, a watchdog (torque off
and a latched fault when the host goes silent with torque on), an emergency stop, and error
counters. Fault injection (drop, corrupt or delay replies; unplug) lets tests exercise the
driver's recovery.

Transport-free: :meth:`RobotaEmulator.receive` takes bytes from the host and
:meth:`RobotaEmulator.output` returns the reply bytes that are due. ``pty_server.PtyServer``
puts it behind a real pseudo-terminal; ``EmulatorPort`` is an in-process serial port.
Time comes from ``clock`` (seconds), so tests can drive it by hand.
"""

from __future__ import annotations

import math
import random
import threading
import time
from dataclasses import dataclass

import numpy as np

from . import protocol as P
from .config import EmulatorConfig
from .errors import RobotaDisconnected

FIRMWARE = (1, 0)
RAD_PER_COUNT = 2 * math.pi / 4096  # [rad] one count of the 12-bit servo encoders


@dataclass(frozen=True)
class ServoSpec:
    """One servo as built: the truth a calibration has to discover."""

    hard_min: int  # [count] mechanical stop
    hard_max: int  # [count] mechanical stop
    zero: int  # [count] reading in the arm's zero pose (all URDF joint angles 0)
    direction: int  # +1 if the reading grows with the URDF joint angle, -1 otherwise
    start: int  # [count] position at power-up


# The five servos of the emulated arm, in URDF joint order (shoulder flexion, abduction, rotation,
# elbow flexion, wrist rotation): the stops lie a little outside urdf/robota_arm.urdf's limits.
ROBOTA_SERVOS = (
    ServoSpec(hard_min=1100, hard_max=3530, zero=1500, direction=+1, start=1500),
    ServoSpec(hard_min=700, hard_max=2000, zero=1800, direction=-1, start=1800),
    ServoSpec(hard_min=1050, hard_max=3150, zero=2100, direction=+1, start=2100),
    ServoSpec(hard_min=1150, hard_max=2760, zero=2700, direction=-1, start=2650),
    ServoSpec(hard_min=1000, hard_max=3100, zero=2048, direction=+1, start=2048),
)


@dataclass
class Injection:
    """Faults to inject into the next replies (each count decrements as it is used)."""

    drop: int = 0  # replies not sent at all
    corrupt: int = 0  # replies sent with one bit flipped
    delay_count: int = 0  # replies held back by ``delay``
    delay: float = 0.0  # [s]
    garbage: bytes = b""  # bytes sent before the next reply (line noise)


@dataclass
class _Servo:
    spec: ServoSpec
    position: float  # [count]
    goal: float  # [count]
    speed: float  # [count/s]
    limit: tuple[int, int]  # [count] device-stored joint limits
    torque: bool = False


@dataclass
class _Counters:
    crc_errors: int = 0
    frame_errors: int = 0
    command_errors: int = 0
    watchdog_trips: int = 0


class RobotaEmulator:
    """The device model. Thread-safe: the server thread and a test may call it concurrently."""

    def __init__(
        self,
        config: EmulatorConfig | None = None,
        servos: tuple[ServoSpec, ...] = ROBOTA_SERVOS,
        clock=time.monotonic,
    ) -> None:
        self.config = config or EmulatorConfig()
        self.clock = clock
        self.inject = Injection()
        self.unplugged = False
        self._lock = threading.RLock()
        self._rng = random.Random(self.config.seed)
        self._deframer = P.Deframer()
        self._servos = [
            _Servo(spec=s, position=float(s.start), goal=float(s.start), speed=float(self.config.default_speed), limit=(s.hard_min, s.hard_max))
            for s in servos
        ]
        self._faults = 0
        self._clamp_mask = 0
        self._counters = _Counters()
        self._watchdog = float(self.config.watchdog_period)  # [s], 0 = off
        self._now = clock()
        self._last_rx = self._now
        self._out: list[tuple[float, bytes]] = []  # (due time [s], bytes)
        self.requests = 0  # valid requests handled (for tests and benchmarks)
        self._handlers = {
            P.Command.PING: self._ping,
            P.Command.GET_STATE: self._get_state,
            P.Command.SET_GOALS: self._set_goals,
            P.Command.TORQUE: self._torque,
            P.Command.GET_LIMITS: self._get_limits,
            P.Command.SET_LIMITS: self._set_limits,
            P.Command.SET_WATCHDOG: self._set_watchdog,
            P.Command.CLEAR_FAULT: self._clear_fault,
            P.Command.EMERGENCY_STOP: self._emergency_stop,
        }

    @property
    def n_joints(self) -> int:
        return len(self._servos)

    @property
    def specs(self) -> tuple[ServoSpec, ...]:
        """The servos as built (stops, true zero, direction): what a calibration should find."""
        return tuple(s.spec for s in self._servos)

    @property
    def info(self) -> P.DeviceInfo:
        return P.DeviceInfo(P.PROTOCOL_VERSION, FIRMWARE, self.n_joints, self.config.device_id)

    # --- host side ------------------------------------------------------------------------

    def receive(self, data: bytes) -> None:
        """Bytes from the host: complete frames are handled and their replies queued."""
        with self._lock:
            if self.unplugged:
                return
            self.update()
            d = self._deframer
            crc0, frame0 = d.crc_errors, d.frame_errors
            frames = d.feed(data)
            self._counters.crc_errors += d.crc_errors - crc0
            self._counters.frame_errors += d.frame_errors - frame0
            for frame in frames:
                self._handle(frame)

    def output(self) -> bytes:
        """Reply bytes due by now (after advancing the model to the present)."""
        with self._lock:
            self.update()
            if not self._out:
                return b""
            now = self._now
            due = [b for t, b in self._out if t <= now]
            self._out = [(t, b) for t, b in self._out if t > now]
            return b"".join(due)

    def next_due(self) -> float | None:
        """Time [s] of the earliest held-back reply, or None."""
        with self._lock:
            return min((t for t, _ in self._out), default=None)

    def update(self) -> None:
        """Advance the servos and the watchdog to ``clock()``."""
        with self._lock:
            now = self.clock()
            dt = now - self._now
            if dt <= 0:
                return
            self._now = now
            self._check_watchdog(now)
            self._integrate(dt)

    # --- the physical arm -----------------------------------------------------------------

    def positions(self) -> np.ndarray:
        """Present positions [count] (float, before rounding to what the encoder reports)."""
        with self._lock:
            self.update()
            return np.array([s.position for s in self._servos])

    def true_angles(self) -> np.ndarray:
        """Joint angles [rad] in the URDF's convention: the ground truth for verifying a calibration."""
        with self._lock:
            self.update()
            return np.array([s.spec.direction * (s.position - s.spec.zero) * RAD_PER_COUNT for s in self._servos])

    def raw_for_angle(self, joint: int, angle: float) -> float:
        """Raw position [count] of ``joint`` at URDF angle ``angle`` [rad]."""
        s = self._servos[joint].spec
        return s.zero + s.direction * angle / RAD_PER_COUNT

    def move_by_hand(self, joint: int, raw: float) -> float:
        """Someone moves a joint whose torque is off; the mechanical stops hold. Returns the position."""
        with self._lock:
            self.update()
            s = self._servos[joint]
            if not s.torque:
                s.position = float(np.clip(raw, s.spec.hard_min, s.spec.hard_max))
                s.goal = s.position
            return s.position

    @property
    def torque_mask(self) -> int:
        with self._lock:
            return sum(1 << j for j, s in enumerate(self._servos) if s.torque)

    @property
    def faults(self) -> int:
        with self._lock:
            return self._faults

    @property
    def limits(self) -> tuple[tuple[int, int], ...]:
        with self._lock:
            return tuple(s.limit for s in self._servos)

    def unplug(self) -> None:
        """The cable is pulled: nothing more is received or sent; transports close."""
        with self._lock:
            self.unplugged = True
            self._out.clear()

    # --- model ----------------------------------------------------------------------------

    def _check_watchdog(self, now: float) -> None:
        period = self._watchdog
        if period > 0 and now - self._last_rx > period and any(s.torque for s in self._servos):
            for s in self._servos:
                s.torque = False
            self._faults |= P.Fault.WATCHDOG
            self._counters.watchdog_trips += 1

    def _integrate(self, dt: float) -> None:
        """First-order servo response dx/dt = (goal - x) / tau, speed capped, stops enforced."""
        live = [s for s in self._servos if s.torque and abs(s.position - s.goal) > 1e-6]
        if not live:
            return
        h = self.config.substep
        steps = min(int(math.ceil(dt / h)), 5000)  # after 5 s every servo has settled anyway
        h = dt / steps
        x = np.array([s.position for s in live])
        g = np.array([s.goal for s in live])
        vmax = np.array([s.speed for s in live]) * h  # [count] per substep
        alpha = 1.0 - math.exp(-h / self.config.tau)
        for _ in range(steps):
            x += np.clip((g - x) * alpha, -vmax, vmax)
        lo = np.array([s.spec.hard_min for s in live])
        hi = np.array([s.spec.hard_max for s in live])
        x = np.clip(x, lo, hi)
        for s, xi in zip(live, x):
            s.position = float(xi)

    def _raw_state(self) -> P.RawState:
        c = self._counters
        return P.RawState(
            positions=tuple(int(round(s.position)) for s in self._servos),
            torque_mask=self.torque_mask,
            faults=self._faults,
            clamp_mask=self._clamp_mask,
            counters=P.Counters(c.crc_errors, c.frame_errors, c.command_errors, c.watchdog_trips),
        )

    # --- requests -------------------------------------------------------------------------

    def _handle(self, frame: P.Frame) -> None:
        """Answer one request. The checks run in the order of docs/robota_protocol.md ("Order of
        checks"), the first that fails gives the status; a refused request changes nothing but
        ``command_errors``; only a request answered OK feeds the watchdog."""
        if frame.is_reply:  # not a request (for example the device's own reply, echoed back): ignored
            return
        self.requests += 1
        if frame.version != P.PROTOCOL_VERSION:
            status, payload = P.Status.BAD_VERSION, b""
        elif frame.command not in self._handlers:
            status, payload = P.Status.UNKNOWN_COMMAND, b""
        else:
            try:
                status, payload = self._handlers[frame.command](frame.args)
            except P.FrameError:
                status, payload = P.Status.BAD_LENGTH, b""
        if status == P.Status.OK:
            self._last_rx = self._now  # a request answered OK feeds the watchdog
        else:
            self._counters.command_errors += 1
            payload = b""  # an error reply carries the status byte only
        # the reply has the device's protocol version whatever the request's, and the fault bit
        # as it is after the request
        args = bytes([P.status_byte(status, self._faults != 0)]) + payload
        reply = P.encode_frame(P.Frame(seq=frame.seq, command=frame.command | P.REPLY_BIT, args=args))
        self._queue(reply)

    def _queue(self, reply: bytes) -> None:
        inj = self.inject
        if inj.garbage:
            reply, inj.garbage = inj.garbage + reply, b""
        if inj.drop > 0:
            inj.drop -= 1
            return
        if inj.corrupt > 0:
            inj.corrupt -= 1
            i = self._rng.randrange(len(reply) - 1)  # any byte but the final delimiter
            b = bytearray(reply)
            b[i] ^= 1 << self._rng.randrange(8)
            reply = bytes(b)
        due = self._now
        if inj.delay_count > 0:
            inj.delay_count -= 1
            due += inj.delay
        self._out.append((due, reply))

    def _expect_empty(self, args: bytes) -> None:
        if args:
            raise P.FrameError("this command takes no arguments")

    def _ping(self, args: bytes):
        self._expect_empty(args)
        return P.Status.OK, P.pack_info(self.info)

    def _get_state(self, args: bytes):
        self._expect_empty(args)
        return P.Status.OK, P.pack_state(self._raw_state())

    def _set_goals(self, args: bytes):
        speed, goals = P.unpack_goals(args, self.n_joints)  # BAD_LENGTH
        if any(g > P.RAW_MAX for g in goals):
            return P.Status.BAD_ARGUMENT, b""  # refused, not clamped: 12-bit positions
        if self._faults:
            return P.Status.FAULT_IS_LATCHED, b""
        clamp = 0
        for j, (s, g) in enumerate(zip(self._servos, goals)):
            lo, hi = s.limit
            if not lo <= g <= hi:
                clamp |= 1 << j
            s.goal = float(min(max(g, lo), hi))  # the device enforces its stored limits
            s.speed = float(speed or self.config.default_speed)
        self._clamp_mask = clamp
        return P.Status.OK, P.pack_state(self._raw_state())

    def _torque(self, args: bytes):
        if len(args) != P.MASK.size:
            raise P.FrameError("TORQUE takes one byte")
        (mask,) = P.MASK.unpack(args)
        if mask >> self.n_joints:
            return P.Status.BAD_ARGUMENT, b""  # a bit for a joint the arm does not have
        turning_on = [s for j, s in enumerate(self._servos) if mask >> j & 1 and not s.torque]
        if turning_on and self._faults:
            return P.Status.FAULT_IS_LATCHED, b""
        if any(not s.limit[0] <= round(s.position) <= s.limit[1] for s in turning_on):
            # holding it there would break the limits, pulling it inside would jump: refused
            return P.Status.OUTSIDE_LIMITS, b""
        for j, s in enumerate(self._servos):
            on = bool(mask >> j & 1)
            if on and not s.torque:
                # no jump: hold where it is (inside the limits, as read: at most half a count away)
                s.goal = float(min(max(s.position, s.limit[0]), s.limit[1]))
            s.torque = on
        return P.Status.OK, b""

    def _get_limits(self, args: bytes):
        self._expect_empty(args)
        return P.Status.OK, P.pack_limits(self.limits)

    def _set_limits(self, args: bytes):
        limits = P.unpack_limits(args, self.n_joints)  # BAD_LENGTH
        if any(not lo < hi or hi > P.RAW_MAX for lo, hi in limits):
            return P.Status.BAD_ARGUMENT, b""
        if any(s.torque for s in self._servos):
            return P.Status.TORQUE_IS_ON, b""
        for s, lim in zip(self._servos, limits):
            s.limit = lim
        return P.Status.OK, b""

    def _set_watchdog(self, args: bytes):
        if len(args) != P.WATCHDOG.size:
            raise P.FrameError("SET_WATCHDOG takes two bytes")
        (ms,) = P.WATCHDOG.unpack(args)
        if ms and not P.WATCHDOG_MIN_MS <= ms <= P.WATCHDOG_MAX_MS:
            return P.Status.BAD_ARGUMENT, b""
        if ms == 0 and any(s.torque for s in self._servos):
            return P.Status.TORQUE_IS_ON, b""  # the watchdog cannot be switched off under torque
        self._watchdog = ms / 1000.0
        return P.Status.OK, b""

    def _clear_fault(self, args: bytes):
        self._expect_empty(args)
        self._faults = 0
        return P.Status.OK, b""

    def _emergency_stop(self, args: bytes):
        self._expect_empty(args)
        for s in self._servos:
            s.torque = False
            s.goal = s.position
        self._faults |= P.Fault.EMERGENCY_STOP
        return P.Status.OK, b""


class EmulatorPort:
    """An in-process serial port wired to an emulator (the subset of pyserial the driver uses)."""

    def __init__(self, emulator: RobotaEmulator, timeout: float = 0.05) -> None:
        self.emulator = emulator
        self.timeout = timeout
        self.is_open = True
        self.port = "emulator (in-process)"
        self._rx = bytearray()

    def _pull(self) -> None:
        if self.emulator.unplugged or not self.is_open:
            raise RobotaDisconnected("the emulated Robota arm was unplugged")
        self._rx += self.emulator.output()

    @property
    def in_waiting(self) -> int:
        self._pull()
        return len(self._rx)

    def write(self, data: bytes) -> int:
        self._pull()
        self.emulator.receive(bytes(data))
        return len(data)

    def read(self, size: int = 1) -> bytes:
        deadline = time.monotonic() + (self.timeout or 0.0)
        while True:
            self._pull()
            if len(self._rx) >= size or time.monotonic() >= deadline:
                out = bytes(self._rx[:size])
                del self._rx[:size]
                return out
            time.sleep(0.0002)

    def reset_input_buffer(self) -> None:
        self._pull()
        self._rx.clear()

    def close(self) -> None:
        self.is_open = False
