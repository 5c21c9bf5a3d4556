"""The ``speech`` section: how the caretaker narrates its demonstration (docs/speech.md)."""

from __future__ import annotations

from dataclasses import dataclass

from ..configbase import param


@dataclass
class SpeechConfig:
    """The caretaker's narration (issue 16) and the child's description of its acts."""

    enabled: bool = param(True, doc="the caretaker narrates its demonstration (seriate demo --no-speech: silent)")
    word_time: float = param(
        0.6, lo=0.05, hi=5.0, unit="s",
        doc="the caretaker's time per word form: = words.word_duration, the pace at which the child's word "
            "learner hears the words of an utterance",
    )
    max_wait: float = param(
        3.0, lo=0.0, hi=60.0, unit="s",
        doc="an utterance that would start (after the one being said) later than this after its event is not said",
    )
    pause: bool = param(
        True,
        doc="the caretaker waits for its look sentence: when its gaze turns to a cup it keeps its arms still "
            "(gaze on the cup) until it has said \"look at the <cup>\", then moves and says the put sentence",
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
