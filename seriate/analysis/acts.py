"""Combining acts read from the world-state log, named by Greenfield et al.'s three methods.

The paper's introduction (after Greenfield et al., 1972): (1) *pairing*: a single cup is placed
in or on a second cup; (2) *pot*: two or more cups are placed in or on another cup, one by one;
(3) *subassembly*: a previously built structure of two or more cups is moved as a unit in or on
another cup or cup structure. Each act is judged from two world states (the CSW before the
grasp and after the release), never from what the actor intended:

- the moved unit is the cup whose parent changed to another cup, with everything that was
  inside or on it before (its descendants in the nesting forest);
- a unit of two or more cups is a subassembly; a single cup put into or onto a structure that
  already held two or more cups (the recipient's whole tree before the act) adds to a pot; a
  single cup put into or onto a single cup is a pairing.

An act after which no cup has a new parent (a cup dropped on the table, a cup taken out) is not
a combining act: ``classify_act`` returns None for it.
"""

from __future__ import annotations

from dataclasses import dataclass, field

PAIRING, POT, SUBASSEMBLY = "pairing", "pot", "subassembly"


@dataclass(frozen=True)
class CombiningAct:
    """One combining act: ``unit`` (the moved cup first, then what it carried) into ``recipient``."""

    method: str  # PAIRING, POT or SUBASSEMBLY
    unit: tuple[str, ...]  # moved cup, then the cups inside / on it
    recipient: str  # the cup the moved cup now sits in or on (its new parent)
    relation: str  # "inside" or "on"
    recipient_tree: tuple[str, ...]  # the recipient's whole structure before the act (root first)
    criteria: dict = field(default_factory=dict)  # criterion name -> bool (filled by criteria.py)
    chance: dict = field(default_factory=dict)  # criterion name -> share of the possible choices (chance.py)

    @property
    def target(self) -> str:
        return self.unit[0]


def _root(state, name: str) -> str:
    anc = state.ancestors(name)
    return anc[-1] if anc else name


def _tree(state, root: str) -> tuple[str, ...]:
    return (root, *state.descendants(root))


def combining_acts(before, after) -> list[CombiningAct]:
    """Every combining act between two world states (normally zero or one)."""
    acts = []
    moved = [c for c in after.cups
             if after.parent.get(c) is not None and after.parent.get(c) != before.parent.get(c)]
    # a cup carried inside a moved unit keeps its parent; keep only the units' tops
    tops = [c for c in moved if not any(c in before.descendants(o) for o in moved if o != c)]
    for m in tops:
        unit = (m, *before.descendants(m))
        recipient = after.parent[m]
        rec_tree = _tree(before, _root(before, recipient)) if recipient in before.cups else (recipient,)
        rec_tree = tuple(c for c in rec_tree if c not in unit)
        if len(unit) >= 2:
            method = SUBASSEMBLY
        elif len(rec_tree) >= 2:
            method = POT
        else:
            method = PAIRING
        acts.append(CombiningAct(method, unit, recipient, after.relation.get(m) or "inside", rec_tree))
    return acts


def classify_act(before, after) -> CombiningAct | None:
    """The combining act between two states, or None if no cup was combined with another."""
    acts = combining_acts(before, after)
    return acts[0] if acts else None


def classify_acts(states: list) -> list[CombiningAct]:
    """Combining acts along a log of world states, one state per act boundary, in time order."""
    out: list[CombiningAct] = []
    for before, after in zip(states, states[1:]):
        out += combining_acts(before, after)
    return out
