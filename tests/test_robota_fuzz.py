"""Fuzzing the device's request parser and the driver's reply parser with broken frames.

No crash, no corrupted frame accepted, and the stream is in step again at the next valid frame.
Hypothesis explores the structured cases; a seeded numpy loop pushes 100,000 frames through each
parser.
"""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from seriate.robota_driver import protocol as P
from seriate.robota_driver.config import EmulatorConfig
from seriate.robota_driver.emulator import RobotaEmulator

N_BULK = 100_000

frames = st.builds(
    P.Frame,
    seq=st.integers(0, 255),
    command=st.integers(0, 255),
    args=st.binary(max_size=64),
)


def flip(body: bytes, bits) -> bytes:
    b = bytearray(body)
    for bit in bits:
        b[bit // 8] ^= 1 << (bit % 8)
    return bytes(b)


@settings(max_examples=400, deadline=None)
@given(frames, st.data())
def test_any_1_to_3_bit_error_in_a_frame_is_rejected(frame, data):
    body = P.encode_body(frame)
    bits = data.draw(st.lists(st.integers(0, 8 * len(body) - 1), min_size=1, max_size=3, unique=True))
    bad = flip(body, bits)
    d = P.Deframer()
    assert d.feed(P.cobs_encode(bad) + b"\x00") == []  # CRC-16 has Hamming distance 4 here
    assert d.feed(P.encode_frame(frame)) == [frame]


@settings(max_examples=400, deadline=None)
@given(st.binary(max_size=400), frames, st.lists(st.integers(1, 50), max_size=20))
def test_resynchronises_after_any_noise_whatever_the_chunking(noise, frame, cuts):
    stream = noise + b"\x00" + P.encode_frame(frame)
    whole = P.Deframer().feed(stream)
    assert whole[-1] == frame
    d, got, i = P.Deframer(), [], 0
    for c in cuts:
        got += d.feed(stream[i : i + c])
        i += c
    got += d.feed(stream[i:])
    assert got == whole


@settings(max_examples=300, deadline=None)
@given(frames, st.integers(0, 30))
def test_truncated_frame_is_rejected(frame, cut):
    wire = P.encode_frame(frame)[:-1]
    cut = min(cut, len(wire) - 1)
    d = P.Deframer()
    assert d.feed(wire[: len(wire) - 1 - cut] + b"\x00") == []


@settings(max_examples=300, deadline=None)
@given(st.binary(max_size=64), st.integers(1, 8))
def test_reply_unpackers_never_crash(data, n):
    for unpack in (lambda: P.unpack_state(data, n), lambda: P.unpack_info(data), lambda: P.unpack_limits(data, n)):
        try:
            unpack()
        except P.FrameError:
            pass


def _broken(rng, wire: bytes) -> tuple[bytes, bool]:
    """A damaged copy of one wire frame (without delimiter) and whether it is a bit flip of the body."""
    kind = rng.integers(4)
    if kind == 0:  # random bytes
        return rng.integers(0, 256, rng.integers(1, 60), dtype=np.uint8).tobytes(), False
    if kind == 1:  # truncated
        return wire[: rng.integers(0, len(wire))], False
    if kind == 2:  # 1..3 bits flipped on the line (COBS code bytes included)
        b = np.frombuffer(wire, dtype=np.uint8).copy()
        for i in rng.choice(len(wire), rng.integers(1, 4), replace=False):
            b[i] ^= np.uint8(1 << rng.integers(8))
        return b.tobytes(), False
    body = P.decode_frame(wire)  # kind 3: bits flipped in the body, then stuffed again
    raw = P.encode_body(body)
    bits = rng.choice(8 * len(raw), rng.integers(1, 4), replace=False)
    return P.cobs_encode(flip(raw, bits)), True


def test_bulk_device_parser_100k():
    rng = np.random.default_rng(2024)
    t = [0.0]
    emu = RobotaEmulator(EmulatorConfig(watchdog_period=0.0), clock=lambda: t[0])
    templates = [P.encode_frame(P.Frame(s, c, a))[:-1] for s, c, a in [
        (1, P.Command.GET_STATE, b""), (2, P.Command.SET_GOALS, P.pack_goals([2000] * 5, 100)),
        (3, P.Command.PING, b""), (4, P.Command.SET_WATCHDOG, P.WATCHDOG.pack(0)), (5, P.Command.TORQUE, b"\x00")]]
    accepted_corrupt = 0
    expected_errors = 0
    for k in range(N_BULK):
        wire = templates[k % len(templates)]
        bad, _ = _broken(rng, wire)
        before = emu.requests
        emu.receive(bad + b"\x00")
        got = P.Deframer().feed(emu.output())
        if emu.requests != before:  # the damaged block was taken for a request
            if bad != wire:
                accepted_corrupt += 1
        else:
            assert got == []  # nothing answered
            expected_errors += sum(1 for block in bad.split(b"\x00") if block)  # a flip can make a 00
        if k % 97 == 0:  # every so often, a valid request right after: answered
            emu.receive(P.encode_frame(P.Frame(k & 0xFF, P.Command.PING)))
            reply = P.Deframer().feed(emu.output())
            assert [f.seq for f in reply] == [k & 0xFF]
    assert accepted_corrupt == 0
    c = emu._counters
    assert c.crc_errors + c.frame_errors == expected_errors


def test_bulk_reply_parser_100k():
    rng = np.random.default_rng(7)
    state = P.RawState((2048, 2010, 2100, 1990, 2048), 0x1F, 0, 0, P.Counters(1, 2, 3, 4))
    replies = [P.encode_frame(P.Frame(s, c | P.REPLY_BIT, a))[:-1] for s, c, a in [
        (9, P.Command.GET_STATE, b"\x00" + P.pack_state(state)),
        (10, P.Command.PING, b"\x00" + P.pack_info(P.DeviceInfo(1, (1, 0), 5, 0x52B07A01))),
        (11, P.Command.TORQUE, b"\x86"), (12, P.Command.GET_LIMITS, b"\x00" + P.pack_limits([(1, 2)] * 5))]]
    d = P.Deframer()
    accepted_corrupt = 0
    stream = bytearray()
    for k in range(N_BULK):
        wire = replies[k % len(replies)]
        bad, _ = _broken(rng, wire)
        stream += bad + b"\x00"
        if k % 10 == 9:  # a burst of ten damaged replies, then a good one: that one comes through
            good = replies[(k // 10) % len(replies)]
            stream += good + b"\x00"
            got = d.feed(bytes(stream))
            stream.clear()
            assert got and got[-1] == P.decode_frame(good)
            for f in got[:-1]:
                if P.encode_frame(f)[:-1] not in replies:
                    accepted_corrupt += 1
                else:  # intact after all (a flip that cancelled, a "truncation" of nothing)
                    assert f in [P.decode_frame(r) for r in replies]
            for f in got:  # the driver's unpacking of what passed never crashes
                try:
                    if f.command == P.Command.GET_STATE | P.REPLY_BIT:
                        P.unpack_state(f.args[1:], 5)
                    elif f.command == P.Command.PING | P.REPLY_BIT:
                        P.unpack_info(f.args[1:])
                except P.FrameError:
                    pass
    assert accepted_corrupt == 0
    assert d.crc_errors + d.frame_errors > 0.9 * N_BULK
