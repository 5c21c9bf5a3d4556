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

A larger cup lowered over a smaller one (or over a structure) swallows it: the cup that stayed
where it was gets the moved one as its new parent. The moved unit is then the cup that moved (its
position changed by more than ``MOVED_XY``, the other's did not), put over the one that stayed
(relation "over"): a single cup over a single cup is a pairing, over a structure a pot; never a
subassembly of the cups that did not move.

An act after which no cup has a new parent (a cup dropped on the table, a cup taken out) is not
a combining act: ``classify_act`` returns None for it.
"""

from __future__ import annotations

from dataclasses import dataclass, field

PAIRING, POT, SUBASSEMBLY = "pairing", "pot", "subassembly"
MOVED_XY = 0.02  # [m] a cup whose centre moved less than this over the table stayed where it was


@dataclass(frozen=True)
class CombiningAct:
    """One combining act: ``unit`` (the moved cup first, then what it carried) into ``recipient``."""

    method: str  # PAIRING, POT or SUBASSEMBLY
    unit: tuple[str, ...]  # moved cup, then the cups inside / on it
    recipient: str  # the cup the moved cup now sits in or on (its new parent)
    relation: str  # "inside", "on", or "over" (a larger cup lowered over the recipient)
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
        recipient = after.parent[m]
        relation = after.relation.get(m) or "inside"
        if recipient in before.cups and not _moved(before, after, m) and _moved(before, after, recipient):
            # the new parent came over m: it is the moved unit, m's structure the recipient
            m, recipient, relation = recipient, _root(before, m), "over"
        unit = (m, *[d for d in before.descendants(m) if d != recipient and recipient not in before.ancestors(d)])
        rec_tree = _tree(before, _root(before, recipient)) if recipient in before.cups else (recipient,)
        rec_tree = tuple(c for c in rec_tree if c not in unit)
        if len(unit) >= 2:
            method = SUBASSEMBLY
        elif len(rec_tree) >= 2:
            method = POT
        else:
            method = PAIRING
        acts.append(CombiningAct(method, unit, recipient, relation, rec_tree))
    return acts


def _moved(before, after, c: str) -> bool:
    """Did cup c's centre move over the table between the two states?"""
    a = before.cups[c].position[:2]
    b = after.cups[c].position[:2]
    return float(((a[0] - b[0]) ** 2 + (a[1] - b[1]) ** 2) ** 0.5) >= MOVED_XY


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
