"""The Robota protocol's pure functions: CRC, COBS, frames, and the test vectors of the docs."""

from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from seriate.robota_driver import protocol as P

DOC = (Path(__file__).resolve().parent.parent / "docs" / "robota_protocol.md").read_text()


def h(text: str) -> bytes:
    return bytes.fromhex(text)


INFO = P.DeviceInfo(protocol=1, firmware=(1, 0), n_joints=5, device_id=0x52B07A01)
STATE = P.RawState((2048, 2010, 2100, 1990, 2048), 0x1F, 0, 0, P.Counters())
# (frame, body, wire) exactly as listed in docs/robota_protocol.md, "Test vectors"
VECTORS = [
    (P.Frame(1, P.Command.PING), "01 01 01 00 75 f6", "04 01 01 01 03 75 f6 00"),
    (P.Frame(1, P.Command.PING | P.REPLY_BIT, b"\x00" + P.pack_info(INFO)),
     "01 01 81 09 00 01 01 00 05 01 7a b0 52 d5 cb", "05 01 01 81 09 03 01 01 08 05 01 7a b0 52 d5 cb 00"),
    (P.Frame(0x2A, P.Command.SET_GOALS, P.pack_goals([2048, 2010, 2100, 1990, 2048], 1304)),
     "01 2a 03 0c 18 05 00 08 da 07 34 08 c6 07 00 08 83 3f",
     "07 01 2a 03 0c 18 05 08 08 da 07 34 08 c6 07 04 08 83 3f 00"),
    (P.Frame(0x2A, P.Command.SET_GOALS | P.REPLY_BIT, b"\x00" + P.pack_state(STATE)),
     "01 2a 83 16 00 1f 00 00 00 08 da 07 34 08 c6 07 00 08 00 00 00 00 00 00 00 00 c6 b8",
     "05 01 2a 83 16 02 1f 01 01 08 08 da 07 34 08 c6 07 02 08 01 01 01 01 01 01 01 03 c6 b8 00"),
    (P.Frame(3, P.Command.TORQUE, b"\x1f"), "01 03 04 01 1f ae 2c", "08 01 03 04 01 1f ae 2c 00"),
    (P.Frame(3, P.Command.TORQUE | P.REPLY_BIT, bytes([P.status_byte(P.Status.FAULT_IS_LATCHED, True)])),
     "01 03 84 01 86 64 05", "08 01 03 84 01 86 64 05 00"),
    (P.Frame(4, P.Command.SET_WATCHDOG, P.WATCHDOG.pack(200)), "01 04 07 02 c8 00 06 62", "06 01 04 07 02 c8 03 06 62 00"),
    (P.Frame(0, P.Command.EMERGENCY_STOP), "01 00 09 00 ec 48", "02 01 02 09 03 ec 48 00"),
    (P.Frame(5, P.Command.SET_LIMITS, P.pack_limits([(720, 3380), (820, 3280), (780, 3330), (840, 3260), (720, 3380)])),
     "01 05 06 14 d0 02 34 0d 34 03 d0 0c 0c 03 02 0d 48 03 bc 0c d0 02 34 0d 4b 56",
     "1b 01 05 06 14 d0 02 34 0d 34 03 d0 0c 0c 03 02 0d 48 03 bc 0c d0 02 34 0d 4b 56 00"),
]


def test_crc_check_value():
    assert P.crc16_ccitt_false(b"123456789") == 0x29B1
    assert "0x29B1" in DOC


@pytest.mark.parametrize(
    "raw, encoded",
    [
        (b"", b"\x01"),
        (b"\x00", b"\x01\x01"),
        (b"\x00\x00", b"\x01\x01\x01"),
        (b"\x11\x22\x00\x33", b"\x03\x11\x22\x02\x33"),
        (b"\x11\x00\x00\x00", b"\x02\x11\x01\x01\x01"),
        (bytes(range(1, 255)), b"\xff" + bytes(range(1, 255))),
        (bytes(range(0, 255)), b"\x01\xff" + bytes(range(1, 255))),
        (bytes(range(1, 256)), b"\xff" + bytes(range(1, 255)) + b"\x02\xff"),
    ],
)
def test_cobs_vectors(raw, encoded):
    assert P.cobs_encode(raw) == encoded
    assert P.cobs_decode(encoded) == raw


@pytest.mark.parametrize("frame, body, wire", VECTORS)
def test_documented_vectors(frame, body, wire):
    assert body in DOC and wire in DOC  # the page and the code agree
    assert P.encode_body(frame) == h(body)
    assert P.encode_frame(frame) == h(wire)
    assert P.decode_frame(h(wire)[:-1]) == frame
    assert P.Deframer().feed(h(wire)) == [frame]


def test_decoded_vector_contents():
    reply = P.decode_frame(h(VECTORS[1][2])[:-1])
    assert reply.is_reply and P.split_status(reply.args[0]) == (0, False)
    assert P.unpack_info(reply.args[1:]) == INFO
    state = P.unpack_state(P.decode_frame(h(VECTORS[3][2])[:-1]).args[1:], 5)
    assert state == STATE and P.state_size(5) == 21 and "= 21 bytes" in DOC
    assert P.split_status(P.decode_frame(h(VECTORS[5][2])[:-1]).args[0]) == (P.Status.FAULT_IS_LATCHED, True)
    assert P.unpack_goals(P.decode_frame(h(VECTORS[2][2])[:-1]).args, 5) == (1304, (2048, 2010, 2100, 1990, 2048))


@settings(max_examples=300, deadline=None)
@given(st.binary(max_size=600))
def test_cobs_roundtrip(data):
    enc = P.cobs_encode(data)
    assert 0 not in enc
    assert len(enc) <= len(data) + len(data) // 254 + 1
    assert P.cobs_decode(enc) == data


@settings(max_examples=300, deadline=None)
@given(st.integers(0, 255), st.integers(0, 255), st.binary(max_size=P.MAX_ARGS))
def test_frame_roundtrip(seq, command, args):
    f = P.Frame(seq, command, args)
    wire = P.encode_frame(f)
    assert len(wire) <= P.MAX_ENCODED + 1 and wire.count(0) == 1
    assert P.decode_frame(wire[:-1]) == f


def test_malformed_blocks_are_named():
    good = P.encode_frame(P.Frame(9, P.Command.GET_STATE))[:-1]
    with pytest.raises(P.CrcError):
        P.decode_body(P.encode_body(P.Frame(9, 2))[:-1] + b"\x00")
    with pytest.raises(P.FrameError, match="shorter"):
        P.decode_frame(P.cobs_encode(b"\x01\x02\x03"))
    with pytest.raises(P.FrameError, match="COBS"):
        P.decode_frame(b"\x09" + good[1:])
    body = bytearray(P.encode_body(P.Frame(9, 2, b"ab")))
    body[3] = 1  # length field says 1, there are 2
    body[-2:] = P.CRC.pack(P.crc16_ccitt_false(bytes(body[:-2])))
    with pytest.raises(P.FrameError, match="length field"):
        P.decode_body(bytes(body))
    with pytest.raises(ValueError):
        P.encode_body(P.Frame(0, 1, bytes(256)))


def test_deframer_resynchronises_after_noise():
    frames = [P.Frame(i, P.Command.GET_STATE) for i in range(3)]
    wire = [P.encode_frame(f) for f in frames]
    d = P.Deframer()
    stream = b"\x13\x37\xff" + wire[0] + b"garbage\x00" + b"\x00\x00" + wire[1] + bytes(400) + b"\x05" * 700 + b"\x00" + wire[2]
    got = []
    for i in range(0, len(stream), 7):  # bytes arrive in small pieces
        got += d.feed(stream[i : i + 7])
    assert frames[0] not in got  # merged with the leading noise: rejected, not misread
    assert got == frames[1:]
    assert d.crc_errors + d.frame_errors == 3  # noise+frame 0, "garbage", the 700-byte block


def test_deframer_drops_overlong_block_without_keeping_it():
    d = P.Deframer()
    assert d.feed(b"\x07" * 10_000) == []
    assert len(d._buf) == 0
    f = P.Frame(1, 1)
    assert d.feed(b"\x00" + P.encode_frame(f)) == [f]
    assert d.frame_errors == 1
