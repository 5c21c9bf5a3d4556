"""The Robota serial protocol as data and pure functions (documented in docs/robota_protocol.md).

A frame on the wire is ``COBS(body) + b"\\x00"``; the body is::

    version u8 | seq u8 | command u8 | length u8 | arguments (length bytes) | crc u16

with the CRC-16/CCITT-FALSE of everything before it, all integers little-endian. A reply has
the request's sequence number, its command with :data:`REPLY_BIT` set, and a status byte as its
first argument (low 7 bits: :class:`Status`; bit 7: a fault is latched).

Nothing here does I/O: the device emulator and the driver both build on these functions.
"""

from __future__ import annotations

import struct
from dataclasses import dataclass
from enum import IntEnum

PROTOCOL_VERSION = 1
DELIMITER = 0x00
REPLY_BIT = 0x80
FAULT_LATCHED_BIT = 0x80  # in the status byte of a reply
HEADER = struct.Struct("<BBBB")  # version, seq, command, length
CRC = struct.Struct("<H")
MAX_ARGS = 255  # [bytes] the length field is one byte
MAX_BODY = HEADER.size + MAX_ARGS + CRC.size
MAX_ENCODED = MAX_BODY + MAX_BODY // 254 + 1  # COBS adds one byte per 254 (and one at the start)
RAW_MAX = 4095  # [count] raw positions are 12-bit (0..4095)


class Command(IntEnum):
    PING = 0x01
    GET_STATE = 0x02
    SET_GOALS = 0x03
    TORQUE = 0x04
    GET_LIMITS = 0x05
    SET_LIMITS = 0x06
    SET_WATCHDOG = 0x07
    CLEAR_FAULT = 0x08
    EMERGENCY_STOP = 0x09


class Status(IntEnum):
    OK = 0
    BAD_VERSION = 1  # the request's protocol version is not the device's
    UNKNOWN_COMMAND = 2
    BAD_LENGTH = 3  # arguments of the wrong size for the command
    BAD_ARGUMENT = 4  # a value out of its allowed range (limits, raw positions, period)
    TORQUE_IS_ON = 5  # joint limits can only be changed with torque off on every joint
    FAULT_IS_LATCHED = 6  # goals and torque-on are refused until CLEAR_FAULT
    OUTSIDE_LIMITS = 7  # torque-on refused: a joint's present position is outside its stored limits


class Fault(IntEnum):
    """Bits of the latched-fault byte in the state."""

    WATCHDOG = 0x01  # the host went silent with torque on
    EMERGENCY_STOP = 0x02  # EMERGENCY_STOP was received


class FrameError(ValueError):
    """A received block is not a frame (bad COBS, too short or long, length field wrong)."""


class CrcError(FrameError):
    """A received block decodes but its CRC does not match (bits changed on the line)."""


# --- CRC and COBS: pure functions -----------------------------------------------------------


def _crc_table() -> tuple[int, ...]:
    table = []
    for byte in range(256):
        crc = byte << 8
        for _ in range(8):
            crc = ((crc << 1) ^ 0x1021) if crc & 0x8000 else (crc << 1)
        table.append(crc & 0xFFFF)
    return tuple(table)


_CRC_TABLE = _crc_table()


def crc16_ccitt_false(data: bytes) -> int:
    """CRC-16/CCITT-FALSE: poly 0x1021, init 0xFFFF, no reflection, no final xor.

    ``crc16_ccitt_false(b"123456789") == 0x29B1`` (the catalogue's check value).
    """
    crc = 0xFFFF
    table = _CRC_TABLE
    for b in data:
        crc = ((crc << 8) & 0xFFFF) ^ table[(crc >> 8) ^ b]
    return crc


def cobs_encode(data: bytes) -> bytes:
    """Consistent Overhead Byte Stuffing: the result has no 0x00 byte (delimiter not added).

    Each block is a code byte ``k`` followed by ``k - 1`` non-zero bytes; a code below 0xFF
    stands for those bytes and a zero after them (the zero at the very end is implied).
    """
    out = bytearray(b"\x00")
    code_at, code = 0, 1
    last = len(data) - 1
    for i, b in enumerate(data):
        if b == 0:
            out[code_at] = code
            code_at, code = len(out), 1
            out.append(0)
        else:
            out.append(b)
            code += 1
            if code == 0xFF:  # 254 non-zero bytes: a full block with no implied zero
                out[code_at] = code
                if i == last:
                    return bytes(out)
                code_at, code = len(out), 1
                out.append(0)
    out[code_at] = code
    return bytes(out)


def cobs_decode(data: bytes) -> bytes:
    """Inverse of :func:`cobs_encode`; raises FrameError on a zero byte or a code past the end."""
    out = bytearray()
    i = 0
    n = len(data)
    if n == 0:
        raise FrameError("empty COBS block")
    while i < n:
        code = data[i]
        if code == 0:
            raise FrameError("zero byte inside a COBS block")
        end = i + code
        if end > n:
            raise FrameError("COBS code runs past the end of the frame")
        block = data[i + 1 : end]
        if 0 in block:
            raise FrameError("zero byte inside a COBS block")
        out += block
        i = end
        if code < 0xFF and i < n:
            out.append(0)
    return bytes(out)


# --- frames ---------------------------------------------------------------------------------


@dataclass(frozen=True)
class Frame:
    """A decoded frame: for a reply ``command`` has REPLY_BIT set and ``args[0]`` is the status."""

    seq: int
    command: int
    args: bytes = b""
    version: int = PROTOCOL_VERSION

    @property
    def is_reply(self) -> bool:
        return bool(self.command & REPLY_BIT)


def encode_body(frame: Frame) -> bytes:
    """The unstuffed body: header, arguments and CRC (before COBS)."""
    if len(frame.args) > MAX_ARGS:
        raise ValueError(f"{len(frame.args)} argument bytes; at most {MAX_ARGS} fit in a frame")
    head = HEADER.pack(frame.version & 0xFF, frame.seq & 0xFF, frame.command & 0xFF, len(frame.args))
    body = head + bytes(frame.args)
    return body + CRC.pack(crc16_ccitt_false(body))


def encode_frame(frame: Frame) -> bytes:
    """The bytes on the wire: ``COBS(body)`` followed by the 0x00 delimiter."""
    return cobs_encode(encode_body(frame)) + b"\x00"


def decode_body(body: bytes) -> Frame:
    """Check and split an unstuffed body; raises FrameError naming what is wrong."""
    if len(body) < HEADER.size + CRC.size:
        raise FrameError(f"frame of {len(body)} bytes is shorter than header and CRC")
    (crc,) = CRC.unpack_from(body, len(body) - CRC.size)
    if crc16_ccitt_false(body[: -CRC.size]) != crc:
        raise CrcError("CRC mismatch")
    version, seq, command, length = HEADER.unpack_from(body)
    if length != len(body) - HEADER.size - CRC.size:
        raise FrameError(f"length field {length} does not match {len(body) - 6} argument bytes")
    return Frame(seq=seq, command=command, args=bytes(body[HEADER.size : -CRC.size]), version=version)


def decode_frame(encoded: bytes) -> Frame:
    """Decode one COBS block (without its delimiter)."""
    if len(encoded) > MAX_ENCODED:
        raise FrameError(f"frame of {len(encoded)} bytes is longer than {MAX_ENCODED}")
    return decode_body(cobs_decode(encoded))


class Deframer:
    """Splits a byte stream at 0x00 delimiters into frames, counting the bad ones.

    The only state is the bytes since the last delimiter, so the stream resynchronises at the
    next delimiter whatever came before. An over-long block is dropped without being kept.
    """

    def __init__(self) -> None:
        self._buf = bytearray()
        self._overflow = False
        self.crc_errors = 0  # blocks with a CRC mismatch
        self.frame_errors = 0  # other blocks that were not frames (COBS, length, too long)
        self.last_error = ""

    def reset(self) -> None:
        self._buf.clear()
        self._overflow = False

    def feed(self, data: bytes) -> list[Frame]:
        """Add received bytes; return the valid frames completed by them, in order."""
        frames: list[Frame] = []
        start = 0
        while True:
            zero = data.find(b"\x00", start)
            if zero < 0:
                self._append(data[start:])
                return frames
            self._append(data[start:zero])
            start = zero + 1
            block, overflow = bytes(self._buf), self._overflow
            self.reset()
            if overflow:
                self.frame_errors += 1
                self.last_error = f"frame longer than {MAX_ENCODED} bytes"
            elif block:  # empty blocks (repeated delimiters) are allowed and ignored
                try:
                    frames.append(decode_frame(block))
                except CrcError as exc:
                    self.crc_errors += 1
                    self.last_error = str(exc)
                except FrameError as exc:
                    self.frame_errors += 1
                    self.last_error = str(exc)

    def _append(self, chunk: bytes) -> None:
        if self._overflow:
            return
        if len(self._buf) + len(chunk) > MAX_ENCODED:
            self._overflow = True
            self._buf.clear()
        else:
            self._buf += chunk


# --- arguments of each command: data layouts and pure pack/unpack ---------------------------

PING_INFO = struct.Struct("<BBBBI")  # protocol, firmware major, minor, n_joints, device id
STATE_HEAD = struct.Struct("<BBB")  # torque mask, latched faults, clamp mask
COUNTERS = struct.Struct("<HHHH")  # crc errors, frame errors, command errors, watchdog trips
SPEED = struct.Struct("<H")  # [count/s] maximum speed of SET_GOALS, 0 = the device's default
MASK = struct.Struct("<B")  # TORQUE: bit j set = torque on joint j
WATCHDOG = struct.Struct("<H")  # [ms] watchdog period, 0 = off
WATCHDOG_MIN_MS, WATCHDOG_MAX_MS = 10, 60_000  # [ms] allowed non-zero periods


@dataclass(frozen=True)
class DeviceInfo:
    protocol: int
    firmware: tuple[int, int]
    n_joints: int
    device_id: int


@dataclass(frozen=True)
class Counters:
    crc_errors: int = 0  # blocks received with a bad CRC
    frame_errors: int = 0  # blocks with bad COBS, a bad length field or too long
    command_errors: int = 0  # requests answered with an error status (any status but OK)
    watchdog_trips: int = 0


@dataclass(frozen=True)
class RawState:
    """What GET_STATE and SET_GOALS reply after the status: raw positions [count], masks, counters."""

    positions: tuple[int, ...]
    torque_mask: int
    faults: int  # bits of Fault, latched until CLEAR_FAULT
    clamp_mask: int  # joints whose last goal the device clamped into its limits
    counters: Counters


def status_byte(status: Status | int, fault_latched: bool) -> int:
    return (int(status) & 0x7F) | (FAULT_LATCHED_BIT if fault_latched else 0)


def split_status(byte: int) -> tuple[int, bool]:
    """(status code, fault latched) from a reply's first argument."""
    return byte & 0x7F, bool(byte & FAULT_LATCHED_BIT)


def pack_u16s(values) -> bytes:
    return struct.pack(f"<{len(values)}H", *values)


def unpack_u16s(data: bytes, n: int, offset: int = 0) -> tuple[int, ...]:
    return struct.unpack_from(f"<{n}H", data, offset)


def _expect(what: str, data: bytes, size: int) -> None:
    if len(data) != size:
        raise FrameError(f"{what} of {len(data)} bytes, expected {size}")


def pack_info(info: DeviceInfo) -> bytes:
    return PING_INFO.pack(info.protocol, *info.firmware, info.n_joints, info.device_id)


def unpack_info(data: bytes) -> DeviceInfo:
    _expect("PING reply", data, PING_INFO.size)
    proto, fw_major, fw_minor, n, dev = PING_INFO.unpack(data)
    return DeviceInfo(protocol=proto, firmware=(fw_major, fw_minor), n_joints=n, device_id=dev)


def state_size(n_joints: int) -> int:
    return STATE_HEAD.size + 2 * n_joints + COUNTERS.size


def pack_state(state: RawState) -> bytes:
    c = state.counters
    counts = (c.crc_errors, c.frame_errors, c.command_errors, c.watchdog_trips)
    return (
        STATE_HEAD.pack(state.torque_mask, state.faults, state.clamp_mask)
        + pack_u16s(state.positions)
        + COUNTERS.pack(*(min(v, 0xFFFF) for v in counts))  # counters saturate at 65535
    )


def unpack_state(data: bytes, n_joints: int) -> RawState:
    _expect("state reply", data, state_size(n_joints))
    torque, faults, clamp = STATE_HEAD.unpack_from(data)
    pos = unpack_u16s(data, n_joints, STATE_HEAD.size)
    counters = Counters(*COUNTERS.unpack_from(data, STATE_HEAD.size + 2 * n_joints))
    return RawState(positions=pos, torque_mask=torque, faults=faults, clamp_mask=clamp, counters=counters)


def pack_goals(goals, max_speed: int) -> bytes:
    """SET_GOALS arguments: maximum speed [count/s] then one raw goal [count] per joint."""
    return SPEED.pack(max_speed) + pack_u16s(goals)


def unpack_goals(data: bytes, n_joints: int) -> tuple[int, tuple[int, ...]]:
    _expect("SET_GOALS arguments", data, SPEED.size + 2 * n_joints)
    (speed,) = SPEED.unpack_from(data)
    return speed, unpack_u16s(data, n_joints, SPEED.size)


def pack_limits(limits) -> bytes:
    """GET_LIMITS reply / SET_LIMITS arguments: (min, max) [count] per joint."""
    return pack_u16s([v for pair in limits for v in pair])


def unpack_limits(data: bytes, n_joints: int) -> tuple[tuple[int, int], ...]:
    _expect("joint limits", data, 4 * n_joints)
    flat = unpack_u16s(data, 2 * n_joints)
    return tuple((flat[2 * j], flat[2 * j + 1]) for j in range(n_joints))
