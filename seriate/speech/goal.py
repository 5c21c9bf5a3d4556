"""The child forms a goal from the words it knows (issue 16: words steer imitation).

``seriate instruct --child FILE "put the small red cup in the big blue cup"``: no demonstration.
The sentence's frame ("put <phrase> [and <phrase> ...] in <phrase>", the caretaker's pairing and
pot sentences of :mod:`seriate.speech.grammar`, its structure words the describer's
``FRAME_WORDS``) gives the roles, the moved cups and the recipient; which cup fills each role
comes only from the child's word learner. Each phrase's words, their units at 1, respond on
every cup the child sees (``WordLearner.referents``: the OR association plus the feature match
on the cup's colour, size and shape units, each word weighted by its learned selectivity,
:func:`seriate.words.child.word_weights`:
the response ``R_l = sum_w c_w (A_wl + feature match)`` that gives the cue V^T_word of eq. 4 in
``seriate instruct "look at ..."``). The phrase binds the cup one of its words *names* for the
child: the word the child would itself say for that cup (``speech.describer.cup_names``: of all
its words, the one whose response on the cup exceeds its response on every other cup by the
largest margin, at least ``speech.known``); the child understands a phrase as it would speak it.
Of several cups named in one phrase, the weighted response picks; a phrase that names no cup
the child sees cannot be told apart. (Two rules were tried first, each failing in a different
way: the weighted response's winner with a margin of ``speech.known`` refused "the red cup" in
4 of 10 tuning layouts (child of 900-909) although it picked the red cup, the weights scaling
the response below the margin; its winner when one of the phrase's words named it passed those
10 of 10 but failed the acceptance child (100-109) on "the red cup" in every layout: its "red"
weighs 0.07, and "the" and "cup", heard with everything, still pull more towards the purple cup
than "red" does towards the red one: docs/speech.md.)

The two bound cups become one target state, the moved cup inside the recipient: a
``retrieval.Goal`` whose unit and recipient are the child's own object units of those cups (as
after a demonstration, the cups are found again in the world by their colour, size and shape:
``imitation.perception``), given to multiple constraint satisfaction (``retrieval.Retrieval``,
model "mcs") as its stored target states are. Its chain (shape the hand, grasp, carry, nest)
is the act's; no demonstration learned its precedence weights, so every link is the strongest
(1: the order of the chain alone, "precedence is encoded in the relative order", 5.4).

A conjunction ("put the red cup and the green cup in the blue cup", the caretaker's pot
sentence, :func:`seriate.speech.grammar.parse_put`) gives one target state per moved phrase,
each cup inside the recipient's structure, which may hold the other named cups (as a learned
pot's later target states do); MCS's internal simulation orders them, not this module. A
relative clause names a unit of nested cups, which a new table does not have: refused in a first
sentence; in a later one (several sentences heard in order, :func:`form_sequence_goals`) its
unit is the one the goals before it build.

Nothing here names a cup from a word: a child that never bound "red" to red cups cannot find
"the red cup" (its other words, "the", "cup", set no cup apart).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .describer import FRAME_WORDS
from .grammar import AND, IN, IT, PUT, WITH, CupView, ParseError, parse_put
from .instruction import InstructionError, check_phrase, named_cup

LINKS = (1.0, 1.0, 1.0, 1.0)  # visible->shape, shape->grasp, grasp->carry, carry->nest (normalised)


def is_put(words: tuple[str, ...]) -> bool:
    """Is the sentence an instruction to put one cup in another ("put ...")?"""
    return bool(words) and words[0] == PUT


def put_parts(words: tuple[str, ...]) -> tuple[tuple[tuple[str, ...], ...], tuple[str, ...]]:
    """(the moved cups' phrases, the recipient's phrase) of "put <phrase> [and <phrase> ...] in
    <phrase>" (:func:`put_units` of a first sentence: a relative clause is refused)."""
    units, into = put_units(words, first=True)
    return tuple(u[0] for u in units), into


def put_phrases(words: tuple[str, ...]) -> tuple[tuple[str, ...], tuple[str, ...]]:
    """(moved phrase, recipient phrase) of the single form "put <phrase> in <phrase>"."""
    moved, into = put_parts(words)
    if len(moved) > 1:
        raise InstructionError(f"\"{' '.join(words)}\": a conjunction, not \"put the <cup> in the <cup>\"")
    return moved[0], into


def put_units(words: tuple[str, ...], first: bool = True):
    """(units, recipient phrase) of a put sentence, each unit a tuple of phrases (a cup, or a
    relative clause's head then the cups inside it); InstructionError for a sentence of another
    form, and for a relative clause in a first sentence (on a new table no cup holds another)."""
    try:
        parsed = parse_put(words)
    except ParseError as exc:
        raise InstructionError(str(exc)) from None
    if parsed.relative and first:
        unit = next(u for u in parsed.units if len(u) > 1)
        raise InstructionError(f"\"{' '.join(words)}\": a relative clause (\"{' '.join(unit[0])} with "
                               f"{' '.join(unit[1])} in it\") names a unit of cups, and on a new table no cup "
                               f"holds another: say first what to put in what (several sentences, in order)")
    return parsed.units, parsed.recipient


def check_put(words: tuple[str, ...], known: list[str], table: list[CupView],
              first: bool = True) -> tuple[tuple[tuple[tuple[str, ...], ...], ...], tuple[str, ...]]:
    """(units, recipient phrase) of a put sentence (:func:`put_units`), checked before anything
    runs (InstructionError): no word the child knows; "put" or "in" (and "and" in a conjunction,
    "with" and "it" in a relative clause) never heard (it cannot know the sentence's form); a cup
    no cup on the table fits; two phrases naming the same cup. ``first``: the first sentence (a
    relative clause needs an earlier one)."""
    units, into = put_units(words, first)
    if not any(w in known for w in words):
        raise InstructionError(f"the child knows none of the words of \"{' '.join(words)}\" "
                               f"(it knows {len(known)} word forms: {', '.join(sorted(known)[:12])}"
                               f"{', ...' if len(known) > 12 else ''})")
    form = "put the <cup> and the <cup> in the <cup>" if len(units) > 1 else "put the <cup> in the <cup>"
    needed = (PUT, IN) + ((AND,) if len(units) > 1 else ())
    if any(len(u) > 1 for u in units):
        form, needed = "put the <cup> with the <cup> in it in the <cup>", needed + (WITH, IT)
    for w in needed:
        if w not in known:
            raise InstructionError(f"the child has never heard \"{w}\": it cannot follow \"{form}\"")
    phrases = (*(p for u in units for p in u), into)
    for phrase in phrases:
        check_phrase(phrase, table)
    cups = [named_cup(p, table) for p in phrases]
    for i in range(len(phrases)):
        for j in range(i + 1, len(phrases)):
            if cups[i] is not None and cups[i] == cups[j]:
                what = "a cup cannot go in itself" if j == len(phrases) - 1 else "a cup cannot be put in twice"
                raise InstructionError(f"\"{' '.join(phrases[i])}\" and \"{' '.join(phrases[j])}\" are the same "
                                       f"cup: {what}")
    return units, into


@dataclass(frozen=True)
class Binding:
    """Which cup a phrase's words bind, and how strongly each word does."""

    phrase: tuple[str, ...]
    cup: str  # the child's object unit the phrase responds on most
    response: dict[str, float]  # R on each cup in view (weighted, summed over the phrase's words)
    margin: float  # R(cup) - R(next cup)
    runner_up: str | None
    # per known word: its weight c_w, its weighted response on ``cup``, its margin over its next cup
    words: dict[str, dict[str, float]]
    name: str | None = None  # the word of the phrase that is the child's own name for ``cup``
    holds: str | None = None  # a relative clause's head: bound as the cup that holds this one

    def to_dict(self) -> dict:
        return {"phrase": list(self.phrase), "cup": self.cup, "name": self.name, "holds": self.holds,
                "margin": None if np.isnan(self.margin) else round(self.margin, 5),
                "runner_up": self.runner_up, "response": {c: round(v, 5) for c, v in self.response.items()},
                "words": self.words}

    def text(self) -> str:
        """'cup0 <- "small" 0.012 (+0.004), "red" 0.051 (+0.040); margin 0.047 over cup1; its name "red"'
        (each word's weighted response on the cup and its margin over the word's next cup)."""
        ws = ", ".join(f'"{w}" {d["response"]:.3f} ({d["margin"]:+.3f})' for w, d in self.words.items())
        if self.holds is not None:
            return f"{self.cup}, the cup the child's goals put {self.holds} in" + (f' (its name "{self.name}")'
                                                                                  if self.name else "")
        return (f"{self.cup} <- {ws or 'no known word'}; margin {self.margin:.3f} over {self.runner_up}"
                + (f'; its name "{self.name}"' if self.name else ""))


def bind_phrase(learner, phrase: tuple[str, ...], cups: list[str], V_E: np.ndarray, weight: np.ndarray,
                names: dict[str, str]) -> Binding:
    """The cup of ``cups`` (the child's object ids, external units V_E (n, 3, 3) as it saw them)
    that a word of ``phrase`` names in the child's own lexicon (``names``, cup -> the word it
    would say for it: :func:`seriate.speech.describer.cup_names`); of several such cups, the one
    the phrase's selectivity-weighted response is largest on. InstructionError when no word of
    the phrase names a cup the child sees."""
    said = " ".join(phrase)
    idx = [learner.words.index(w) for w in dict.fromkeys(phrase) if w in learner.words]
    if not idx:
        raise InstructionError(f"the child knows none of the words of \"{said}\"")
    columns = learner.add_objects(cups)
    ref = learner.referents(np.asarray(V_E, float)[None], columns)[0]  # (W, n): A_wl + feature match
    part = weight[idx, None] * ref[idx]  # (k, n) each word's pull, c_w (A_wl + match)
    R = part.sum(axis=0)  # the response that gives the look instruction's cue V^T_word
    named = [j for j, c in enumerate(cups) if names.get(c) in phrase]
    if not named:
        top = int(np.argmax(R))
        raise InstructionError(f"the child cannot tell which cup \"{said}\" is: none of its words is the "
                               f"child's name for a cup it sees (they respond most on {cups[top]}, {R[top]:.3f}, "
                               f"whose name is {names.get(cups[top], 'none')!r})")
    best = max(named, key=lambda j: R[j])
    rest = [j for j in range(len(cups)) if j != best]
    second = max(rest, key=lambda j: R[j]) if rest else None
    margin = float(R[best] - R[second]) if second is not None else float(R[best])
    per_word = {}
    for k, w in zip(idx, part):
        others = np.delete(w, best)
        per_word[learner.words[k]] = {"weight": round(float(weight[k]), 4), "response": round(float(w[best]), 5),
                                      "margin": round(float(w[best] - (others.max() if others.size else 0.0)), 5)}
    return Binding(phrase, cups[best], {c: float(r) for c, r in zip(cups, R)}, margin,
                   cups[second] if second is not None else None, per_word, names[cups[best]])


def form_goals(learner, moved: tuple[tuple[str, ...], ...], into: tuple[str, ...], cups: list[str],
               V_E: np.ndarray, known: float, t: float = 0.0):
    """(goals, moved Bindings, recipient Binding): one target state per moved phrase, the cup it
    binds inside the cup the recipient's phrase binds (InstructionError: a phrase the child
    cannot bind, or two phrases binding the same cup). ``known``: the margin of a cup's name
    (``speech.known``).

    The recipient of each goal is the structure the sentence describes: the recipient's cup with
    the other moved cups, whichever of them are in it already (a learned pot's later target
    states hold the cups put in before, :func:`seriate.model.retrieval.extract_goals`). Nothing
    orders them: MCS's internal simulation (``retrieval.best_plan``) meets both in either order
    (the first half from the recipient alone, the second in full), and its tie goes, as for
    learned target states, to the earliest formed, the order the phrases were heard."""
    goals, ((units, into_b),) = form_sequence_goals(learner, [(tuple((p,) for p in moved), into)], cups, V_E,
                                                    known, t)
    return goals, [u[0] for u in units], into_b


def form_sequence_goals(learner, sentences, cups: list[str], V_E: np.ndarray, known: float, t: float = 0.0):
    """(goals, per sentence (unit Bindings (outer first, per unit), recipient Binding)) for several
    put sentences heard in order (``sentences``: (units, recipient phrase) each, :func:`put_units`),
    their goals numbered in the order heard. A relative clause's head ("the cup with the red cup
    in it") is the cup the earlier sentences' goals put the inner cup in: the table the child's
    goals make, as MCS's internal simulation makes it (a head whose words name another cup is
    refused). A goal's unit and recipient are the structures the goals before it build (a learned
    subassembly's unit holds the cups put in it before, its recipient the cups combined with it)."""
    from ..model.retrieval import Goal
    from ..words.child import word_weights
    from .describer import cup_names

    weight = word_weights(learner)
    learner.add_objects(cups)
    names = cup_names(learner, list(cups), np.asarray(V_E, float), known, exclude=FRAME_WORDS)  # what it would say
    parent: dict[str, str | None] = {c: None for c in cups}  # the table its goals make, in order

    def tree(c: str) -> list[str]:
        out, todo = [], [c]
        while todo:
            x = todo.pop(0)
            out.append(x)
            todo += [k for k, p in parent.items() if p == x]
        return out

    goals, out = [], []
    for units, into in sentences:
        unit_b = []
        for unit in units:
            inner = bind_phrase(learner, unit[-1], cups, V_E, weight, names)
            chain = [inner]
            for head in reversed(unit[:-1]):
                holder = parent.get(chain[0].cup)
                said = " ".join(head)
                if holder is None:
                    raise InstructionError(f"the child knows no cup with {chain[0].cup} in it (\"{said} with "
                                           f"{' '.join(unit[-1])} in it\"): no earlier sentence puts it in one")
                named = [c for c in cups if names.get(c) in head]
                if named and holder not in named:
                    raise InstructionError(f"\"{said}\" is {named[0]} for the child, but the cup its goals put "
                                           f"{chain[0].cup} in is {holder}")
                chain.insert(0, Binding(head, holder, {}, float("nan"), None, {}, names.get(holder), chain[0].cup))
            unit_b.append(chain)
        into_b = bind_phrase(learner, into, cups, V_E, weight, names)
        bound = [u[0] for u in unit_b] + [into_b]
        for i in range(len(bound)):
            for j in range(i + 1, len(bound)):
                if bound[i].cup == bound[j].cup:
                    what = "a cup cannot go in itself" if j == len(bound) - 1 else "a cup cannot be put in twice"
                    raise InstructionError(f"\"{' '.join(bound[i].phrase)}\" and \"{' '.join(bound[j].phrase)}\" "
                                           f"bind the same cup for the child ({bound[i].cup}): {what}")
        for chain in unit_b:
            top = chain[0].cup
            if parent.get(top) is not None:
                raise InstructionError(f"{top} (\"{' '.join(chain[0].phrase)}\") is in {parent[top]} by then: "
                                       f"name the cup it is in")
            unit = tuple(tree(top))
            others = [c for ch in unit_b if ch is not chain for c in tree(ch[0].cup)]
            recipient = tuple(dict.fromkeys(tree(into_b.cup) + others))
            goals.append(Goal(len(goals), ((), (), (), ()), LINKS, unit, recipient, 1.0, float(t)))
        for chain in unit_b:
            parent[chain[0].cup] = into_b.cup
        out.append((unit_b, into_b))
    return goals, out


def form_goal(learner, moved: tuple[str, ...], into: tuple[str, ...], cups: list[str], V_E: np.ndarray,
              known: float, t: float = 0.0):
    """(Goal, moved Binding, recipient Binding): the target state "moved cup inside recipient"
    of the single form (:func:`form_goals` with one moved phrase)."""
    goals, (a,), b = form_goals(learner, (moved,), into, cups, V_E, known, t)
    return goals[0], a, b


__all__ = ["Binding", "bind_phrase", "check_put", "form_goal", "form_goals", "form_sequence_goals", "is_put",
           "put_parts", "put_phrases", "put_units"]
