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
    chance: dict[str, float] = field(default_factory=lambda: {c: 0.0 for c in CRITERIA})  # summed chance shares

    def as_row(self, with_chance: bool = False) -> dict[str, float]:
        """Counts as a table row; ``with_chance`` adds ``chance_<criterion>`` (the acts' summed chance
        shares, for ``analysis.chance.lift``)."""
        row: dict[str, float] = {"acts": self.acts}
        row.update({m: self.methods[m] for m in METHODS})
        row.update({c: self.criteria[c] for c in CRITERIA})
        if with_chance:
            row.update({f"chance_{c}": round(float(self.chance[c]), 6) for c in CRITERIA})
        return row


def summarise(acts: list[CombiningAct]) -> EpisodeCounts:
    out = EpisodeCounts()
    for a in acts:
        out.acts += 1
        out.methods[a.method] += 1
        for c in CRITERIA:
            out.criteria[c] += int(bool(a.criteria.get(c, False)))
            out.chance[c] += float(a.chance.get(c, 0.0))
    return out
