"""The caretaker speaks while it demonstrates (issue 16): utterances from ``grammar`` timed with
what it does and looks at.

``run_demonstration(..., on_event=narrator.on_event)`` calls the narrator when a move starts
(``"move"``: "put the red cup in the blue cup") and then as the caretaker turns its gaze to the
cup (``"gaze"``: "look at the small red cup"; also at the end, to the structure built). The
first move of several consecutive ones into
the same recipient says them all with a conjunction; a move whose cup holds others, read from
the world state at that moment, says it with a relative clause). The narrator only reads the
scene (never steps or changes it): a demonstration's physics and log arrays are the same with
and without speech.

Utterances are :class:`seriate.words.child.Utterance` (``t`` onset, ``words``): the format the
word learner hears (``seriate words learn --utterances``). One utterance starts at its event or
when the previous one has ended (``speech.word_time`` per word), whichever is later; one that
would wait longer than ``speech.max_wait`` is not said (``unsaid``). With
``speech.noise`` p > 0, each utterance is shifted with probability p by up to ``speech.shift``
seconds either way, and followed with probability p by a sentence about nothing in view.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..words.child import Utterance
from .config import SpeechConfig
from .grammar import COLOUR, SIZE, CupView, distractor_sentence, look_sentence, put_sentence

SPEAKER = "caretaker"
UTTERANCES_FILE = "utterances.json"  # in a run folder: the narration as load_utterances reads it


@dataclass(frozen=True)
class Spoken:
    """One utterance with what it is about: ``about`` "look", "put" or "noise"; ``move`` the
    index of the move under way (-1: none); ``event_t`` [s] the time of its event."""

    utterance: Utterance
    about: str
    move: int
    event_t: float

    def text(self) -> str:
        return " ".join(self.utterance.words)

    def to_event(self) -> dict:
        """The entry in events.json (docs/demo_log.md)."""
        return {"t": round(self.utterance.t, 6), "kind": "utterance", "speaker": SPEAKER,
                "words": list(self.utterance.words), "about": self.about, "move": self.move,
                "event_t": round(self.event_t, 6)}


class Narrator:
    """Utters the caretaker's sentences for one demonstration of ``plan`` in ``scene``."""

    def __init__(self, cfg: SpeechConfig, scene, plan, seed: int, log=None):
        self.cfg, self.plan, self.log = cfg, plan, log
        self.rng = np.random.default_rng([int(seed), int(cfg.seed), 16])
        self.table = [CupView(c.name, c.spec.colour, c.index) for c in scene.cups]
        self.by_name = {c.name: c for c in self.table}
        self.spoken: list[Spoken] = []
        self.unsaid: list[tuple] = []  # (event t, about, words) not said: the speaker was busy
        self._free_at = -np.inf  # [s] when the current utterance ends
        self._move = -1
        self._said_in: set[int] = set()  # moves already said within an earlier conjunction
        self._pending: tuple[str, ...] | None = None  # speech.pause: the put sentence of the move to come

    # --- the hook --------------------------------------------------------------------------
    def on_event(self, kind: str, scene, **data) -> float:
        """Returns how long [s] the caretaker keeps its arms still before it goes on (0: at once):
        with ``speech.pause``, until it has said the look sentence of its gaze."""
        t = float(scene.time)
        if kind == "gaze":  # at a move's start (after its move event) or at rest (rest=True)
            move = -1 if data.get("rest", False) else self._move
            look = look_sentence(self.by_name[data["cup"]], self.table)
            if not self.cfg.pause:
                self._say(look, "look", t, move)
                return 0.0
            # it names the cup it looks at and waits till it has (after what it is saying now)
            self._say(look, "look", t, move, wait=True)
            resume = max(t, self._free_at)
            if self._pending is not None:  # then the move starts, and with it its put sentence
                self._say(self._pending, "put", resume, move)
                self._pending = None
            return resume - t
        if kind == "move":
            self._move += 1
            if self._move not in self._said_in:
                put = self._put(scene, self._move)
                if self.cfg.pause:
                    self._pending = put  # said when the move starts, after the look sentence
                else:
                    self._say(put, "put", t, self._move)
        return 0.0

    # --- sentences -------------------------------------------------------------------------
    def _put(self, scene, i: int) -> tuple[str, ...]:
        from ..world.state import world_state  # reads the scene; does not step it

        moves = self.plan.moves
        group = [i]
        while group[-1] + 1 < len(moves) and moves[group[-1] + 1].recipient == moves[i].recipient:
            group.append(group[-1] + 1)
        state = world_state(scene)
        if len(group) > 1 and not state.descendants(moves[i].target):
            self._said_in.update(group[1:])  # a pot: several cups into one, said once
            units = [[self.by_name[moves[k].target]] for k in group]
        else:
            m = moves[i]
            inner = [c for c in state.descendants(m.target)]
            inner.sort(key=lambda c: -self.by_name[c].index)  # outermost first
            units = [[self.by_name[m.target]] + [self.by_name[c] for c in inner]]
        single = len(units) == 1 and len(units[0]) == 1
        by = SIZE if single and self.rng.random() < 0.5 else COLOUR
        return put_sentence(units, self.by_name[moves[i].recipient], self.table, by)

    def _say(self, words: tuple[str, ...], about: str, t_event: float, move: int, wait: bool = False) -> None:
        """``wait``: the caretaker waits for this utterance (the demonstration pauses), so it is
        said however long the one before it lasts."""
        p = self.cfg.noise
        onset = t_event
        if p > 0 and self.rng.random() < p:
            onset = max(0.0, t_event + self.rng.uniform(-self.cfg.shift, self.cfg.shift))
        onset = max(onset, self._free_at) if onset >= t_event else onset
        if not wait and onset - t_event > self.cfg.max_wait + 1e-9:  # still speaking: the moment has passed
            self.unsaid.append((t_event, about, words))
            return
        self._emit(Spoken(Utterance(onset, words), about, move, t_event))
        if p > 0 and self.rng.random() < p:
            self._emit(Spoken(Utterance(self._free_at, distractor_sentence(self.rng)), "noise", move, t_event))

    def _emit(self, s: Spoken) -> None:
        self.spoken.append(s)
        self._free_at = max(self._free_at, s.utterance.t + len(s.utterance.words) * self.cfg.word_time)
        if self.log is not None:
            self.log.utter(s.to_event())

    def utterances(self) -> list[Utterance]:
        """In time order, the word learner's format."""
        return sorted((s.utterance for s in self.spoken), key=lambda u: u.t)


def utterances_json(utterances: list[Utterance]) -> list[dict]:
    """``[{"t": s, "words": [...]}]``: what ``seriate.words.child.load_utterances`` reads."""
    return [{"t": round(u.t, 6), "words": list(u.words)} for u in utterances]
