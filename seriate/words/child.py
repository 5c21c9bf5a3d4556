"""One child hearing utterances while it watches a FeatureFrame stream (the cup task's, or any).

An utterance is a list of word forms with a time stamp: its words are heard one after another
from that time, ``words.word_duration`` each. The child's perception is the model's own
attention and object recognition (:class:`ChildPerception`); its learner grows by the word forms
and objects it meets, so that a child loaded from a file can go on learning in a new episode.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..model.config import ModelConfig
from .config import WordsConfig, memory_seconds
from .errors import ChildFileError
from .learner import WordLearner
from .perception import ChildPerception


@dataclass(frozen=True)
class Utterance:
    t: float  # [s] onset of its first word
    words: tuple[str, ...]


def load_utterances(path: str | Path) -> list[Utterance]:
    """``[{"t": 1.0, "words": ["look", "the", "red", "cup"]}, ...]`` from a JSON file."""
    path = Path(path)
    try:
        data = json.loads(path.read_text())
        out = [Utterance(float(u["t"]), tuple(str(w) for w in u["words"])) for u in data]
    except FileNotFoundError:
        raise ChildFileError(f"utterance file {str(path)!r} does not exist") from None
    except (OSError, UnicodeDecodeError, json.JSONDecodeError, KeyError, TypeError, ValueError) as exc:
        raise ChildFileError(f"utterance file {str(path)!r}: expected a JSON list of "
                             f"{{\"t\": seconds, \"words\": [...]}} ({exc})") from None
    if not all(np.isfinite(u.t) for u in out):
        raise ChildFileError(f"utterance file {str(path)!r}: a time stamp is not finite")
    return sorted(out, key=lambda u: u.t)


def word_weights(learner: WordLearner) -> np.ndarray:
    """(W,) how much each word steers the attention: its selectivity, max over colour, size and
    shape of c_wf (``WordLearner.selectivity``: how far what the child attends while the word is
    active differs from what it attends at all). Learned, as the associations are: a word heard
    with everything ("the", "cup") changes nothing of what is attended (c ~ 0.02) and pulls
    nothing; a word heard with one kind of object pulls towards it (learned attention to the
    predictive cues, Mackintosh 1975; Kruschke 2001)."""
    if not learner.words:
        return np.zeros(0)
    return learner.selectivity()[0].max(axis=1)


def heard_response(learner: WordLearner, V_E: np.ndarray, columns: np.ndarray, weight: np.ndarray) -> np.ndarray:
    """(n,) R_l = sum_w V_w c_w (A_wl + feature match): the active words' response on the objects
    with external units V_E (n, 3, 3), each word weighted by ``weight`` (:func:`word_weights`)."""
    ref = learner.referents(V_E[None], columns)[0]  # (W, n)
    return (learner.V[0] * weight) @ ref


class WordClock:
    """The words of an utterance list heard as the frames' time reaches their onsets.

    ``heard``: sorted (onset [s], word form) of words the learner has units for. :meth:`tick`
    hears the words due at frame time ``t`` and returns the frame's dt [s] (0 at the first)."""

    def __init__(self, learner: WordLearner, heard: list[tuple[float, str]]):
        self.learner, self.heard, self.nxt, self.t_prev = learner, heard, 0, None

    def tick(self, t: float) -> float:
        dt = t - self.t_prev if self.t_prev is not None else 0.0
        self.t_prev = t
        heard, learner = self.heard, self.learner
        while self.nxt < len(heard) and heard[self.nxt][0] <= t + 1e-9:
            learner.hear(np.array([learner.words.index(heard[self.nxt][1])]), heard[self.nxt][0])
            self.nxt += 1
        return dt


def listen_step(learner: WordLearner, t: float, dt: float, tau: float, n: int, columns) -> None:
    """The word units only (eq. 14's form) at ``t``: nothing is learned while the child listens."""
    learner.step(t, dt, tau, np.zeros((1, n)), np.zeros((1, n)), np.zeros((1, n, 3, 3)), columns, learn=False)


def listen_and_watch(frames, utterances: list[Utterance], learner: WordLearner | None = None,
                     model_cfg: ModelConfig | None = None, words_cfg: WordsConfig | None = None,
                     trace: list | None = None) -> WordLearner:
    """Run the child over ``frames`` hearing ``utterances``; returns its (grown) learner.

    ``trace``, if given, receives the focus (object id or None) of every tick.
    """
    model_cfg, words_cfg = model_cfg or ModelConfig(), words_cfg or (learner.cfg if learner else WordsConfig())
    perception = None
    T = memory_seconds(model_cfg, words_cfg)  # [s] the word units' memory
    heard = sorted((u.t + k * words_cfg.word_duration, w) for u in utterances for k, w in enumerate(u.words))
    clock = None
    for frame in frames:
        if perception is None:
            perception = ChildPerception(model_cfg, tuple(frame.kinds))
            if learner is None:
                learner = WordLearner(words_cfg, tuple(frame.object_ids))
            columns = learner.add_objects(frame.object_ids)
            learner.start_episode()
            learner.add_words([w for _t, w in heard])
            clock = WordClock(learner, heard)
        t = float(frame.t)
        dt = clock.tick(t)
        V_SA_O, V_OR, V_E = perception.step(frame)
        learner.step(t, dt, float(np.exp(-dt / T)) if T > 0 else 0.0, V_SA_O, V_OR, V_E, columns)
        if trace is not None:
            f = perception.last_attention.focus
            trace.append(frame.object_ids[f] if f >= 0 else None)
    if learner is None:
        learner = WordLearner(words_cfg, ())
    return learner


class WordCue:
    """The cue V^T_word of eq. 4, tick by tick, from the words heard so far (issue 16): the words
    of the utterances said (:meth:`say`, all at once or as they are said) are heard as the frames'
    time reaches their onsets (:class:`WordClock`; words the learner has no unit for are not
    heard), the word units follow eq. 14's form (:func:`listen_step`: the learner only listens)
    and the active words' selectivity-weighted response on the objects in view
    (:func:`heard_response`) gives the cue (``model.attention.word_cue``). :meth:`step` returns
    None while no word unit is active (eq. 4 without the term). ``spans``: (onset, end) [s] of
    each utterance said with a word the learner knows. Used by :func:`watch_with_words` and by
    ``episode.demonstrate`` (the child of ``seriate demo``)."""

    def __init__(self, learner: WordLearner, model_cfg: ModelConfig | None = None, known_scale: float = 0.02,
                 utterances=()):
        from ..model.attention import word_cue

        self.learner, self.known_scale, self._word_cue = learner, known_scale, word_cue
        self.T = memory_seconds(model_cfg or ModelConfig(), learner.cfg)
        self.weight = word_weights(learner)
        self.clock = WordClock(learner, [])
        self.columns = None
        self.spans: list[tuple[float, float]] = []
        self.say(utterances)

    def say(self, utterances) -> None:
        """Utterances said: their words are heard from their onsets (an onset already past when it
        is said is heard at the next tick, with the time left of that word)."""
        d, known = self.learner.cfg.word_duration, self.learner.words
        new = []
        for u in utterances:
            mine = [(u.t + k * d, w) for k, w in enumerate(u.words) if w in known]
            if mine:
                new += mine
                self.spans.append((u.t, u.t + len(u.words) * d))
        if new:
            c = self.clock
            c.heard[c.nxt:] = sorted(c.heard[c.nxt:] + new)

    def step(self, frame) -> np.ndarray | None:
        from .perception import word_units_of

        learner = self.learner
        if self.columns is None:
            self.columns = learner.add_objects(frame.object_ids)
            learner.start_episode()
        t = float(frame.t)
        dt = self.clock.tick(t)
        listen_step(learner, t, dt, float(np.exp(-dt / self.T)) if self.T > 0 else 0.0, len(frame.object_ids),
                    self.columns)
        if not (learner.V.size and learner.V.max() > 0):
            return None
        R = heard_response(learner, word_units_of(frame.units), self.columns, self.weight)
        return self._word_cue(np.where(np.asarray(frame.visible, bool), R, np.nan), self.known_scale)


def watch_with_words(frames, utterances: list[Utterance], learner: WordLearner, model_cfg: ModelConfig | None = None,
                     known_scale: float = 0.02):
    """The child watches ``frames`` (a demonstration) hearing ``utterances`` with the words it
    knows steering its attention: each tick the active word units' response on the objects in
    view gives the cue V^T_word of eq. 4 (:class:`WordCue`, as ``seriate instruct`` makes it),
    and the model's observer (eqs. 3-16) learns the demonstration's structure as always.
    ``learner`` only listens here (its associations do not change). Returns the
    ``LearnedStructure`` (its ``demonstrated_steps()`` is the order read back)."""
    from ..model.observer import Observer

    model_cfg = model_cfg or ModelConfig()
    obs = None
    cue = WordCue(learner, model_cfg, known_scale, utterances)
    for frame in frames:
        if obs is None:
            obs = Observer(model_cfg, tuple(frame.object_ids), tuple(frame.kinds), record=False)
        obs.step(frame, word=cue.step(frame))
    if obs is None:
        from ..model.errors import StreamError

        raise StreamError("the child saw no frame: nothing was learned")
    return obs.structure()
