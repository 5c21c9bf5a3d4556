"""Counts of methods and criteria per episode, and their frequencies over many episodes."""

from __future__ import annotations

from dataclasses import dataclass, field

from .acts import PAIRING, POT, SUBASSEMBLY, CombiningAct
from .criteria import CONTIGUITY, PROXIMITY, SIZE

METHODS = (PAIRING, POT, SUBASSEMBLY)
CRITERIA = (PROXIMITY, CONTIGUITY, SIZE)


@dataclass
class EpisodeCounts:
    """Combining acts of one episode by method, and choices by criterion."""

    acts: int = 0
    methods: dict[str, int] = field(default_factory=lambda: {m: 0 for m in METHODS})
    criteria: dict[str, int] = field(default_factory=lambda: {c: 0 for c in CRITERIA})

    def as_row(self) -> dict[str, int]:
        row = {"acts": self.acts}
        row.update({m: self.methods[m] for m in METHODS})
        row.update({c: self.criteria[c] for c in CRITERIA})
        return row


def summarise(acts: list[CombiningAct]) -> EpisodeCounts:
    out = EpisodeCounts()
    for a in acts:
        out.acts += 1
        out.methods[a.method] += 1
        for c in CRITERIA:
            out.criteria[c] += int(bool(a.criteria.get(c, False)))
    return out
