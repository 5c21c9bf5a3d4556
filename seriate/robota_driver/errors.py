"""The Robota driver's errors; all derive from :class:`seriate.errors.SeriateError`."""

from __future__ import annotations

from ..errors import SeriateError


class RobotaError(SeriateError):
    """Base of the Robota arm's errors."""


class RobotaTimeout(RobotaError, TimeoutError):
    """The device did not give a valid reply within the timeout, after all retries."""


class RobotaDisconnected(RobotaError, ConnectionError):
    """The serial port cannot be opened, or it went away (cable pulled, emulator stopped)."""


class RobotaDeviceFault(RobotaError):
    """The device refused a request (numbered status) or has a latched fault."""

    def __init__(self, message: str, status: int = 0, faults: int = 0) -> None:
        super().__init__(message)
        self.status = status
        self.faults = faults


class CalibrationError(RobotaError, ValueError):
    """The calibration file is missing, malformed, invalid or for another device."""


class RobotaGoalError(RobotaError, ValueError):
    """A joint goal was refused before anything was sent (NaN, infinite, wrong size, out of limits)."""
