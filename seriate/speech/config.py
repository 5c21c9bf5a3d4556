"""The ``speech`` section: how the caretaker narrates its demonstration (docs/speech.md)."""

from __future__ import annotations

from dataclasses import dataclass

from ..configbase import param


@dataclass
class SpeechConfig:
    """The caretaker's narration (issue 16) and the child's description of its acts."""

    enabled: bool = param(True, doc="the caretaker narrates its demonstration (seriate demo --no-speech: silent)")
    word_time: float = param(
        0.3, lo=0.05, hi=5.0, unit="s",
        doc="the caretaker's time per word form (200 words/min, so that a move's sentences fit its ~5 s; "
            "an utterance starts after the last ends)",
    )
    noise: float = param(
        0.0, lo=0.0, hi=1.0,
        doc="per utterance, the probability of a shifted onset and of an extra sentence about nothing in view",
    )
    shift: float = param(
        1.0, lo=0.0, hi=10.0, unit="s",
        doc="with noise: a shifted utterance starts up to this much before or after its event (uniform)",
    )
    seed: int = param(0, lo=0, hi=2**31 - 1, doc="seed of the noise and word choices, combined with world.seed")
    known: float = param(
        0.02, lo=0.0, hi=10.0,
        doc="the child names a cup with a word whose response on it exceeds the next cup's by at least this much",
    )
