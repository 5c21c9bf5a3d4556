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
    nxt, t_prev = 0, None
    for frame in frames:
        if perception is None:
            perception = ChildPerception(model_cfg, tuple(frame.kinds))
            if learner is None:
                learner = WordLearner(words_cfg, tuple(frame.object_ids))
            columns = learner.add_objects(frame.object_ids)
            learner.add_words([w for _t, w in heard])
        t = float(frame.t)
        dt = t - t_prev if t_prev is not None else 0.0
        t_prev = t
        while nxt < len(heard) and heard[nxt][0] <= t + 1e-9:
            learner.hear(np.array([learner.words.index(heard[nxt][1])]), heard[nxt][0])
            nxt += 1
        V_SA_O, V_OR, V_E = perception.step(frame)
        learner.step(t, dt, float(np.exp(-dt / T)) if T > 0 else 0.0, V_SA_O, V_OR, V_E, columns)
        if trace is not None:
            f = perception.last_attention.focus
            trace.append(frame.object_ids[f] if f >= 0 else None)
    if learner is None:
        learner = WordLearner(words_cfg, ())
    return learner
