"""Errors of the neural model, all deriving from :class:`seriate.errors.SeriateError`."""

from __future__ import annotations

from ..errors import DataFileError, SeriateError


class ModelError(SeriateError):
    """The model cannot run with what it was given."""


class InfeasibleWeightsError(ModelError):
    """The six attentional constraints of section 5.2 have no solution on the stimulus grid."""


class StreamError(ModelError, DataFileError):
    """A FeatureFrame stream is malformed (changing object set, wrong shapes, time going back)."""
