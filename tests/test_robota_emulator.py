"""The device emulator on its own, driven frame by frame with a hand-held clock."""

import math

import numpy as np
import pytest

from seriate.robota_driver import protocol as P
from seriate.robota_driver.config import EmulatorConfig
from seriate.robota_driver.emulator import ROBOTA_SERVOS, RobotaEmulator


class Clock:
    def __init__(self):
        self.t = 100.0

    def __call__(self):
        return self.t


@pytest.fixture
def dev():
    clock = Clock()
    emu = RobotaEmulator(EmulatorConfig(watchdog_period=0.1), clock=clock)
    emu.test_clock = clock
    return emu


_seq = [0]


def request(emu, command, args=b"", version=P.PROTOCOL_VERSION):
    _seq[0] = (_seq[0] + 1) & 0xFF
    emu.receive(P.encode_frame(P.Frame(_seq[0], int(command), args, version)))
    frames = P.Deframer().feed(emu.output())
    assert len(frames) == 1
    f = frames[0]
    assert f.seq == _seq[0] and f.command == int(command) | P.REPLY_BIT
    status, latched = P.split_status(f.args[0])
    return status, latched, f.args[1:]


def state(emu):
    status, _, data = request(emu, P.Command.GET_STATE)
    assert status == P.Status.OK
    return P.unpack_state(data, 5)


def test_ping_reports_identity(dev):
    status, latched, data = request(dev, P.Command.PING)
    assert (status, latched) == (P.Status.OK, False)
    assert P.unpack_info(data) == P.DeviceInfo(1, (1, 0), 5, 0x52B07A01)


def test_errors_are_numbered_and_counted(dev):
    assert request(dev, 0x33)[0] == P.Status.UNKNOWN_COMMAND
    assert request(dev, P.Command.PING, b"x")[0] == P.Status.BAD_LENGTH
    assert request(dev, P.Command.PING, version=2)[0] == P.Status.BAD_VERSION
    assert request(dev, P.Command.TORQUE, b"\x20")[0] == P.Status.BAD_ARGUMENT  # joint 6
    assert request(dev, P.Command.SET_GOALS, P.pack_goals([5000] * 5, 0))[0] == P.Status.BAD_ARGUMENT
    assert request(dev, P.Command.SET_WATCHDOG, P.WATCHDOG.pack(3))[0] == P.Status.BAD_ARGUMENT
    assert request(dev, P.Command.SET_LIMITS, P.pack_limits([(10, 5)] * 5))[0] == P.Status.BAD_ARGUMENT
    assert state(dev).counters.command_errors == 7
    bad_crc = bytearray(P.encode_frame(P.Frame(1, P.Command.PING)))
    bad_crc[-2] ^= 0x10
    dev.receive(bytes(bad_crc) + b"\x01\x02\x00")  # bad CRC, then bad COBS
    assert dev.output() == b""  # a bad frame gets no answer
    c = state(dev).counters
    assert (c.crc_errors, c.frame_errors) == (1, 1)


def test_first_order_response_and_speed_cap(dev):
    s0 = np.array(state(dev).positions, dtype=float)
    assert request(dev, P.Command.TORQUE, b"\x1f")[0] == P.Status.OK
    goal = s0 + 100
    request(dev, P.Command.SET_GOALS, P.pack_goals(goal.astype(int).tolist(), 60000))  # speed cap not binding
    tau = dev.config.tau
    for t in (0.02, 0.05, 0.1):
        dev.test_clock.t += t - (dev.test_clock.t - 100.0)
        x = dev.positions()
        expect = s0 + 100 * (1 - math.exp(-t / tau))
        np.testing.assert_allclose(x, expect, atol=1.0)  # first order, dx/dt = (g - x) / tau
        dev.receive(P.encode_frame(P.Frame(0, P.Command.GET_STATE)))
        dev.output()
    # a slow speed cap: 200 count/s for 0.1 s moves 20 counts
    x0 = dev.positions()
    request(dev, P.Command.SET_GOALS, P.pack_goals((x0 - 500).astype(int).tolist(), 200))
    dev.test_clock.t += 0.1
    np.testing.assert_allclose(dev.positions() - x0, -20.0, atol=0.5)


def test_limits_enforced_on_device(dev):
    lim = [(1500, 1600), (1700, 1900), (2000, 2200), (2500, 2700), (2000, 2100)]
    assert request(dev, P.Command.SET_LIMITS, P.pack_limits(lim))[0] == P.Status.OK
    assert P.unpack_limits(request(dev, P.Command.GET_LIMITS)[2], 5) == tuple(lim)
    request(dev, P.Command.TORQUE, b"\x1f")
    assert request(dev, P.Command.SET_LIMITS, P.pack_limits(lim))[0] == P.Status.TORQUE_IS_ON
    status, _, data = request(dev, P.Command.SET_GOALS, P.pack_goals([0, 4095, 0, 4095, 0], 0))
    assert status == P.Status.OK and P.unpack_state(data, 5).clamp_mask == 0x1F
    for _ in range(50):
        dev.test_clock.t += 0.02
        x = dev.positions()
        assert all(lo <= xi <= hi for xi, (lo, hi) in zip(x, lim))
        dev.receive(P.encode_frame(P.Frame(0, P.Command.GET_STATE)))  # keep the watchdog fed
        dev.output()
    np.testing.assert_allclose(x, [1500, 1900, 2000, 2700, 2000], atol=1)


def test_torque_on_holds_present_position(dev):
    dev.move_by_hand(0, 2500.0)
    request(dev, P.Command.SET_GOALS, P.pack_goals([3000] * 5, 0))  # stale goals, torque off
    request(dev, P.Command.TORQUE, b"\x1f")
    dev.test_clock.t += 0.05
    assert dev.positions()[0] == pytest.approx(2500.0)
    assert dev.move_by_hand(0, 1200.0) == pytest.approx(2500.0)  # a servo under torque holds
    assert dev.move_by_hand(1, 0.0) == pytest.approx(dev.positions()[1])


def test_hand_moves_stop_at_mechanical_stops(dev):
    for j, spec in enumerate(ROBOTA_SERVOS):
        assert dev.move_by_hand(j, -1e6) == spec.hard_min
        assert dev.move_by_hand(j, 1e6) == spec.hard_max


def test_watchdog_latches_and_refuses_until_cleared(dev):
    request(dev, P.Command.TORQUE, b"\x1f")
    dev.test_clock.t += 0.09
    dev.update()
    assert dev.torque_mask == 0x1F
    dev.test_clock.t += 0.02  # 0.11 s since the last request
    dev.update()
    assert dev.torque_mask == 0 and dev.faults == P.Fault.WATCHDOG
    status, latched, _ = request(dev, P.Command.SET_GOALS, P.pack_goals([2000] * 5, 0))
    assert (status, latched) == (P.Status.FAULT_IS_LATCHED, True)
    assert request(dev, P.Command.TORQUE, b"\x01")[0] == P.Status.FAULT_IS_LATCHED
    assert request(dev, P.Command.TORQUE, b"\x00")[0] == P.Status.OK  # torque off is always allowed
    assert state(dev).counters.watchdog_trips == 1
    assert request(dev, P.Command.CLEAR_FAULT)[:2] == (P.Status.OK, False)
    assert request(dev, P.Command.TORQUE, b"\x1f")[0] == P.Status.OK


def test_watchdog_cannot_be_disabled_under_torque(dev):
    request(dev, P.Command.TORQUE, b"\x01")
    assert request(dev, P.Command.SET_WATCHDOG, P.WATCHDOG.pack(0))[0] == P.Status.TORQUE_IS_ON
    request(dev, P.Command.TORQUE, b"\x00")
    assert request(dev, P.Command.SET_WATCHDOG, P.WATCHDOG.pack(0))[0] == P.Status.OK
    request(dev, P.Command.TORQUE, b"\x1f")
    dev.test_clock.t += 10.0
    dev.update()
    assert dev.torque_mask == 0x1F  # watchdog off: no trip


def test_emergency_stop_latches(dev):
    request(dev, P.Command.TORQUE, b"\x1f")
    status, latched, _ = request(dev, P.Command.EMERGENCY_STOP)
    assert status == P.Status.OK and latched
    assert dev.torque_mask == 0 and dev.faults == P.Fault.EMERGENCY_STOP
    assert request(dev, P.Command.TORQUE, b"\x1f")[0] == P.Status.FAULT_IS_LATCHED


def test_fault_injection(dev):
    dev.inject.drop = 1
    dev.receive(P.encode_frame(P.Frame(1, P.Command.PING)))
    assert dev.output() == b""
    dev.inject.corrupt = 1
    dev.receive(P.encode_frame(P.Frame(2, P.Command.PING)))
    d = P.Deframer()
    assert d.feed(dev.output()) == [] and d.crc_errors + d.frame_errors >= 1
    dev.inject.delay, dev.inject.delay_count = 0.05, 1
    dev.receive(P.encode_frame(P.Frame(3, P.Command.PING)))
    assert dev.output() == b"" and dev.next_due() == pytest.approx(dev.test_clock.t + 0.05)
    dev.test_clock.t += 0.05
    assert [f.seq for f in P.Deframer().feed(dev.output())] == [3]
    dev.unplug()
    dev.receive(P.encode_frame(P.Frame(4, P.Command.PING)))
    assert dev.output() == b""


def test_replies_are_not_requests(dev):
    """Bit 7 set: not answered, and not counted (command_errors counts requests answered with an error)."""
    for command in (P.Command.PING | P.REPLY_BIT, P.Command.TORQUE | P.REPLY_BIT, 0xFF):
        dev.receive(P.encode_frame(P.Frame(1, command, b"\x00")))
        assert dev.output() == b""
    assert dev.requests == 0 and state(dev).counters == P.Counters(0, 0, 0, 0)
    assert request(dev, 0x7F)[0] == P.Status.UNKNOWN_COMMAND  # the highest command byte that is a request
    assert state(dev).counters.command_errors == 1


def test_one_precedence_of_statuses(dev):
    """version, command, length, argument, state (fault, torque), position: the first failing wins."""
    goal_4096 = P.pack_goals([2000, 2000, 2000, 2000, 4096], 0)
    assert request(dev, P.Command.SET_GOALS, goal_4096, version=3)[0] == P.Status.BAD_VERSION
    assert request(dev, P.Command.SET_GOALS, goal_4096[:-1])[0] == P.Status.BAD_LENGTH
    request(dev, P.Command.TORQUE, b"\x1f")
    assert request(dev, P.Command.SET_LIMITS, P.pack_limits([(10, 5)] * 5))[0] == P.Status.BAD_ARGUMENT  # was 5
    assert request(dev, P.Command.SET_LIMITS, P.pack_limits([(10, 50)] * 5))[0] == P.Status.TORQUE_IS_ON
    request(dev, P.Command.EMERGENCY_STOP)
    assert request(dev, P.Command.SET_GOALS, goal_4096)[:2] == (P.Status.BAD_ARGUMENT, True)  # was 6
    assert request(dev, P.Command.TORQUE, b"\x20")[:2] == (P.Status.BAD_ARGUMENT, True)
    assert request(dev, P.Command.SET_GOALS, P.pack_goals([2000] * 5, 0))[0] == P.Status.FAULT_IS_LATCHED
    request(dev, P.Command.CLEAR_FAULT)
    dev.move_by_hand(2, 1060.0)  # below a stored minimum of 1070, as in the calibration
    request(dev, P.Command.SET_LIMITS, P.pack_limits([(1120, 3510), (720, 1980), (1070, 3130), (1170, 2740), (1020, 3080)]))
    request(dev, P.Command.EMERGENCY_STOP)
    assert request(dev, P.Command.TORQUE, b"\x04")[0] == P.Status.FAULT_IS_LATCHED  # the fault before the position
    request(dev, P.Command.CLEAR_FAULT)
    assert request(dev, P.Command.TORQUE, b"\x04")[0] == P.Status.OUTSIDE_LIMITS
    assert dev.torque_mask == 0 and state(dev).counters.command_errors == 9  # every refusal counted once


def test_torque_on_outside_the_limits_is_refused_not_jumped(dev):
    """The issue's case: a joint at 1100 below a stored minimum of 2000 went to 2000 at torque-on."""
    dev.move_by_hand(0, 1100.0)
    lim = [(2000, 3000)] + [(s.hard_min, s.hard_max) for s in ROBOTA_SERVOS[1:]]
    request(dev, P.Command.SET_LIMITS, P.pack_limits(lim))
    assert request(dev, P.Command.TORQUE, b"\x1f")[0] == P.Status.OUTSIDE_LIMITS
    assert request(dev, P.Command.TORQUE, b"\x1e")[0] == P.Status.OK  # the others may go on
    for _ in range(10):
        dev.test_clock.t += 0.02
        assert dev.positions()[0] == 1100.0
        state(dev)  # feeds the watchdog
    dev.move_by_hand(0, 1999.6)  # reads 2000: inside; held, pulled in by less than half a count
    assert request(dev, P.Command.TORQUE, b"\x1f")[0] == P.Status.OK
    dev.test_clock.t += 0.1
    assert dev.positions()[0] == pytest.approx(2000.0, abs=0.5)
