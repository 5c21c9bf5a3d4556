"""Errors of the word learner and its experiments (one line for the user each)."""

from ..errors import DataFileError, SeriateError


class WordsError(SeriateError):
    """A word-learning request that cannot be run (bad condition, alternatives, subjects)."""


class ChildFileError(DataFileError):
    """A saved child (lexicon) file is missing, truncated or not a child's learned state."""
