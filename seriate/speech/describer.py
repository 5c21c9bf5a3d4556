"""The child speaks (issue 16): it describes its own combining acts, judged from the world state
(``seriate.analysis.acts``), in the words it has learned, in the sentence structure of the act's
method (Greenfield's parallel of action and grammar, paper section 8):

- pairing     -> subject-verb-object: "put red in blue" (two words, "red blue", if it has not
  heard "put" and "in");
- pot         -> a conjunction of the cups the pot holds: "put green and red in blue";
- subassembly -> a relative clause on the moved unit: "put yellow with red in it in blue".

What it can say is what its word learner (``seriate.words``) holds, nothing else:

- a **content word** names a cup when its response on that cup (the learner's ``referents``:
  OR association plus feature match, the top-down cue of a heard word) exceeds its response on
  every other cup of the table by at least ``speech.known``; per cup, the word with the largest
  such margin. A cup no learned word picks out is left unnamed (its slot is left out);
- a **structure word** ("put", "in", "and", "with", "it": ``FRAME_WORDS``) is said only if the
  child has heard it (while attending something: co-activity > 0), in its place in the frame,
  and never as a cup's name (heard with every move, "put" can otherwise bind to the moving cup
  more than to the others and win a cup's slot: "put put with small in it");
- no article and no "cup": the child's sentences are telegraphic (it names cups by what sets
  them apart, and "the" and "cup" set none apart).

With no word learner, or no cup of the act named, the child says nothing for that act.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..analysis.acts import PAIRING, POT, SUBASSEMBLY

#: the words of the child's sentence frames: said only if heard, never a cup's name
FRAME_WORDS = ("put", "in", "and", "with", "it")
#: the sentence structure each method calls for
STRUCTURE = {PAIRING: "svo", POT: "conjunction", SUBASSEMBLY: "relative"}


@dataclass(frozen=True)
class ChildSentence:
    t: float  # [s] simulated time at the end of the act
    method: str  # the act's method (pairing, pot, subassembly)
    structure: str  # the form it said: "svo", "two-word", "conjunction", "relative" or "fragment"
    words: tuple[str, ...]
    act: str  # the act in the world's words: "cup0 into cup1"

    @property
    def calls_for(self) -> str:
        """The structure the act's method calls for (a pairing: "svo"; "two-word" also fits it)."""
        return STRUCTURE[self.method]

    @property
    def follows(self) -> bool:
        """Did it say the structure its act calls for?"""
        return self.structure == self.calls_for or (self.method == PAIRING and self.structure == "two-word")

    def text(self) -> str:
        return " ".join(self.words)

    def to_dict(self) -> dict:
        return {"t": round(self.t, 6), "method": self.method, "calls_for": self.calls_for,
                "structure": self.structure, "words": list(self.words), "act": self.act}


def heard_words(learner) -> set[str]:
    """The word forms the child heard while it attended something (co-activity m > 0; a word
    scheduled after the last frame it watched is a word unit, never heard)."""
    if learner is None or not learner.words:
        return set()
    return {w for w, m in zip(learner.words, learner.m[0]) if m > 0}


def cup_names(learner, cups: list[str], V_E: np.ndarray, margin: float,
              exclude: tuple[str, ...] = ()) -> dict[str, str]:
    """Cup -> the learned word that best picks it out among ``cups`` (V_E (n, 3, 3) their colour,
    size and shape external units), if its margin over the next cup is at least ``margin``;
    ``exclude``: words with another role (the structure words of the child's sentences)."""
    if learner is None or not learner.words or len(cups) < 2:
        return {}
    cols = np.array([learner.object_ids.index(c) if c in learner.object_ids else -1 for c in cups])
    R = learner.referents(V_E[None], cols)[0]  # (W, n) each word's response on each cup
    R[[k for k, w in enumerate(learner.words) if w in exclude]] = -np.inf
    out = {}
    for j, c in enumerate(cups):
        with np.errstate(invalid="ignore"):
            d = np.nan_to_num(R[:, j] - np.delete(R, j, axis=1).max(axis=1), nan=-np.inf)  # margin over the next cup
        w = int(np.argmax(d))
        if d[w] >= margin and d[w] > 0:
            out[c] = learner.words[w]
    return out


def sentence(method: str, unit: tuple[str, ...], recipient: str, pot: tuple[str, ...],
             names: dict[str, str], heard: set[str]) -> tuple[str, tuple[str, ...]]:
    """(structure said, words) for an act; ``pot``: the cups already in the pot (the recipient's
    structure besides its root ``recipient``). Unnamed cups and unheard structure words drop out;
    the structure is the one the words have: that of the method when every slot is filled, else
    "fragment" (a pairing without "put" and "in" is a two-word sentence)."""
    def say(*ws: str | None) -> list[str]:
        return [w for w in ws if w is not None]

    def fw(w: str) -> str | None:
        return w if w in heard else None

    x, y = names.get(unit[0]), names.get(recipient)
    frame = {"put", "in"} <= heard
    if method == SUBASSEMBLY:
        inner = [names.get(c) for c in unit[1:]]
        clause = say(fw("with"), *_conjoined(inner, fw("and")), fw("in"), fw("it")) if any(inner) else []
        whole = frame and {"with", "it"} <= heard and x and y and all(inner) and ("and" in heard or len(inner) == 1)
        return ("relative" if whole else "fragment"), tuple(say(fw("put"), x) + clause + say(fw("in") if y else None, y))
    if method == POT:
        cups = [names.get(c) for c in (*pot, unit[0])]
        whole = frame and "and" in heard and y and all(cups)
        return ("conjunction" if whole else "fragment"), tuple(
            say(fw("put"), *_conjoined(cups, fw("and")), fw("in") if y else None, y))
    if not (x and y):
        return "fragment", tuple(say(fw("put"), x, fw("in") if y else None, y))
    return ("svo", ("put", x, "in", y)) if frame else ("two-word", (x, y))


def _conjoined(items: list[str | None], conj: str | None) -> list[str | None]:
    named = [w for w in items if w is not None]
    out: list[str | None] = []
    for k, w in enumerate(named):
        if k:
            out.append(conj)
        out.append(w)
    return out


def describe_acts(acts, times: list[float], learner, cups: list[str], V_E: np.ndarray,
                  margin: float) -> list[ChildSentence]:
    """The child's sentence for each of its combining ``acts`` (ended at ``times`` [s]); an act it
    can name no cup of gets none."""
    heard = heard_words(learner)
    names = cup_names(learner, cups, V_E, margin, exclude=FRAME_WORDS)
    out = []
    for act, t in zip(acts, times):
        recipient, pot = act.recipient, ()
        if act.method == POT:  # the pot is the recipient's structure: its root holds the others
            recipient, pot = act.recipient_tree[0], tuple(c for c in act.recipient_tree[1:] if c not in act.unit)
        structure, words = sentence(act.method, act.unit, recipient, pot, names, heard)
        if not any(names.get(c) for c in (*act.unit, recipient, *pot)):
            continue  # nothing it can name: it says nothing
        out.append(ChildSentence(float(t), act.method, structure, words,
                                 f"{'+'.join(act.unit)} {'into' if act.relation == 'inside' else 'onto'} {act.recipient}"))
    return out


TRANSCRIPT_FILE = "transcript.txt"


def transcript(spoken, sentences: list[ChildSentence], demo_time: float) -> str:
    """Both speakers, one line each, in time order: the caretaker's utterances during the
    demonstration, then the child's sentences during its imitation (times from its start)."""
    lines = ["# what was said: [simulated time s] speaker: words  (what it was about)"]
    for s in sorted(spoken, key=lambda s: s.utterance.t):
        about = f"move {s.move + 1}" if s.move >= 0 else "at rest"
        lines.append(f"[{s.utterance.t:7.2f}] caretaker: {s.text()}  ({s.about}, {about})")
    if not spoken:
        lines.append("(the caretaker demonstrated in silence)")
    lines.append(f"# the child imitates (times from the start of its imitation; the demonstration took {demo_time:.2f} s)")
    for c in sentences:
        lines.append(f"[{c.t:7.2f}] child: {c.text()}  ({c.act}: {c.method}, calls for {c.calls_for}; said {c.structure})")
    if not sentences:
        lines.append("(the child said nothing: no word it has learned names a cup of its acts)")
    return "\n".join(lines) + "\n"
