"""A client written from docs/robota_protocol.md alone (no import of seriate's protocol code)
drives the emulator over a real pseudo-terminal, and re-encodes the requests of the device's
vectors: if the page leaves out something a client needs, this file is where it shows."""

import json
import os
import select
import struct
import time
from pathlib import Path

from seriate.robota_driver.emulator import RobotaEmulator
from seriate.robota_driver.pty_server import PtyServer

REPO = Path(__file__).resolve().parent.parent
VECTORS = json.loads((REPO / "docs" / "robota_vectors.json").read_text())


# --- from "Framing": CRC-16/CCITT-FALSE, bit by bit, and COBS as the page describes it ---------

def crc(data: bytes) -> int:
    c = 0xFFFF
    for b in data:
        c ^= b << 8
        for _ in range(8):
            c = ((c << 1) ^ 0x1021) & 0xFFFF if c & 0x8000 else (c << 1) & 0xFFFF
    return c


def cobs(body: bytes) -> bytes:
    """Blocks of a code k and k - 1 non-zero bytes; a code below FF implies a 00 after (not at the
    end); canonical: no final 01 after an FF block that ends the body."""
    out, run = bytearray(), bytearray()
    for i, b in enumerate(body):
        if b == 0:
            out += bytes([len(run) + 1]) + run
            run.clear()
        else:
            run.append(b)
            if len(run) == 254:
                out += b"\xff" + run
                run.clear()
                if i == len(body) - 1:
                    return bytes(out)
    return bytes(out + bytes([len(run) + 1]) + run)


def uncobs(block: bytes) -> bytes:
    out, i = bytearray(), 0
    while i < len(block):
        k = block[i]
        assert k != 0 and i + k <= len(block)
        out += block[i + 1:i + k]
        i += k
        if k < 0xFF and i < len(block):
            out.append(0)
    return bytes(out)


def frame(version: int, seq: int, command: int, args: bytes = b"") -> bytes:
    head = bytes([version, seq, command, len(args)]) + args
    return cobs(head + struct.pack("<H", crc(head))) + b"\x00"


def parse(block: bytes):
    body = uncobs(block)
    assert len(body) >= 6 and struct.unpack("<H", body[-2:])[0] == crc(body[:-2]) and body[3] == len(body) - 6
    return body[0], body[1], body[2], body[4:-2]


class Client:
    """One request, one reply, matched by sequence number (the page's "Replies and status")."""

    def __init__(self, path: str) -> None:
        self.fd = os.open(path, os.O_RDWR | os.O_NOCTTY)
        self.seq = 0
        self.buf = b""

    def request(self, command: int, args: bytes = b"", timeout: float = 0.5):
        self.seq = (self.seq + 1) & 0xFF
        os.write(self.fd, b"\x00" + frame(1, self.seq, command, args))
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if select.select([self.fd], [], [], 0.01)[0]:
                self.buf += os.read(self.fd, 4096)
            while b"\x00" in self.buf:
                block, self.buf = self.buf.split(b"\x00", 1)
                if not block:
                    continue
                version, seq, cmd, args_ = parse(block)
                if seq == self.seq and cmd == command | 0x80:
                    assert version == 1
                    status = args_[0]
                    return status & 0x7F, bool(status & 0x80), args_[1:]
        raise TimeoutError(f"no reply to command {command:#04x}")

    def state(self):
        code, _, data = self.request(0x02)
        assert code == 0 and len(data) == 3 + 2 * 5 + 8  # "= 21 bytes"
        torque, faults, clamp = data[:3]
        positions = struct.unpack("<5H", data[3:13])
        counters = struct.unpack("<4H", data[13:21])
        return torque, faults, clamp, positions, counters

    def close(self):
        os.close(self.fd)


def test_cobs_of_the_page():
    # "COBS alone" on the page
    assert cobs(b"\x00") == bytes.fromhex("01 01")
    assert cobs(bytes.fromhex("11 22 00 33")) == bytes.fromhex("03 11 22 02 33")
    assert cobs(bytes.fromhex("11 00 00 00")) == bytes.fromhex("02 11 01 01 01")
    assert cobs(bytes(range(1, 255))) == b"\xff" + bytes(range(1, 255))
    assert cobs(bytes(range(1, 256))) == b"\xff" + bytes(range(1, 255)) + b"\x02\xff"
    assert crc(b"123456789") == 0x29B1


def test_vector_requests_are_what_a_spec_client_sends():
    """Every valid request in the vectors is the canonical frame of its decoded fields."""
    checked = 0
    for case in VECTORS["cases"]:
        for step in case["steps"]:
            wire = bytes.fromhex(step.get("send", ""))
            for block in wire.split(b"\x00")[:-1]:
                if not block or len(block) > 263:
                    continue
                try:
                    version, seq, command, args = parse(block)
                except AssertionError:
                    continue  # the cases of blocks that are not frames
                if "non-canonical" in case["name"] and block.endswith(b"\x01") and len(block) == 256:
                    assert frame(version, seq, command, args) == block[:-1] + b"\x00"
                    continue
                assert frame(version, seq, command, args) == block + b"\x00", case["name"]
                checked += 1
    assert checked > 80


def test_a_spec_client_drives_the_emulator():
    with PtyServer(RobotaEmulator()) as srv:
        c = Client(srv.path)
        try:
            code, latched, info = c.request(0x01)  # PING
            assert (code, latched) == (0, False)
            protocol, major, minor, joints, device_id = struct.unpack("<BBBBI", info)
            assert (protocol, joints, device_id) == (1, 5, 0x52B07A01)
            limits = [(1120, 3510), (720, 1980), (1070, 3130), (1170, 2740), (1020, 3080)]
            assert c.request(0x06, struct.pack("<10H", *[v for p in limits for v in p]))[0] == 0  # SET_LIMITS
            assert c.request(0x07, struct.pack("<H", 200))[0] == 0  # SET_WATCHDOG 200 ms
            _, _, _, start, _ = c.state()
            assert c.request(0x04, b"\x1f")[0] == 0  # TORQUE on: no jump
            goal = [2000, 1500, 2000, 2000, 2000]
            for _ in range(60):  # stream goals at ~100 Hz for 0.6 s (feeds the 200 ms watchdog)
                code, _, data = c.request(0x03, struct.pack("<H5H", 0, *goal))
                assert code == 0 and len(data) == 21
                time.sleep(0.01)
            torque, faults, clamp, positions, counters = c.state()
            assert torque == 0x1F and faults == 0 and clamp == 0
            assert max(abs(p - g) for p, g in zip(positions, goal)) <= 1
            assert counters == (0, 0, 0, 0)
            # a goal above the stored maximum is clamped and flagged; one above 4095 refused
            code, _, data = c.request(0x03, struct.pack("<H5H", 0, 3600, *goal[1:]))
            assert code == 0 and data[2] == 0x01
            assert c.request(0x03, struct.pack("<H5H", 0, 4096, *goal[1:]))[0] == 4
            assert c.request(0x09)[:2] == (0, True)  # EMERGENCY_STOP: answered 80
            assert c.request(0x03, struct.pack("<H5H", 0, *goal))[:2] == (6, True)
            torque, faults, *_rest, counters = c.state()
            assert (torque, faults) == (0, 0x02) and counters[2] == 2  # two requests answered with an error
            assert c.request(0x08)[:2] == (0, False)  # CLEAR_FAULT
        finally:
            c.close()
