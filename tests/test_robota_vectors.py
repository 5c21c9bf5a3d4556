"""The device's test vectors (docs/robota_vectors.json): request bytes -> reply bytes and counters.

The file is the specification's table of the device's behaviour, one case per rule of
docs/robota_protocol.md. Replayed here against the emulator: in process with a hand-held clock
(every case), and over a real pseudo-terminal (every case that needs no clock).
"""

import json
import os
import select
import time
from pathlib import Path

import pytest

from seriate.robota_driver import vectors as V
from seriate.robota_driver.emulator import RobotaEmulator
from seriate.robota_driver.pty_server import PtyServer

REPO = Path(__file__).resolve().parent.parent
DATA = json.loads((REPO / "docs" / "robota_vectors.json").read_text())
DOC = (REPO / "docs" / "robota_protocol.md").read_text()
CASES = {c["name"]: c for c in DATA["cases"]}


def test_file_is_what_the_cases_give():
    """The data file is current (regenerate with python -m seriate.robota_driver.vectors)."""
    assert V.dumps(V.build()) == (REPO / "docs" / "robota_vectors.json").read_text()


@pytest.mark.parametrize("name", list(CASES))
def test_replay_in_process(name):
    case = CASES[name]
    emu, clock = V.fresh_device()
    for step in case["steps"]:
        reply = V.run_step(emu, clock, step)
        if "send" in step:
            assert reply.hex(" ") == step["reply"], (name, step.get("note"))
    assert V.counters(emu) == case["counters"]


def _read_reply(fd, expected: int, timeout=0.5) -> bytes:
    out = b""
    deadline = time.monotonic() + timeout
    while len(out) < expected and time.monotonic() < deadline:
        ready, _, _ = select.select([fd], [], [], 0.01)
        if ready:
            out += os.read(fd, 4096)
    if not expected:  # no reply due: make sure none comes
        ready, _, _ = select.select([fd], [], [], 0.03)
        if ready:
            out += os.read(fd, 4096)
    return out


def test_replay_over_a_pty():
    """The cases that need no clock, byte for byte through a real pseudo-terminal."""
    timeless = [c for c in DATA["cases"] if not any("wait" in s for s in c["steps"])]
    assert len(timeless) >= 25
    for case in timeless:
        with PtyServer(RobotaEmulator()) as srv:
            fd = os.open(srv.path, os.O_RDWR | os.O_NOCTTY)
            try:
                for step in case["steps"]:
                    if "hand" in step:
                        srv.emulator.move_by_hand(*step["hand"])
                        continue
                    os.write(fd, bytes.fromhex(step["send"]))
                    want = bytes.fromhex(step["reply"])
                    assert _read_reply(fd, len(want)) == want, (case["name"], step.get("note"))
                assert V.counters(srv.emulator) == case["counters"], case["name"]
            finally:
                os.close(fd)


def test_every_case_is_in_the_docs():
    for name in CASES:
        assert f"`{name}`" in DOC, name
    assert "docs/robota_vectors.json" in DOC


def _data(case, i):
    return [s for s in CASES[case]["steps"] if "send" in s][i].get("data", {})


def test_the_decisions_of_the_spec():
    """Spot checks of what the file says, against the rules as written in the docs."""
    # frames with bit 7 set are not requests: no reply and no counter (counters are for requests)
    assert all(s["reply"] == "" for s in CASES["reply-ignored"]["steps"])
    assert set(CASES["reply-ignored"]["counters"].values()) == {0}
    # one precedence: version, command, length, argument, state, position
    statuses = {name: [s.get("status", "")[:2] for s in c["steps"] if "send" in s] for name, c in CASES.items()}
    assert statuses["argument-before-fault"] == ["80", "84", "84"]  # was 86 for the goal above 4095
    assert statuses["argument-before-torque"] == ["00", "04", "04", "04"]  # was 05 for the bad range
    assert statuses["fault-before-outside-limits"][-1] == "86"
    # no jump at torque-on: refused while a joint is outside its limits; held where it is once inside
    assert statuses["outside-limits-no-jump"][1:3] == ["07", "00"]
    assert _data("outside-limits-no-jump", 3)["positions"][0] == 1100
    assert _data("outside-limits-no-jump", 5)["positions"][0] == 2000
    # BAD_VERSION replies carry the device's version (01) and only the status byte
    reply = bytes.fromhex(CASES["bad-version"]["steps"][0]["reply"])
    assert len(reply) == 9  # COBS code, the 7-byte body (version, seq, command, length 1, status, CRC), 00
    from seriate.robota_driver import protocol as P

    (f,) = P.Deframer().feed(reply)
    assert f.version == 1 and f.args == b"\x01"
    # the default speed is 2000 count/s; the power-up watchdog trips after more than 500 ms
    assert _data("max-speed-default", 2)["positions"][0] == 1500 + 200
    assert _data("watchdog-power-up", 1)["torque_mask"] == "1f" and _data("watchdog-power-up", 2)["faults"] == "01"
    assert CASES["error-replies-do-not-feed"]["counters"]["watchdog_trips"] == 1
    assert CASES["ok-replies-feed"]["counters"]["watchdog_trips"] == 0
