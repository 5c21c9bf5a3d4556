"""Stop signals unwind like Ctrl-C, so the driver's ``with`` block switches torque off.

Killed by SIGTERM or SIGHUP with Python's default handlers, a process dies without running its
``finally`` blocks: the arm stays powered until its watchdog trips. Inside
:func:`stop_signals_unwind`, SIGINT, SIGTERM and SIGHUP raise :class:`Stopped` (a
KeyboardInterrupt, so every Ctrl-C clean-up runs for them too); the exit code is then
``128 + signum`` (130 for Ctrl-C, 143 for SIGTERM, 129 for SIGHUP), as a shell reports it.
"""

from __future__ import annotations

import signal
import threading
from contextlib import contextmanager

STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)


class Stopped(KeyboardInterrupt):
    """A stop signal arrived; a KeyboardInterrupt, so every Ctrl-C clean-up runs for it too."""

    def __init__(self, signum: int) -> None:
        super().__init__(signal.Signals(signum).name)
        self.signum = signum


@contextmanager
def stop_signals_unwind():
    """SIGINT, SIGTERM and SIGHUP raise :class:`Stopped` in the main thread, once: later ones
    are ignored until the block ends, so they cannot interrupt the clean-up (torque off)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def stop(signum, _frame):
        for s in STOP_SIGNALS:
            signal.signal(s, signal.SIG_IGN)
        raise Stopped(signum)

    previous = {s: signal.signal(s, stop) for s in STOP_SIGNALS}
    try:
        yield
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler)


def signal_of(exc: KeyboardInterrupt) -> signal.Signals:
    """The signal that stopped the process (a plain KeyboardInterrupt is SIGINT's)."""
    return signal.Signals(getattr(exc, "signum", signal.SIGINT))


def exit_code(exc: KeyboardInterrupt) -> int:
    """128 + the signal's number, as a shell reports a process ended by it."""
    return 128 + int(signal_of(exc))


def torque_report(driver) -> str:
    """What became of torque, for the one line printed when a stop signal ended a session."""
    if driver is None:
        return "the arm was not connected yet"
    if driver.torque_off_confirmed:
        return "torque is off (the arm acknowledged TORQUE 0)"
    return (f"TORQUE 0 got no reply: the arm's watchdog switches torque off "
            f"{driver.watchdog_period * 1000:.0f} ms after the last request")
