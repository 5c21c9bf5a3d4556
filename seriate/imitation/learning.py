"""The child watching: the model learns from FeatureFrames only (live, recorded or replayed).

:class:`ChildLearner` feeds each frame to the model's :class:`~seriate.model.observer.Observer`
(attention, recognition, cell assemblies, precedence) and to a :class:`SignatureMemory` of what
each object looked like. It imports nothing of the world, the caretaker's script or the
simulator, so it runs alike on a live camera stream and on a recorded file
(``learn_from_stream``); a test runs it in a process where ``seriate.world.demonstration``
cannot be imported.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Iterable

from ..model.config import ModelConfig
from ..model.observer import Observer
from ..model.retrieval import Goal, extract_goals
from .config import RetrievalConfig
from .perception import SignatureMemory


@dataclass
class Learned:
    """What the child takes from watching into imitation."""

    structure: object  # LearnedStructure
    memory: SignatureMemory
    goals: list[Goal]
    frames: int


class ChildLearner:
    def __init__(self, model_cfg: ModelConfig | None = None, record: bool = True):
        self.cfg = model_cfg or ModelConfig()
        self.record = record
        self.observer: Observer | None = None
        self.memory: SignatureMemory | None = None
        self.frames = 0

    def step(self, frame, word=None) -> None:
        """``word``: the linguistic cue V^T_word of eq. 4 on this frame's objects (the words the
        child knows, heard so far: ``words.child.WordCue``); None: no word heard (eq. 4 as always)."""
        if self.observer is None:
            self.observer = Observer(self.cfg, frame.object_ids, frame.kinds, record=self.record)
            self.memory = SignatureMemory(frame.object_ids, frame.kinds)
        self.observer.step(frame, word=word)
        self.memory.add(frame)
        self.frames += 1

    def result(self, retrieval: RetrievalConfig | None = None) -> Learned:
        from ..model.errors import StreamError

        if self.observer is None:
            raise StreamError("the child saw no frame: nothing was learned")
        s = self.observer.structure()
        goals = extract_goals(s, self.memory.cups(), self.memory.sizes(), retrieval)
        return Learned(s, self.memory, goals, self.frames)


def learn(frames: Iterable, model_cfg: ModelConfig | None = None, retrieval: RetrievalConfig | None = None,
          record: bool = True) -> Learned:
    learner = ChildLearner(model_cfg, record)
    for f in frames:
        learner.step(f)
    return learner.result(retrieval)


def learn_from_stream(path: str | Path, model_cfg: ModelConfig | None = None,
                      retrieval: RetrievalConfig | None = None) -> Learned:
    """Learn from a recorded FeatureFrame stream (DataFileError if missing or truncated)."""
    from ..vision.stream import replay

    return learn(replay(path), model_cfg, retrieval)
