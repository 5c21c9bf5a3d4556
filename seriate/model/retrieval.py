"""Retrieval of the time structure (section 5.4.1, eqs. 16, 17) under the three models of section 7.

**Goals.** The target states of the task are the hidden CAs of the nested state: "nest" (a cup
vanished into another) and "contact" (the carried cup met the recipient; the only trace of a
step in which the nested cup stayed in view). For each, in order of construction, the sub-goals that
precede it are read from the structure: the CAs of the same step (made after the previous
target state) for shaping the hand, grasping and carrying. The grasp CA's cups are the moved
unit (a grasp whose cups can go into another of the target state's cups first; when no grasp
event was learned, the last CA of that step in which the hand was with part
of the target state's cups), with the cups earlier steps put into them (hidden inside the
grasped cup, they are out of view, not out of the hand). The recipient is the cup the unit went into (the smallest larger
cup of the target state; a cup that only stood next to it is co-located but not combined) with
the cups combined with it before. A target state seen again with the same unit is one goal. A :class:`Goal` keeps the CA indices of
each node and the precedence weight of each link (learned ``W_P``, normalised by the strongest
link; a link that construction order implies but learning left below ``theta_w`` gets
``w_floor``: "precedence is encoded in the relative order between the construction of the CAs").

**Activity during retrieval (eq. 16).** ``V_i = F(S^F_i + S^P_i + tau V_i(t-1))``, with the
bipolar sigmoid of the memory units. ``S^F_i`` is the feature satisfaction of node i against
the world as the child perceives it now (a :class:`Percept`); ``S^P_i`` (eq. 17) is
``H(A/B, theta_p) V^SA-O_i`` with ``A/B = min(Theta_i I, Sum) / max(Theta_i I, Sum)``, ``Sum`` over
the predecessors j in ``P_i`` of ``w_ji V_j S^F_j`` (only satisfied predecessors count, which forces
the system to act externally), and ``Theta_i = sum_j w_ji V*``, V* the steady activity of a
satisfied CA (the products w_ji V_j of a satisfied CA_i).

**States.** A node not satisfied but active is a sub-goal: *achievable* when its precedence
constraints are met (``S^P > 0``) or when it differs from the world in one dimension only (shaping
the hand is a rotation), *postponed* otherwise. An achievable node sends a motor command if it
is immediately achievable, else it calls back its predecessors; a postponed one calls back its
predecessors (call-back = their top-down saliency ``V^SA-O`` set to 1 at the next tick).

**External constraints (6.1).** First come, first served: the goal first activated sets the
target cup, the recipient and the hand. Continuity of action: once a cup is acted on, the
commands continue on it until the goal is satisfied (or the act fails).

**Models (section 7).**
- ``forward``: bottom-up; no stored goal is primed. Activity enters through the visible CAs of
  what the child sees; the target is the most salient single cup (saliency and least effort:
  nearness to a hand), the recipient the nearest other cup; goals are satisfied in the order
  they become active. Activity enters only through satisfied visible CAs, so only cups that
  stand alone, as first seen, are targets or recipients.
- ``callback``: starts from a hidden target state retrieved from long-term memory (strongest
  first: its activity at the end of the demonstration, with retrieval noise) and calls back its
  predecessors; after one goal is achieved, another. Its targets, like the forward model's, are
  cups that satisfy their visible CA: a structure built before is not an object to it.
- ``mcs``: multiple constraint satisfaction. A higher level stores the target states; before
  acting, the whole sequence is simulated internally (each goal's unit and recipient must exist
  as structures when its turn comes); then action reduces the distance between the final goal
  and the world, the next unsatisfied goal of the simulated sequence at a time, re-simulating
  from what it sees after a failed act (and trying it with the other hand). When no order meets
  every stored target state (one was learned wrong), it meets all but one.

Nothing here reads the simulator: the inputs are the learned structure and Percepts.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..configbase import validate
from ..imitation.config import MODELS, RetrievalConfig
from ..errors import ConfigError
from .units import F_mem, H_threshold

CHAIN = ("shape", "grasp", "carry", "nest")
SHAPE, GRASP, CARRY, NEST = range(4)
TARGET_KINDS = ("nest", "contact")
NEST_WAIT = 10  # retrieval ticks after a carry within which its target state must be perceived


@dataclass(frozen=True)
class Goal:
    """One stored target state and its sub-goals (CA indices per node of ``CHAIN``)."""

    k: int
    cas: tuple[tuple[int, ...], ...]  # CA indices of the shape, grasp, carry and nest nodes
    links: tuple[float, ...]  # normalised weight of visible->shape, shape->grasp, grasp->carry, carry->nest
    unit: tuple[str, ...]  # learned cup ids moved, largest (the outer, grasped one) first
    recipient: tuple[str, ...]  # learned cup ids of the recipient structure, largest first
    strength: float  # activity of the target-state CA when the demonstration ended
    created_t: float  # [s] when the target state was learned

    @property
    def top(self) -> str:
        return self.unit[0]

    @property
    def into(self) -> str:
        """The cup of the recipient structure the unit went into (its smallest)."""
        return self.recipient[-1]

    def describe(self) -> str:
        return f"{'+'.join(reversed(self.unit))} into {'+'.join(reversed(self.recipient))}"


def _cups(structure, i: int, cup_ids: set[str]) -> frozenset[str]:
    return frozenset(structure.object_ids[k] for k in np.flatnonzero(structure.members[i])
                     if structure.object_ids[k] in cup_ids)


def _has_hand(structure, i: int, cup_ids: set[str]) -> bool:
    return any(structure.object_ids[k] not in cup_ids for k in np.flatnonzero(structure.members[i]))


def extract_goals(structure, cup_ids, sizes: dict[str, float], cfg: RetrievalConfig | None = None) -> list[Goal]:
    """The target states of a learned structure with their sub-goals, in order of construction.

    cup_ids: the object ids the child perceived as cups; sizes: their perceived sizes (for the
    order within a unit: the largest cup of a unit is its outer one)."""
    cfg = cfg or RetrievalConfig()
    cup_ids = set(cup_ids)
    m = len(structure)
    W = np.clip(np.asarray(structure.W_P, dtype=float), 0.0, None)
    wmax = float(W.max()) if W.size and W.max() > 0 else 1.0
    Wn = W / wmax
    t = np.asarray(structure.created_t, dtype=float)
    hidden = [i for i in range(m) if not structure.visible[i]]
    targets = [i for i in hidden if structure.kinds[i] in TARGET_KINDS and len(_cups(structure, i, cup_ids)) >= 2]
    by_size = lambda names: tuple(sorted(names, key=lambda c: -sizes.get(c, 0.0)))  # noqa: E731
    goals: list[Goal] = []
    prev_t, prev_unit, combined = -math.inf, frozenset(), set()
    contents: dict[str, set[str]] = {}  # cup -> the cups earlier steps put into it
    for i in sorted(targets, key=lambda i: (t[i], i)):
        cups = _cups(structure, i, cup_ids)
        window = [j for j in hidden if prev_t <= t[j] <= t[i] and j != i]
        grasps = [j for j in window if structure.kinds[j] == "grasp" and _has_hand(structure, j, cup_ids)
                  and 0 < len(_cups(structure, j, cup_ids)) and _cups(structure, j, cup_ids) < cups]
        if not grasps:  # no grasp event seen: the last state of the hand with part of the target
            first_all = min((t[j] for j in window if _cups(structure, j, cup_ids) >= cups), default=t[i])
            grasps = [j for j in window if t[j] <= first_all and structure.kinds[j] != "release"
                      and _has_hand(structure, j, cup_ids)
                      and 0 < len(_cups(structure, j, cup_ids)) and _cups(structure, j, cup_ids) < cups]
            grasps = [max(grasps, key=lambda j: (t[j], j))] if grasps else []
        if not grasps:
            continue
        # a grasp of the unit moved by the previous step is that step seen again, not this one
        grasps = [j for j in grasps if _cups(structure, j, cup_ids) != prev_unit] or grasps

        def fits(j: int) -> bool:  # a smaller cup goes into a larger one: the grasped unit's outer
            u = _cups(structure, j, cup_ids)  # cup is smaller than some cup it joins
            top_size = max(sizes.get(c, 0.0) for c in u)
            return any(sizes.get(c, 0.0) > top_size for c in cups - u)
        g = max(grasps, key=lambda j: (fits(j), Wn[j, i], t[j]))
        unit = _cups(structure, g, cup_ids)
        if unit == prev_unit:  # the same step seen again
            continue
        # the grasped (outer) cup: the one no earlier step put into another cup of the unit, else
        # the largest (perceived sizes of neighbouring cups can be nearly equal)
        inner = {k for c in unit for k in contents.get(c, ())}
        top = by_size([c for c in unit if c not in inner] or unit)[0]
        # the cup it went into: the smallest larger one of the target state (else, a tower, the
        # largest); cups merely standing next to it belong to the recipient only once combined
        rest = [c for c in cups - unit]
        larger = [c for c in rest if sizes.get(c, 0.0) > sizes.get(top, 0.0)]
        into = min(larger, key=lambda c: sizes.get(c, 0.0)) if larger else (
            max(rest, key=lambda c: sizes.get(c, 0.0)) if rest else None)
        if into is None:
            continue
        # the unit moves with whatever earlier steps put into it: a cup hidden inside the grasped
        # one is missing from the grasp CA (out of view), not from the hand
        moved, todo = set(unit), list(unit)
        while todo:
            for k in contents.get(todo.pop(), ()):
                if k not in moved and k != into:
                    moved.add(k)
                    todo.append(k)
        if goals and set(goals[-1].unit) == moved and goals[-1].into == into:  # seen again, in part
            continue
        recipient = frozenset({into} | {c for c in rest if c in combined and c not in moved})
        g_t = min(t[j] for j in grasps if _cups(structure, j, cup_ids) == unit)
        shapes = tuple(j for j in window if t[j] <= g_t and _has_hand(structure, j, cup_ids)
                       and (structure.kinds[j] == "shape" or structure.kinds[j] == "rotate"))
        grasp_cas = tuple(j for j in grasps if _cups(structure, j, cup_ids) == unit)
        carries = tuple(j for j in window if structure.kinds[j] == "carry" and t[j] >= g_t
                        and _cups(structure, j, cup_ids) >= unit)
        cas = (shapes, grasp_cas, carries, (i,))
        links = [1.0]  # visible -> shape: the first parsing feeds every step
        for a, b in zip(cas, cas[1:]):
            w = max((Wn[x, y] for x in a for y in b), default=0.0)
            links.append(w if w > cfg.theta_w else cfg.w_floor)
        outer_first = tuple([top] + [c for c in by_size(moved) if c != top])
        goals.append(Goal(len(goals), cas, tuple(links), outer_first, by_size(recipient),
                          float(structure.V[i]), float(t[i])))
        prev_t, prev_unit = t[i], unit
        combined |= moved | {into}
        contents.setdefault(into, set()).update(moved)
    return goals


# ------------------------------------------------------------------------------------ percepts
@dataclass
class Percept:
    """The world as the child perceives it now, in the learned object ids.

    parent: perceived nesting forest over cups (None: standing on the table); visible: seen now;
    position: [m] perceived centre (a hidden cup: its container's); saliency: bottom-up
    saliency of each cup now; hands: palm position [m] per side; held: the cup each hand
    holds (the child's own grip); shaped: whether each hand is shaped for a grasp."""

    t: float
    parent: dict[str, str | None]
    visible: dict[str, bool]
    position: dict[str, np.ndarray]
    hands: dict[str, np.ndarray]
    held: dict[str, str | None] = field(default_factory=lambda: {"left": None, "right": None})
    shaped: dict[str, bool] = field(default_factory=lambda: {"left": False, "right": False})
    saliency: dict[str, float] = field(default_factory=dict)

    def children(self, c: str) -> list[str]:
        return [k for k, p in self.parent.items() if p == c]

    def tree(self, c: str) -> set[str]:
        out, todo = set(), [c]
        while todo:
            x = todo.pop()
            if x not in out:
                out.add(x)
                todo += self.children(x)
        return out

    def root(self, c: str) -> str:
        seen = {c}
        while self.parent.get(c) is not None and self.parent[c] not in seen:
            c = self.parent[c]
            seen.add(c)
        return c

    def alone(self, c: str) -> bool:
        """Does cup c satisfy its visible CA: seen, standing by itself, nothing in or on it?"""
        return bool(self.visible.get(c)) and self.parent.get(c) is None and not self.children(c) and \
            c not in self.held.values()

    def holding(self) -> str | None:
        for v in self.held.values():
            if v is not None:
                return v
        return None


@dataclass(frozen=True)
class Command:
    """A motor command: an action on the target (and recipient) cup with one hand."""

    action: str  # "shape", "grasp" or "carry"
    target: str  # learned id of the cup to act on (the unit's outer cup)
    recipient: str | None
    hand: str  # "left" or "right"
    goal: int
    t: float = 0.0

    def words(self) -> str:
        """The paper's wording, with the cups named as everywhere else (``urdf/cups/``: cup0 is the
        smallest), e.g. "shape the hand", "grasp cup0", "carry cup0 to cup1"."""
        if self.action == "shape":
            return "shape the hand"
        if self.action == "grasp":
            return f"grasp {self.target}"
        return f"carry {self.target} to {self.recipient}"


# ----------------------------------------------------------------------------- internal simulation
def _is_structure(parent: dict[str, str | None], cups: set[str], top: str) -> bool:
    """Can ``cups`` be acted on as the structure under ``top``: ``top`` stands on the table, holds
    no cup foreign to them, and is a structure if they are (a hidden cup the child lost track of
    does not undo a structure it built)."""
    if parent.get(top) is not None:
        return False
    tree, todo = set(), [top]
    while todo:
        x = todo.pop()
        if x not in tree:
            tree.add(x)
            todo += [k for k, p in parent.items() if p == x]
    return tree <= cups and len(tree) >= min(2, len(cups))


def _satisfied(parent: dict[str, str | None], goal: Goal) -> bool:
    """Is the goal's target state there: the unit (as a structure) inside the recipient's cup?"""
    cur, seen = goal.top, set()
    while parent.get(cur) is not None and cur not in seen:
        seen.add(cur)
        cur = parent[cur]
        if cur in goal.recipient:
            return True
    return False


def simulate(goals: list[Goal], parent: dict[str, str | None]) -> list[Goal] | None:
    """The MCS internal simulation: an order in which every unsatisfied goal can be achieved
    from ``parent`` (each goal's unit and recipient exist as free structures when its turn
    comes; earliest learned first among those possible), or None if there is none."""
    state = dict(parent)
    todo = [g for g in goals if not _satisfied(state, g)]
    plan: list[Goal] = []
    while todo:
        ready = [g for g in todo if _is_structure(state, set(g.unit), g.top)
                 and _is_structure(state, set(g.recipient), g.recipient[0])]
        if not ready:
            return None
        g = ready[0]
        state[g.top] = g.into
        plan.append(g)
        todo = [x for x in todo if x is not g and not _satisfied(state, x)]
    return plan


# ---------------------------------------------------------------------------------- the network
@dataclass
class Intention:
    """What the child is doing now (first come, first served; continuity of action)."""

    goal: Goal | None  # None: a forward-model act bound by saliency
    k: int  # goal index (-1 for forward acts)
    target: str
    recipient: str | None
    hand: str
    carried: bool = False  # a carry was commanded: the act is over once the arm is free again
    waited: int = 0  # ticks since the arm was free again after the carry


class Retrieval:
    """Eqs. 16 and 17 over the goal chains, with the model's way of choosing goals."""

    def __init__(self, goals: list[Goal], cups: list[str], model: str, cfg: RetrievalConfig | None = None,
                 seed: int = 0):
        cfg = cfg or RetrievalConfig()
        validate(cfg, prefix="retrieval.")
        if model not in MODELS:
            raise ConfigError(f"unknown retrieval model {model!r}: allowed {', '.join(MODELS)}")
        self.cfg, self.model, self.goals, self.cups = cfg, model, list(goals), list(cups)
        self.rng = np.random.default_rng(seed)
        n = max(1, len(self.goals))
        self.V = np.zeros((n, 4))  # eq. 16, per goal and chain node
        self.S_F = np.zeros((n, 4))
        self.S_P = np.zeros((n, 4))
        self.SAO = np.zeros((n, 4))
        self.callback = np.zeros((n, 4), bool)
        v = 0.0
        for _ in range(200):  # V* = F(1 + tau V*): steady activity of a satisfied CA
            v = float(F_mem(1.0 + cfg.tau * v))
        self.v_star = v
        self.intention: Intention | None = None
        self.done: list[int] = []  # goals achieved, in order
        self.failures = {g.k: 0 for g in self.goals}
        self.given_up: set[int] = set()
        self.forward_acts = 0
        self.plan: list[Goal] | None = None
        self.idle = 0
        self.finished = False
        self.log: list[dict] = []  # per tick: t, V (copy), command words
        # call-back model: retrieval strength of each stored target state (recency + noise)
        s = np.array([g.strength for g in self.goals], float) if self.goals else np.zeros(0)
        scale = max(float(s.max()), 1e-6) if s.size else 1.0
        self.strength = s / scale + cfg.goal_noise * self.rng.standard_normal(s.size)

    # -- choosing what to do --------------------------------------------------------------------
    def _nearest_hand(self, pc: Percept, c: str, recipient: str | None = None) -> str:
        """The hand nearest the act: the midpoint of target and recipient (least effort)."""
        pts = [pc.position.get(x) for x in (c, recipient) if x is not None]
        pts = [p for p in pts if p is not None and np.all(np.isfinite(p))]
        if not pts:
            return "right"
        p = np.mean(pts, axis=0)
        return min(pc.hands, key=lambda s: float(np.linalg.norm(pc.hands[s][:2] - p[:2])))

    def _choose(self, pc: Percept) -> Intention | None:
        cfg = self.cfg
        if self.model == "mcs":
            parent = {c: pc.parent.get(c) for c in self.cups}
            # sub-goals achieved before stay achieved for the higher level (it saw them done)
            pending = [g for g in self.goals if g.k not in self.given_up and g.k not in self.done]
            self.plan = simulate(pending, parent)
            if self.plan is None:  # no order satisfies them all: the most constraints that can be
                for g in reversed(pending):  # met, leaving out one goal (the latest learned first)
                    plan = simulate([x for x in pending if x is not g], parent)
                    if plan:
                        self.given_up.add(g.k)
                        self.plan = plan
                        break
            if not self.plan:
                return None
            g = self.plan[0]
            hand = self._nearest_hand(pc, g.top, g.into)
            if self.failures.get(g.k, 0) % 2 == 1:  # it failed with that hand: the other one tries
                hand = "left" if hand == "right" else "right"
            return Intention(g, g.k, g.top, g.into, hand)
        if self.model == "callback":
            order = sorted((g for g in self.goals if g.k not in self.given_up and g.k not in self.done),
                           key=lambda g: -self.strength[g.k])
            for g in order:
                if _satisfied(pc.parent, g):
                    continue
                if pc.alone(g.top) and g.into in pc.parent and g.into not in pc.tree(g.top):
                    return Intention(g, g.k, g.top, g.into, self._nearest_hand(pc, g.top, g.into))
                self.given_up.add(g.k)  # postponed: its target is not an object it can act on
            return None
        # forward: as many acts as target states were learned, bound by saliency
        if self.forward_acts >= max(1, len(self.goals)):
            return None
        singles = [c for c in self.cups if pc.alone(c)]
        if not singles:
            return None

        def effort(c):  # least effort: nearness to a hand [m]
            return min(float(np.linalg.norm(h[:2] - pc.position[c][:2])) for h in pc.hands.values())
        target = max(singles, key=lambda c: pc.saliency.get(c, 0.0) - effort(c))
        others = [c for c in singles if c != target]  # only what satisfies its visible CA
        if not others:
            return None
        rec = min(others, key=lambda c: float(np.linalg.norm(pc.position[c][:2] - pc.position[target][:2])))
        self.forward_acts += 1
        proto = self.goals[min(self.forward_acts - 1, len(self.goals) - 1)] if self.goals else None
        return Intention(proto, -1 if proto is None else proto.k, target, rec, self._nearest_hand(pc, target, rec))

    # -- eqs. 16 and 17 ---------------------------------------------------------------------------
    def _feature_satisfaction(self, pc: Percept) -> np.ndarray:
        """S^F per goal node: 1 when the world as perceived shows that node's state."""
        S = np.zeros_like(self.S_F)
        it = self.intention
        for g in self.goals:
            row = S[g.k]
            if _satisfied(pc.parent, g) and g.k in self.done:
                row[:] = 1.0
                continue
            if it is None or it.k != g.k:
                continue
            hand, tgt = it.hand, it.target
            held = pc.held.get(hand) == tgt
            row[SHAPE] = 1.0 if pc.shaped.get(hand) or held else 0.0
            row[GRASP] = 1.0 if held else 0.0
            near = it.recipient is not None and held and tgt in pc.position and it.recipient in pc.position \
                and float(np.linalg.norm(pc.position[tgt][:2] - pc.position[it.recipient][:2])) < 0.03
            row[CARRY] = 1.0 if near else 0.0
            nested = (it.recipient is not None and not held and tgt != it.recipient
                      and pc.root(tgt) == pc.root(it.recipient))
            row[NEST] = 1.0 if nested else 0.0
        return S

    def tick(self, pc: Percept, busy: bool = False) -> Command | None:
        """One retrieval tick on the percept; a motor command when one is due (not while ``busy``
        executing the previous one: continuity of action)."""
        cfg = self.cfg
        if self.finished or not self.goals:
            self.finished = True
            return None
        if self.intention is None and not busy:
            self.intention = self._choose(pc)
            if self.intention is None:
                self.idle += 1
                if self.idle >= cfg.idle_ticks:
                    self.finished = True
        it = self.intention
        self.S_F = self._feature_satisfaction(pc)
        # V^SA-O: the intended goal's nodes are attended (MCS: the whole chain, intentionality);
        # call-back model: the target state, then what it calls back; forward: what is seen
        SAO = self.callback.astype(float)
        if it is not None:
            k = it.k
            if self.model == "mcs":
                SAO[k, :] = 1.0
            elif self.model == "callback":
                SAO[k, NEST] = 1.0
            else:
                SAO[k, SHAPE] = 1.0
                SAO[k, 1:] = np.maximum(SAO[k, 1:], self.S_F[k, :-1])  # forward: activation flows on
        self.SAO = SAO
        # eq. 17: the first node's predecessors are the visible CAs of the hand and the target
        # (for MCS the higher level knows the unit it built: the unit's structure stands in)
        visible_ok = 1.0 if it is not None and (
            pc.alone(it.target) or pc.held.get(it.hand) == it.target
            or (self.model == "mcs" and it.goal is not None and pc.parent.get(it.target) is None
                and pc.tree(it.target) == set(it.goal.unit))) else 0.0
        pred_V = np.zeros_like(self.V)
        pred_S = np.zeros_like(self.V)
        pred_V[:, 0], pred_S[:, 0] = self.v_star, visible_ok
        pred_V[:, 1:], pred_S[:, 1:] = self.V[:, :-1], self.S_F[:, :-1]
        W = np.array([g.links for g in self.goals])
        total = W * pred_V * pred_S
        theta = W * self.v_star * cfg.I
        AB = np.divide(np.minimum(theta, total), np.maximum(theta, total),
                       out=np.ones_like(total), where=np.maximum(theta, total) > 0)
        self.S_P = H_threshold(AB, cfg.theta_p) * SAO
        self.V = F_mem(self.S_F + self.S_P + cfg.tau * self.V)  # eq. 16
        self.callback[:] = False
        command = None
        if it is not None and self.S_F[it.k, NEST] > 0:
            self._achieved(it)  # the target state is there: the goal is satisfied
        elif it is not None and it.carried and not busy:
            it.waited += 1  # the act is over: does the target state come about?
            if it.waited > NEST_WAIT:
                self.failed()
        elif it is not None:
            k = it.k
            sub = (self.S_F[k] == 0) & ((self.V[k] > cfg.theta_active) | (SAO[k] > 0))
            achievable = sub & ((self.S_P[k] > 0) | (np.arange(4) == SHAPE))  # shaping: one dimension
            for node in range(4):
                if not sub[node]:
                    continue
                if achievable[node] and not busy and command is None and self._immediate(node, pc, it):
                    command = self._command(node, it, pc.t)
                elif node > 0:
                    self.callback[k, node - 1] = True  # call back its predecessor
        self.log.append({"t": pc.t, "V": self.V.copy(), "command": command.words() if command else ""})
        if command is not None:
            self.idle = 0
        return command

    def _immediate(self, node: int, pc: Percept, it: Intention) -> bool:
        held = pc.held.get(it.hand)
        if node == SHAPE:
            return held is None
        if node == GRASP:
            return held is None and bool(pc.shaped.get(it.hand))
        if node in (CARRY, NEST):
            return held == it.target
        return False

    def _command(self, node: int, it: Intention, t: float) -> Command:
        action = ("shape", "grasp", "carry", "carry")[node]
        it.carried = it.carried or action == "carry"
        return Command(action, it.target, it.recipient, it.hand, it.k, t)

    def _achieved(self, it: Intention) -> None:
        if it.goal is not None and it.k not in self.done and self.model != "forward":
            self.done.append(it.k)
        self.intention = None

    def failed(self) -> None:
        """The last command could not be carried out (the world said no): drop the intention."""
        it = self.intention
        if it is None:
            return
        if it.k >= 0 and self.model != "forward":
            self.failures[it.k] += 1
            if self.failures[it.k] >= self.cfg.max_attempts:
                self.given_up.add(it.k)
        self.intention = None
        self.V[max(it.k, 0)] = 0.0


__all__ = ["CHAIN", "Command", "Goal", "Intention", "Percept", "Retrieval", "extract_goals", "simulate"]
