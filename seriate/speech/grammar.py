"""The caretaker's small grammar (issue 16, after Greenfield's parallel of action and sentence
structures): every sentence is a tuple of word forms (the word learner's utterance format).

- look:        "look at the small red cup"
- put:         "put the red cup in the blue cup"                     (a pairing: verb, object, place)
- conjunction: "put the red cup and the green cup in the blue cup"   (several cups into one: a pot)
- relative:    "put the yellow cup with the red cup in it in the big cup"   (a unit moves: a subassembly)

Colour words are the cups' own (``seriate.robots.cups.CUP_COLOURS``). Size words are relative to
the cups on the table: in a look sentence "small" (below the median size of the table's cups) or
"big" (above; the median cup of an odd number gets none); in a put sentence the moved cup is
"smaller" and the recipient "bigger" (comparing the two cups of the sentence).
"""

from __future__ import annotations

from dataclasses import dataclass

COLOUR, SIZE = "colour", "size"  # what a put sentence names its cups by
NOUN = "cup"
#: words about nothing in view (speech.noise): colours no cup has, objects not on the table
DISTRACTOR_COLOURS = ("orange", "pink", "white", "black", "brown")
DISTRACTOR_NOUNS = ("ball", "dog", "spoon", "block", "hat")


@dataclass(frozen=True)
class CupView:
    """What the grammar needs of one cup: its name, colour word and size index (0 smallest)."""

    name: str
    colour: str
    index: int


def size_word(cup: CupView, table: list[CupView]) -> str | None:
    """"small" / "big" relative to the cups on the table (None for the median of an odd number)."""
    sizes = sorted(c.index for c in table)
    n = len(sizes)
    rank = sizes.index(cup.index)
    if 2 * rank + 1 < n:
        return "small"
    if 2 * rank + 1 > n:
        return "big"
    return None


def cup_words(cup: CupView, table: list[CupView], by: str = COLOUR, other: CupView | None = None) -> tuple[str, ...]:
    """A noun phrase for ``cup``: "the red cup" (by colour), or by size: "the smaller cup" when
    compared with ``other`` (the other cup of the sentence), "the small cup" when not."""
    if by == COLOUR:
        return ("the", cup.colour, NOUN)
    if other is not None:
        return ("the", "smaller" if cup.index < other.index else "bigger", NOUN)
    s = size_word(cup, table)
    return ("the", s, NOUN) if s else ("the", cup.colour, NOUN)


def look_sentence(cup: CupView, table: list[CupView]) -> tuple[str, ...]:
    """"look at the small red cup" (the size word left out for the median cup)."""
    s = size_word(cup, table)
    return ("look", "at", "the", *((s,) if s else ()), cup.colour, NOUN)


def unit_words(unit: list[CupView], table: list[CupView], by: str, other: CupView | None) -> tuple[str, ...]:
    """The moved unit: a single cup, or "the yellow cup with <the cup inside> in it" (a relative
    clause, embedded once per level of the unit: unit[0] outermost, unit[1] directly inside it,
    ...). The head of the clause is named by its colour: the outer cup is the one in view, the
    one the child attends as the unit moves (the cups inside it are hidden)."""
    if len(unit) == 1:
        return cup_words(unit[0], table, by, other)
    return ("the", unit[0].colour, NOUN, "with", *unit_words(unit[1:], table, COLOUR, None), "in", "it")


def put_sentence(units: list[list[CupView]], recipient: CupView, table: list[CupView],
                 by: str = COLOUR) -> tuple[str, ...]:
    """"put <unit> [and <unit> ...] in <recipient>": one unit is a pairing's sentence, several a
    conjunction (a pot), a unit of several cups a relative clause (a subassembly)."""
    words: list[str] = ["put"]
    for k, unit in enumerate(units):
        if k:
            words.append("and")
        words += unit_words(unit, table, by, recipient if by == SIZE else None)
    words.append("in")
    single = len(units) == 1 and len(units[0]) == 1  # compared with one cup: "the bigger cup"
    words += cup_words(recipient, table, by, units[0][0] if by == SIZE and single else None)
    return tuple(words)


#: the structure words of a put sentence (the rest are its noun phrases' words)
PUT, IN, AND, WITH, IT = "put", "in", "and", "with", "it"
STRUCTURE_WORDS = (PUT, IN, AND, WITH, IT)


class ParseError(ValueError):
    """A put sentence not of the grammar's form."""


@dataclass(frozen=True)
class PutParse:
    """A put sentence read back: ``units`` each a tuple of noun phrases (a single cup: one phrase;
    a relative clause: its head, then the cup inside it, ..., outermost first, as
    :func:`unit_words` says them), ``recipient`` the recipient's phrase."""

    units: tuple[tuple[tuple[str, ...], ...], ...]
    recipient: tuple[str, ...]

    @property
    def conjunction(self) -> bool:
        return len(self.units) > 1

    @property
    def relative(self) -> bool:
        return any(len(u) > 1 for u in self.units)


def parse_put(words: tuple[str, ...]) -> PutParse:
    """The inverse of :func:`put_sentence` (parsing only):

        sentence := "put" unit ("and" unit)* "in" phrase
        unit     := phrase ["with" unit "in" "it"]
        phrase   := one or more words that are not structure words

    ParseError (with what is missing) for anything else."""
    said = " ".join(words)
    if not words or words[0] != PUT:
        raise ParseError(f'"{said}" is not a put sentence')
    pos = [1]

    def peek() -> str | None:
        return words[pos[0]] if pos[0] < len(words) else None

    def expect(w: str, what: str) -> None:
        if peek() != w:
            raise ParseError(f'"{said}": {what}')
        pos[0] += 1

    def phrase(what: str) -> tuple[str, ...]:
        start = pos[0]
        while peek() is not None and peek() not in STRUCTURE_WORDS:
            pos[0] += 1
        if pos[0] == start:
            raise ParseError(f'"{said}": {what}')
        return tuple(words[start:pos[0]])

    def unit() -> tuple[tuple[str, ...], ...]:
        head = phrase("name the cup to put (put the <cup> in the <cup>)")
        if peek() != WITH:
            return (head,)
        pos[0] += 1
        inner = unit()
        expect(IN, 'a relative clause ends "... with the <cup> in it"')
        expect(IT, 'a relative clause ends "... with the <cup> in it"')
        return (head, *inner)

    units = [unit()]
    while peek() == AND:
        pos[0] += 1
        units.append(unit())
    expect(IN, "say where to put it (put the <cup> in the <cup>)")
    recipient = phrase("name the cup to put it in (put the <cup> in the <cup>)")
    if peek() is not None:
        raise ParseError(f'"{said}": "{" ".join(words[pos[0]:])}" after the recipient is not of the form '
                         f'"put the <cup> [and the <cup> ...] in the <cup>"')
    return PutParse(tuple(units), recipient)


def distractor_sentence(rng) -> tuple[str, ...]:
    """A sentence about nothing in view (speech.noise): "look at the orange ball"."""
    return ("look", "at", "the", str(rng.choice(DISTRACTOR_COLOURS)), str(rng.choice(DISTRACTOR_NOUNS)))
