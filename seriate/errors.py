"""The package's exceptions. Every error a user can cause derives from :class:`SeriateError`.

The command line catches :class:`SeriateError`, prints its message on one line and exits with
code 2; any other exception is a bug. Modules define their own subclasses next to the code that
raises them (for example the Robota driver's timeout), always deriving from one of these.
"""


class SeriateError(Exception):
    """Base of every error the user can act on; the message says what to do."""


class ConfigError(SeriateError, ValueError):
    """A configuration value is missing, of the wrong type or out of its allowed range."""


class ModelFileError(SeriateError):
    """A robot or cup description (URDF) is missing or malformed."""


class LayoutError(SeriateError):
    """An initial layout of cups cannot be built (for example, it does not fit on the table)."""


class ControlError(SeriateError):
    """The kinematic controller cannot do what was asked (bad start, solver failure)."""


class DataFileError(SeriateError):
    """A recorded file (demonstration log, feature stream, run folder) is missing or truncated."""
