"""The vision package's errors (all :class:`~seriate.errors.SeriateError`)."""

from __future__ import annotations

from ..errors import SeriateError


class VisionError(SeriateError):
    """The eye cameras cannot produce a frame as asked (bad resolution, bad pose, eye in geometry)."""
