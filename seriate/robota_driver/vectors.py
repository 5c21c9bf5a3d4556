"""The device's behaviour for each rule of docs/robota_protocol.md, as replayable test vectors.

``python -m seriate.robota_driver.vectors`` writes ``docs/robota_vectors.json``. Each case starts
from a freshly powered-up emulator (default :class:`EmulatorConfig`, its clock at 0 s and moved
only by the case) and is a list of steps:

- ``send``: bytes the host writes (hex); ``reply``: the bytes the device answers (``""``: none),
  with its status and data decoded for the reader;
- ``wait``: seconds that pass; ``hand``: ``[joint, raw]``, someone moves a joint (torque off);

then ``counters``, the device's four counters after the last step. Each case states the status it
expects of every reply (``CASES`` below); writing the file fails if the emulator disagrees, and
``tests/test_robota_vectors.py`` replays the file's bytes against the emulator.
"""

from __future__ import annotations

import json
import sys
from dataclasses import dataclass, field
from pathlib import Path

from ..paths import REPO_ROOT
from . import protocol as P
from .config import EmulatorConfig
from .emulator import ROBOTA_SERVOS, RobotaEmulator

VECTORS_FILE = REPO_ROOT / "docs" / "robota_vectors.json"
FORMAT = "seriate-robota-vectors"
C, S = P.Command, P.Status
ALL = 0x1F  # torque mask of the five joints
HARD = [(s.hard_min, s.hard_max) for s in ROBOTA_SERVOS]  # [count] power-up limits: the mechanical stops
START = [s.start for s in ROBOTA_SERVOS]  # [count] power-up positions


def hexs(data: bytes) -> str:
    return data.hex(" ")


class Clock:
    def __init__(self) -> None:
        self.t = 0.0

    def __call__(self) -> float:
        return self.t


@dataclass
class Case:
    name: str
    rule: str
    steps: list = field(default_factory=list)
    _seq: int = 0

    # --- steps ----------------------------------------------------------------------------

    def send(self, command: int, args: bytes = b"", expect: S | None = S.OK, version: int = P.PROTOCOL_VERSION,
             note: str = "") -> "Case":
        """A request built from its fields; ``expect`` the status of its reply (None: no reply)."""
        self._seq += 1
        return self.raw(P.encode_frame(P.Frame(self._seq, command, args, version)), expect, note)

    def raw(self, wire: bytes, expect: S | None, note: str = "") -> "Case":
        self.steps.append({"send": wire, "expect": expect, "note": note})
        return self

    def wait(self, seconds: float) -> "Case":
        self.steps.append({"wait": seconds})
        return self

    def hand(self, joint: int, raw: int) -> "Case":
        self.steps.append({"hand": [joint, raw]})
        return self


def _body(version: int, seq: int, command: int, args: bytes, length: int | None = None) -> bytes:
    head = bytes([version, seq, command, len(args) if length is None else length]) + args
    return head + P.CRC.pack(P.crc16_ccitt_false(head))


def _no_zero_body(command: int, n_args: int) -> bytes:
    """A body with ``n_args`` argument bytes and no zero byte anywhere (a CRC without zeros)."""
    for seq in range(1, 256):
        body = _body(1, seq, command, bytes((i % 250) + 1 for i in range(n_args)))
        if 0 not in body:
            return body
    raise AssertionError("no sequence number gives a CRC without zero bytes")


def _limits(joint0=None) -> bytes:
    lim = list(HARD)
    if joint0 is not None:
        lim[0] = joint0
    return P.pack_limits(lim)


def _goals(goals, speed=0) -> bytes:
    return P.pack_goals(goals, speed)



def cases() -> list[Case]:
    out = []

    def case(name, rule):
        c = Case(name, rule)
        out.append(c)
        return c

    # --- framing ----------------------------------------------------------------------------
    case("ping", "PING answers protocol, firmware, joints and device id").send(C.PING)
    case("empty-blocks", "repeated delimiters are empty blocks: ignored, not counted").raw(b"\x00\x00\x00", None)
    case("leading-delimiter", "a 00 before a request (the driver sends one) ends any noise; the request is answered") \
        .raw(b"\x00" + P.encode_frame(P.Frame(1, C.PING)), S.OK)
    bad = bytearray(P.encode_frame(P.Frame(1, C.PING)))
    bad[-2] ^= 0x10
    case("bad-crc", "a CRC mismatch: no reply, crc_errors + 1").raw(bytes(bad), None)
    case("bad-cobs", "a COBS code running past the end of the block: no reply, frame_errors + 1") \
        .raw(bytes.fromhex("05 01 02 00"), None)
    case("short-body", "a body shorter than 6 bytes: no reply, frame_errors + 1 (checked before the CRC)") \
        .raw(P.cobs_encode(bytes.fromhex("01 01 01 00 75")) + b"\x00", None)
    case("length-mismatch", "the length field disagrees with the size (CRC right): no reply, frame_errors + 1") \
        .raw(P.cobs_encode(_body(1, 1, C.PING, b"", length=1)) + b"\x00", None)
    case("crc-before-length", "both the CRC and the length field wrong: counted as a CRC error (CRC checked first)") \
        .raw(P.cobs_encode(_body(1, 1, C.PING, b"", length=1)[:-1] + b"\x99") + b"\x00", None)
    long_body = _no_zero_body(0x33, 255)
    assert len(P.cobs_encode(long_body)) == P.MAX_ENCODED == 263
    case("block-263", "263 encoded bytes (the delimiter not counted) is the longest block decoded: answered") \
        .raw(P.cobs_encode(long_body) + b"\x00", S.UNKNOWN_COMMAND, note="command 0x33 with 255 argument bytes")
    case("block-264", "a block over 263 encoded bytes is dropped: no reply, frame_errors + 1") \
        .raw(b"\x01" * 264 + b"\x00", None)
    case("block-1000", "an over-long block counts once, however long").raw(b"\x02" * 1000 + b"\x00", None)
    body254 = _no_zero_body(0x33, 248)
    assert len(body254) == 254 and P.cobs_encode(body254)[-1] != 1
    case("non-canonical-cobs", "the only other COBS form of a body (an FF block, then a final 01 code) is accepted") \
        .raw(P.cobs_encode(body254) + b"\x01\x00", S.UNKNOWN_COMMAND, note="FF block + 01") \
        .raw(P.cobs_encode(body254) + b"\x00", S.UNKNOWN_COMMAND, note="canonical: the same reply")
    case("reply-ignored", "a frame with bit 7 of the command set is a reply, not a request: no reply, not counted") \
        .raw(P.encode_frame(P.Frame(1, C.PING | P.REPLY_BIT, b"\x00")), None) \
        .raw(P.encode_frame(P.Frame(2, 0xFF, b"")), None)

    # --- statuses and their precedence: version, command, length, argument, state, position ---
    case("bad-version", "another version: status 1, no data; the reply carries the device's version 01") \
        .send(C.PING, version=2, expect=S.BAD_VERSION)
    case("bad-version-first", "the version is checked before the command").send(0x33, b"\x01", version=0, expect=S.BAD_VERSION)
    case("unknown-command", "commands 00, 0a..7f: status 2").send(0x00, expect=S.UNKNOWN_COMMAND) \
        .send(0x0A, expect=S.UNKNOWN_COMMAND).send(0x7F, expect=S.UNKNOWN_COMMAND)
    case("command-before-length", "the command is checked before the length").send(0x33, b"\x01\x02", expect=S.UNKNOWN_COMMAND)
    case("bad-length", "arguments of the wrong size: status 3").send(C.PING, b"\x00", expect=S.BAD_LENGTH) \
        .send(C.GET_STATE, b"\x00", expect=S.BAD_LENGTH).send(C.SET_GOALS, bytes(11), expect=S.BAD_LENGTH) \
        .send(C.TORQUE, b"", expect=S.BAD_LENGTH).send(C.SET_LIMITS, bytes(19), expect=S.BAD_LENGTH) \
        .send(C.SET_WATCHDOG, b"\x01", expect=S.BAD_LENGTH)
    case("length-before-argument", "the length is checked before the values").send(
        C.SET_GOALS, _goals([5000] * 5)[:-1], expect=S.BAD_LENGTH)
    case("goal-above-4095", "a goal above 4095 is refused (status 4, nothing changes), not clamped; 4095 is clamped") \
        .send(C.SET_GOALS, _goals([2000, 2000, 2000, 2000, 4096]), expect=S.BAD_ARGUMENT) \
        .send(C.GET_STATE, note="clamp mask unchanged (0)") \
        .send(C.SET_GOALS, _goals([2000, 2000, 2000, 2000, 4095]), note="clamped to 3100: clamp mask 10")
    case("torque-mask-bits", "torque-mask bits at or above n (5) are refused with status 4; nothing changes") \
        .send(C.TORQUE, b"\x20", expect=S.BAD_ARGUMENT).send(C.TORQUE, b"\x9f", expect=S.BAD_ARGUMENT) \
        .send(C.GET_STATE, note="torque still off").send(C.TORQUE, bytes([ALL]))
    case("argument-before-fault", "a bad value wins over a latched fault (status 4, fault bit set: 84)") \
        .send(C.EMERGENCY_STOP).send(C.SET_GOALS, _goals([2000, 2000, 2000, 2000, 4096]), expect=S.BAD_ARGUMENT) \
        .send(C.TORQUE, b"\x20", expect=S.BAD_ARGUMENT)
    case("argument-before-torque", "a bad value wins over torque being on (status 4, not 5)") \
        .send(C.TORQUE, bytes([ALL])).send(C.SET_LIMITS, P.pack_limits([(10, 5)] * 5), expect=S.BAD_ARGUMENT) \
        .send(C.SET_LIMITS, P.pack_limits([(0, 4096)] * 5), expect=S.BAD_ARGUMENT) \
        .send(C.SET_WATCHDOG, P.WATCHDOG.pack(5), expect=S.BAD_ARGUMENT)
    case("torque-is-on", "SET_LIMITS and SET_WATCHDOG 0 under torque on any joint: status 5") \
        .send(C.TORQUE, b"\x01").send(C.SET_LIMITS, _limits(), expect=S.TORQUE_IS_ON) \
        .send(C.SET_WATCHDOG, P.WATCHDOG.pack(0), expect=S.TORQUE_IS_ON).send(C.SET_WATCHDOG, P.WATCHDOG.pack(200))
    case("fault-latched", "under a fault: SET_GOALS and torque-on give 86; torque off, reads and CLEAR_FAULT are "
         "answered 80, and a status 80 (OK, fault bit) carries its data") \
        .send(C.EMERGENCY_STOP, note="80: the bit shows the state after the request") \
        .send(C.SET_GOALS, _goals(START), expect=S.FAULT_IS_LATCHED) \
        .send(C.TORQUE, b"\x01", expect=S.FAULT_IS_LATCHED).send(C.TORQUE, b"\x00") \
        .send(C.GET_STATE).send(C.PING).send(C.GET_LIMITS).send(C.SET_LIMITS, _limits()) \
        .send(C.CLEAR_FAULT, note="00: cleared").send(C.TORQUE, bytes([ALL]))
    case("fault-before-outside-limits", "a latched fault wins over a joint outside its limits (6, not 7)") \
        .send(C.SET_LIMITS, _limits((2000, 3000))).send(C.EMERGENCY_STOP) \
        .send(C.TORQUE, b"\x01", expect=S.FAULT_IS_LATCHED)
    case("outside-limits-no-jump", "torque-on for a joint whose present position is outside its stored limits is "
         "refused (status 7, nothing changes): it neither jumps (1100 -> 2000) nor holds outside its limits") \
        .hand(0, 1100).send(C.SET_LIMITS, _limits((2000, 3000))) \
        .send(C.TORQUE, bytes([ALL]), expect=S.OUTSIDE_LIMITS) \
        .send(C.TORQUE, bytes([ALL & ~1]), note="the other joints may go on") \
        .wait(0.2).send(C.GET_STATE, note="joint 0 still at 1100, torque 1e") \
        .hand(0, 2000).send(C.TORQUE, bytes([ALL]), note="moved inside by hand: torque on, no jump") \
        .wait(0.2).send(C.GET_STATE, note="joint 0 held at 2000")
    case("goals-clamped", "goals up to 4095 outside the stored limits are clamped into them, flagged in the clamp mask") \
        .send(C.SET_LIMITS, P.pack_limits([(1500, 1600), (1700, 1900), (2000, 2200), (2500, 2700), (2000, 2100)])) \
        .send(C.TORQUE, bytes([ALL])).send(C.SET_GOALS, _goals([0, 4095, 0, 4095, 2050], 60000)) \
        .wait(0.4).send(C.GET_STATE, note="at the limits 1500, 1900, 2000, 2700 and at 2050")
    case("goals-stored-torque-off", "SET_GOALS with torque off stores the goals without moving; torque-on then holds "
         "the present position") \
        .send(C.SET_GOALS, _goals([3000] * 5), note="clamp mask 0a: joints 1 and 3 above their stops") \
        .wait(0.2).send(C.TORQUE, bytes([ALL])).wait(0.2).send(C.GET_STATE, note="still at the power-up positions")
    case("max-speed-default", "max speed 0 is the device's default, 2000 count/s: 200 counts in 0.1 s") \
        .send(C.TORQUE, bytes([ALL])).send(C.SET_GOALS, _goals([2500] + START[1:], 0)).wait(0.1).send(C.GET_STATE)
    case("max-speed-given", "max speed 1..65535 count/s caps each joint's speed: 500 count/s, 50 counts in 0.1 s") \
        .send(C.TORQUE, bytes([ALL])).send(C.SET_GOALS, _goals([2500] + START[1:], 500)).wait(0.1).send(C.GET_STATE)
    case("max-speed-not-binding", "with 65535 count/s the first-order response (tau 40 ms) is what limits: "
         "1000 * (1 - exp(-0.1 / 0.04)) = 918 counts in 0.1 s") \
        .send(C.TORQUE, bytes([ALL])).send(C.SET_GOALS, _goals([2500] + START[1:], 65535)).wait(0.1).send(C.GET_STATE)
    case("watchdog-range", "SET_WATCHDOG takes 0 (off, torque off only) or 10..60000 ms") \
        .send(C.SET_WATCHDOG, P.WATCHDOG.pack(9), expect=S.BAD_ARGUMENT).send(C.SET_WATCHDOG, P.WATCHDOG.pack(10)) \
        .send(C.SET_WATCHDOG, P.WATCHDOG.pack(60000)).send(C.SET_WATCHDOG, P.WATCHDOG.pack(60001), expect=S.BAD_ARGUMENT) \
        .send(C.SET_WATCHDOG, P.WATCHDOG.pack(0))
    case("watchdog-power-up", "the power-up period is 500 ms: torque goes off once more than 500 ms passed since the "
         "last request answered OK (not at exactly 500 ms)") \
        .send(C.TORQUE, bytes([ALL])).wait(0.5).send(C.GET_STATE, note="still on; feeds the watchdog") \
        .wait(0.5001).send(C.GET_STATE, note="80: torque off, WATCHDOG latched, watchdog_trips 1")
    case("error-replies-do-not-feed", "requests answered with an error status do not feed the watchdog") \
        .send(C.TORQUE, bytes([ALL])).wait(0.3).send(0x33, expect=S.UNKNOWN_COMMAND) \
        .send(C.PING, version=2, expect=S.BAD_VERSION).wait(0.25).send(C.GET_STATE, note="80: tripped")
    case("ok-replies-feed", "any request answered OK feeds the watchdog (here PING)") \
        .send(C.TORQUE, bytes([ALL])).wait(0.3).send(C.PING).wait(0.3).send(C.GET_STATE, note="still on")
    case("watchdog-period-set", "SET_WATCHDOG 100 ms: trips once more than 100 ms passed") \
        .send(C.SET_WATCHDOG, P.WATCHDOG.pack(100)).send(C.TORQUE, bytes([ALL])).wait(0.1) \
        .send(C.GET_STATE, note="still on").wait(0.1001).send(C.GET_STATE, note="tripped")
    case("watchdog-off", "watchdog 0: no trip however long the host is silent") \
        .send(C.SET_WATCHDOG, P.WATCHDOG.pack(0)).send(C.TORQUE, bytes([ALL])).wait(10.0).send(C.GET_STATE)
    case("emergency-stop", "EMERGENCY_STOP: torque off on every joint, EMERGENCY_STOP latched (reply 80)") \
        .send(C.TORQUE, bytes([ALL])).send(C.EMERGENCY_STOP).send(C.GET_STATE)
    case("idempotent", "repeating a request (same bytes, a reply lost) gives the same result") \
        .send(C.TORQUE, bytes([ALL])).raw(P.encode_frame(P.Frame(1, C.TORQUE, bytes([ALL]))), S.OK) \
        .send(C.GET_STATE)
    return out


# --- running a case -----------------------------------------------------------------------------


def fresh_device() -> tuple[RobotaEmulator, Clock]:
    clock = Clock()
    return RobotaEmulator(EmulatorConfig(), clock=clock), clock


def counters(emu: RobotaEmulator) -> dict:
    c = emu._counters
    return {"crc_errors": c.crc_errors, "frame_errors": c.frame_errors, "command_errors": c.command_errors,
            "watchdog_trips": c.watchdog_trips}


def run_step(emu: RobotaEmulator, clock: Clock, step: dict) -> bytes | None:
    """Apply one step; for a ``send``, return the reply bytes (b"" for none)."""
    if "wait" in step:
        clock.t += step["wait"]
        emu.update()
        return None
    if "hand" in step:
        emu.move_by_hand(*step["hand"])
        return None
    data = step["send"] if isinstance(step["send"], bytes) else bytes.fromhex(step["send"])
    emu.receive(data)
    return emu.output()


def describe(reply: bytes, request: bytes, n_joints: int = 5) -> dict:
    """The reply decoded for the reader: status, fault bit and data."""
    frames = P.Deframer().feed(reply)
    if len(frames) != 1:
        raise AssertionError(f"expected one reply frame, got {len(frames)}")
    f = frames[0]
    code, latched = P.split_status(f.args[0])
    out = {"status": f"{f.args[0]:02x} {S(code).name}" + (" + fault bit" if latched else "")}
    data = f.args[1:]
    if data:
        cmd = f.command & ~P.REPLY_BIT
        if cmd == C.PING:
            i = P.unpack_info(data)
            out["data"] = {"protocol": i.protocol, "firmware": list(i.firmware), "joints": i.n_joints,
                           "device_id": f"{i.device_id:#010x}"}
        elif cmd in (C.GET_STATE, C.SET_GOALS):
            st = P.unpack_state(data, n_joints)
            out["data"] = {"torque_mask": f"{st.torque_mask:02x}", "faults": f"{st.faults:02x}",
                           "clamp_mask": f"{st.clamp_mask:02x}", "positions": list(st.positions),
                           "counters": list(vars(st.counters).values())}
        elif cmd == C.GET_LIMITS:
            out["data"] = {"limits": [list(x) for x in P.unpack_limits(data, n_joints)]}
    return out


def build() -> dict:
    """Run every case on a fresh emulator; raise AssertionError if a reply's status is not the case's."""
    out = []
    for case in cases():
        emu, clock = fresh_device()
        steps = []
        for step in case.steps:
            reply = run_step(emu, clock, step)
            if "send" not in step:
                steps.append(dict(step))
                continue
            entry = {"send": hexs(step["send"]), "reply": hexs(reply)}
            if step["expect"] is None:
                if reply:
                    raise AssertionError(f"{case.name}: expected no reply to {hexs(step['send'])[:60]}, got {hexs(reply)}")
            else:
                entry.update(describe(reply, step["send"]))
                got = int(entry["status"][:2], 16) & 0x7F
                if got != step["expect"]:
                    raise AssertionError(f"{case.name}: expected {step['expect'].name}, got {entry['status']}")
            if step["note"]:
                entry["note"] = step["note"]
            steps.append(entry)
        out.append({"name": case.name, "rule": case.rule, "steps": steps, "counters": counters(emu)})
    return {
        "format": FORMAT, "version": 1,
        "about": "docs/robota_protocol.md, 'Test vectors of the device': each case starts from a device just "
                 "powered up (emulator defaults: watchdog 500 ms, default speed 2000 count/s, tau 40 ms, positions "
                 f"{START}, limits = the mechanical stops {HARD}); 'wait' is seconds passing, 'hand' [joint, raw] "
                 "moves a joint by hand; 'reply' \"\" means no reply; 'counters' are after the last step.",
        "cases": out,
    }


def dumps(data: dict) -> str:
    return json.dumps(data, indent=1) + "\n"


def main(argv=None) -> int:
    path = Path(argv[0]) if argv else VECTORS_FILE
    path.write_text(dumps(build()))
    print(f"wrote {path} ({len(build()['cases'])} cases)")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
