"""What the child learned: the cell-assembly structure after watching, and the per-tick trace.

Links through CAs of other kinds (visible CAs, releases, reaches) are left out when the order is
read: those states recur during the task (the cups stand still between steps, the hand comes back
to rest) and their links point both ways.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .precedence import read_order
from .weights import SaliencyWeights

PAPER_KINDS = ("shape", "grasp", "carry", "nest")  # the hidden CAs of the paper's Figure 4


@dataclass
class Trace:
    """Per-tick record of the attention layer and CA activities (for the figures)."""

    t: list = field(default_factory=list)
    focus: list = field(default_factory=list)
    V_SA: list = field(default_factory=list)
    V_SA_O: list = field(default_factory=list)
    V_I: list = field(default_factory=list)
    V_T: list = field(default_factory=list)
    V_CA: list = field(default_factory=list)

    def arrays(self) -> dict[str, np.ndarray]:
        m = max((len(v) for v in self.V_CA), default=0)
        ca = np.zeros((len(self.V_CA), m))
        for k, v in enumerate(self.V_CA):
            ca[k, : len(v)] = v
        return dict(t=np.array(self.t), focus=np.array(self.focus, int), V_SA=np.array(self.V_SA),
                    V_SA_O=np.array(self.V_SA_O), V_I=np.array(self.V_I), V_T=np.array(self.V_T), V_CA=ca)


@dataclass
class LearnedStructure:
    """The CA structure after watching: one row per CA, in order of construction."""

    object_ids: tuple[str, ...]
    kinds: list[str]  # event kind of each CA
    visible: np.ndarray  # (m,) bool: visible CA (first parsing) or hidden (event)
    members: np.ndarray  # (m, n) bool
    created_t: np.ndarray  # (m,) [s]
    location: np.ndarray  # (m, 3) [m] where it was made
    W_P: np.ndarray  # (m, m) precedence weights, W_P[j, i] = w_ji
    V: np.ndarray  # (m,) final activities
    weights: SaliencyWeights | None = None
    trace: dict[str, np.ndarray] = field(default_factory=dict)
    # what each CA copied of its location when it was made (6.2: a CA is grounded in the
    # recognition network of the objects there): (m, n, 3) positions [m], (m, n) container index
    # of each nested object (-1: none). Empty when not known (an older record).
    member_position: np.ndarray = field(default_factory=lambda: np.zeros((0, 0, 3)))
    container: np.ndarray = field(default_factory=lambda: np.zeros((0, 0), int))

    def __len__(self) -> int:
        return len(self.kinds)

    def describe(self, i: int) -> str:
        names = [self.object_ids[k] for k in np.flatnonzero(self.members[i])]
        return f"{self.kinds[i]}({', '.join(names)})"

    def hidden(self, kinds: tuple[str, ...] = PAPER_KINDS) -> np.ndarray:
        """Indices of hidden CAs of the given kinds, in order of construction."""
        return np.array([i for i in range(len(self)) if not self.visible[i] and self.kinds[i] in kinds], int)

    def precedence_order(self, kinds: tuple[str, ...] = PAPER_KINDS) -> np.ndarray:
        """The hidden CAs of ``kinds`` ordered by their precedence weights alone (first first),
        read from the links among them (:func:`~seriate.model.precedence.read_order`)."""
        idx = self.hidden(kinds)
        if idx.size == 0:
            return idx
        return idx[read_order(self.W_P[np.ix_(idx, idx)])]

    def demonstrated_order(self, kinds: tuple[str, ...] = PAPER_KINDS) -> list[str]:
        """The demonstrated steps read back from the precedence weights, e.g.
        ``["shape(caretaker.right_hand)", "grasp(caretaker.right_hand, cup0)", ...]``; consecutive
        CAs describing the same step are one step."""
        steps: list[str] = []
        for i in self.precedence_order(kinds):
            d = self.describe(int(i))
            if not steps or steps[-1] != d:
                steps.append(d)
        return steps

    def demonstrated_steps(self, kinds: tuple[str, ...] = ("grasp", "carry", "nest"),
                           cups: tuple[str, ...] | None = None) -> list[tuple[str, frozenset]]:
        """The order read back as (kind, cups) pairs: which cups each step involved, whatever the
        hand (``cups``: the ids that are cups, default those named ``cup*``); consecutive equal
        steps are one step."""
        cups = cups if cups is not None else tuple(o for o in self.object_ids if o.startswith("cup"))
        steps: list[tuple[str, frozenset]] = []
        for i in self.precedence_order(kinds):
            step = (self.kinds[i], frozenset(self.object_ids[k] for k in np.flatnonzero(self.members[i])
                                             if self.object_ids[k] in cups))
            if not steps or steps[-1] != step:
                steps.append(step)
        return steps

    def summary(self) -> list[str]:
        lines = []
        for i in range(len(self)):
            tag = "visible" if self.visible[i] else "hidden "
            lines.append(f"CA{i:<3d} {tag} t={self.created_t[i]:6.2f}s  {self.describe(i)}")
        return lines
