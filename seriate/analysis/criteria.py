"""Which criterion a choice of cups fits: proximity, contiguity, size (paper, section 1).

Greenfield et al. (1972): the youngest children pair cups by *proximity* ("same side of the
table with the moving hand"), 16- to 24-month-olds by *contiguity* ("never reach behind a nearer
cup to use a more distant cup"), 28- to 36-month-olds by *size*. For one combining act, from the
world state before it and where the moving hand started:

- proximity: the moved cup and the recipient both lie on the moving hand's side of the actor's
  midline (a cup within ``MIDLINE_BAND`` of it counts for both sides);
- contiguity: neither the reach (hand start -> moved cup) nor the carry (moved cup ->
  recipient) passes a nearer free cup: no other free cup lies nearer the start than the goal
  within a corridor of its own rim radius plus ``CORRIDOR_MARGIN`` around the path;
- size: the moved cup is smaller than the recipient and no free cup has a size in between (the
  next size up among the cups still to be placed).

A cup is *free* when it is neither in the moved unit nor in the recipient's structure.
Positions are world (x, y) [m]; cup index 0 is the smallest.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..robots import cup_spec
from .acts import CombiningAct

MIDLINE_BAND = 0.02  # [m] cups this close to the actor's midline are on both sides
CORRIDOR_MARGIN = 0.02  # [m] added to a cup's rim radius: the path passes it within this
PROXIMITY, CONTIGUITY, SIZE = "proximity", "contiguity", "size"


@dataclass(frozen=True)
class Criteria:
    proximity: bool
    contiguity: bool
    size: bool

    def as_dict(self) -> dict[str, bool]:
        return {PROXIMITY: bool(self.proximity), CONTIGUITY: bool(self.contiguity), SIZE: bool(self.size)}


def _xy(state, name: str) -> np.ndarray:
    return np.asarray(state.cups[name].position[:2], dtype=float)


def on_side(y_rel: float, hand: str, left_sign: float) -> bool:
    """Is a point ``y_rel`` [m] from the midline (world Y) on ``hand``'s side of the actor?

    left_sign: +1 if the actor's left is world +Y (the caretaker), -1 if it is -Y (the child)."""
    s = y_rel * left_sign
    if abs(s) <= MIDLINE_BAND:
        return True
    return s > 0 if hand == "left" else s < 0


def passes_nearer(start: np.ndarray, goal: np.ndarray, others: dict[str, np.ndarray]) -> list[str]:
    """The cups of ``others`` (name -> (x, y)) a straight path from ``start`` to ``goal`` reaches past."""
    start, goal = np.asarray(start, dtype=float), np.asarray(goal, dtype=float)
    d = goal - start
    L = float(np.linalg.norm(d))
    out = []
    if L < 1e-9:
        return out
    u = d / L
    for name, c in others.items():
        c = np.asarray(c, dtype=float)
        along = float((c - start) @ u)
        if along <= 0.0 or along >= L:
            continue
        off = float(np.linalg.norm((c - start) - along * u))
        if off <= cup_spec(int(name[3:])).rim_radius + CORRIDOR_MARGIN and np.linalg.norm(c - start) < L:
            out.append(name)
    return out


def choice_criteria(before, act: CombiningAct, hand: str, hand_xy, left_sign: float,
                    midline_y: float = 0.0) -> Criteria:
    """The criteria the cups chosen in ``act`` fit (state ``before`` the act; hand side and start)."""
    busy = set(act.unit) | set(act.recipient_tree)
    free = {c: _xy(before, c) for c in before.cups if c not in busy}
    a, r = _xy(before, act.target), _xy(before, act.recipient)
    prox = (on_side(a[1] - midline_y, hand, left_sign) and on_side(r[1] - midline_y, hand, left_sign))
    start = np.asarray(hand_xy, dtype=float)[:2]
    contig = not passes_nearer(start, a, free) and not passes_nearer(a, r, free)
    ia, ir = before.cups[act.target].index, before.cups[act.recipient].index
    between = [c for c in free if ia < before.cups[c].index < ir]
    size = ia < ir and not between
    return Criteria(prox, contig, size)


def with_criteria(act: CombiningAct, before, hand: str, hand_xy, left_sign: float,
                  midline_y: float = 0.0) -> CombiningAct:
    """``act`` with its ``criteria`` filled in, and the ``chance`` of each (the share of the choices
    possible in ``before`` that fit it: ``chance.py``)."""
    from dataclasses import replace

    from .chance import choice_chance

    return replace(act, criteria=choice_criteria(before, act, hand, hand_xy, left_sign, midline_y).as_dict(),
                   chance=choice_chance(before, act, hand, hand_xy, left_sign, midline_y))
