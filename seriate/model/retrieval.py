"""Retrieval of the time structure (section 5.4.1, eqs. 16, 17) under the three models of section 7.

**Goals.** The target states of the task are the hidden CAs of the nested state: "nest" (a cup
vanished into another) and "contact" (the carried cup met the recipient; the only trace of a
step in which the nested cup stayed in view). For each, in order of construction, the sub-goals that
precede it are read from the structure: the CAs of the same step (made after the previous
target state) for shaping the hand, grasping and carrying. The grasp CA's cups are the moved
unit (when no grasp event was learned, the last CA of that step in which the hand was with part
of the target state's cups), with the cups earlier steps put into them (hidden inside the
grasped cup, they are out of view, not out of the hand). The recipient is the cup the unit went
into as the target state's CA copied its location (the cup the unit's outer cup vanished into,
else the nearest other cup of the target state), with the cups combined with it before; no size
rule names it. A target state seen again with the same unit is one goal. A :class:`Goal` keeps the CA indices of
each node and the precedence weight of each link (learned ``W_P``, normalised by the strongest
link; a link that construction order implies but learning left below ``theta_w`` gets
``w_floor``: "precedence is encoded in the relative order between the construction of the CAs").

**Activity during retrieval (eq. 16).** ``V_i = F(S^F_i + S^P_i + tau V_i(t-1))``, with the
bipolar sigmoid of the memory units, on the network's own clock (``retrieval.tick`` seconds).
``S^F_i`` is the feature satisfaction of node i against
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

**Which cups (sections 6.1, 7).** One mechanism for every model: among every (target, recipient)
the child perceives - a graspable structure (a lone cup; a structure of several only with the
object concept) and another structure - the act with the highest score: the goal's feature
satisfaction (the cups it was learned on, weighted by the size concept; else the number of cups
of its target state), the target's saliency (eqs. 4-9), least effort (reach plus carry),
contiguity (nearer free cups passed), plus retrieval noise. First come, first served: the act
first chosen binds the target, the recipient and the hand. Continuity of action: once a cup is
acted on, the commands continue on it until the goal is satisfied (or the act fails).

**Models (section 7).**
- ``forward``: bottom-up; no goal drives the choice. One act per target state that survived
  in memory (``theta_recall``), in the order they become active.
- ``callback``: a hidden target state retrieved from long-term memory (strongest first: its
  activity at the end of the demonstration, with retrieval noise); when no act can meet it now it
  calls back its predecessor target state, and so on until one is achievable; after one goal is
  achieved, another.
- ``mcs``: multiple constraint satisfaction. A higher level stores the target states; before
  acting, the whole sequence is simulated internally (each goal's unit and recipient must exist
  as structures when its turn comes) and the order that meets the most goals is kept
  (:func:`best_plan`); then action reduces the distance between the final goal and the world,
  the next goal of the simulated sequence at a time, re-simulating from what it sees after every
  act (a failed one is tried with the other hand, then given up). Goals no order meets are left
  out: partial completion, not paralysis.

Nothing here reads the simulator: the inputs are the learned structure and Percepts.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..configbase import validate
from ..imitation.config import MODELS, RetrievalConfig
from ..errors import ConfigError
from .units import Clock, F_mem, H_threshold

CHAIN = ("shape", "grasp", "carry", "nest")
SHAPE, GRASP, CARRY, NEST = range(4)
TARGET_KINDS = ("nest", "contact")


@dataclass(frozen=True)
class Goal:
    """One stored target state and its sub-goals (CA indices per node of ``CHAIN``)."""

    k: int
    cas: tuple[tuple[int, ...], ...]  # CA indices of the shape, grasp, carry and nest nodes
    links: tuple[float, ...]  # normalised weight of visible->shape, shape->grasp, grasp->carry, carry->nest
    unit: tuple[str, ...]  # learned cup ids moved, largest (the outer, grasped one) first
    recipient: tuple[str, ...]  # learned cup ids of the recipient structure, its outer cup first
    strength: float  # activity of the target-state CA when the demonstration ended
    created_t: float  # [s] when the target state was learned

    @property
    def top(self) -> str:
        return self.unit[0]

    @property
    def into(self) -> str:
        """The recipient structure, named by its outer cup (where the unit is carried to)."""
        return self.recipient[0]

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
    ids = list(structure.object_ids)
    snap = structure.container.shape[0] == m and m > 0  # each CA's copy of where things were

    def container(j: int, c: str) -> str | None:
        """The cup c was nested in when CA j was made (its copy of the location), if known."""
        if not snap:
            return None
        k = int(structure.container[j, ids.index(c)])
        return ids[k] if k >= 0 else None

    def outer(names, j: int | None = None) -> list[str]:
        """The cups of ``names`` not inside another of them: as CA j saw it, else as the
        earlier steps put them (a hidden cup is inside the cup it vanished into)."""
        names = set(names)
        inner = {k for c in names for k in contents.get(c, ())}
        out = [c for c in names if c not in inner and (j is None or container(j, c) not in names)]
        return out or [c for c in names if c not in inner] or list(names)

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

        def free(j: int) -> bool:  # the grasped cups stood outside the rest of the target state
            u = _cups(structure, j, cup_ids)
            return all(container(j, c) not in cups - u for c in u)
        g = max(grasps, key=lambda j: (free(j), Wn[j, i], t[j]))
        unit = _cups(structure, g, cup_ids)
        if unit == prev_unit:  # the same step seen again
            continue
        # the grasped (outer) cup: the one not inside another cup of the unit as the grasp CA saw
        # it or as earlier steps put them (of two loose ones, the larger perceived: its rim is
        # the one the hand holds)
        top = by_size(outer(unit, g))[0]
        # the cup it went into, as the target-state CA copied its location: the cup the unit's
        # outer cup vanished into, else (it stayed in view) the outer cup of the target state's
        # other cups nearest to where it stood; cups merely standing next to it belong to the
        # recipient only once combined
        # the unit moves with whatever earlier steps put into it: a cup hidden inside the grasped
        # one is missing from the grasp CA (out of view), not from the hand
        moved, todo = set(unit), list(unit)
        while todo:
            for k in contents.get(todo.pop(), ()):
                if k not in moved:
                    moved.add(k)
                    todo.append(k)
        rest = [c for c in cups - moved]
        if not rest:
            continue
        into = container(i, top)
        if into not in rest:
            cand = outer(rest, i)
            if snap:
                here = structure.member_position[i, ids.index(top), :2]
                into = min(cand, key=lambda c: float(np.nan_to_num(
                    np.linalg.norm(structure.member_position[i, ids.index(c), :2] - here), nan=np.inf)))
            else:
                into = by_size(cand)[0]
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
        rec_top = by_size(outer(recipient))[0]
        rec_order = tuple([rec_top] + [c for c in by_size(recipient) if c != rec_top])
        goals.append(Goal(len(goals), cas, tuple(links), outer_first, rec_order,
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
    compound: bool = True  # object concept: a structure is perceived and grasped as one object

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

    def objects(self) -> list[str]:
        """The structures standing on the table, each named by its outer (root) cup: not in another
        cup, not in a hand, and where the child knows them (a cup behind the arm now is still
        there: object permanence)."""
        held = set(self.held.values())
        return [c for c in self.parent if self.parent[c] is None and c not in held
                and c in self.position and np.all(np.isfinite(self.position[c]))]

    def graspable(self, c: str) -> bool:
        """Can the structure under c be grasped and moved as one object? A cup standing alone
        always; a structure of several cups only with the object concept (an OR unit over the
        compound): without it the child does not perceive a nest as one thing to move."""
        return self.parent.get(c) is None and (self.compound or len(self.tree(c)) == 1)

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
def _is_structure(parent: dict[str, str | None], cups: set[str], top: str, compound: bool = True,
                  partial: bool = False) -> bool:
    """Can ``cups`` be acted on as the structure under ``top``: ``top`` stands on the table, holds
    no cup foreign to them, and is a structure if they are (a hidden cup the child lost track of
    does not undo a structure it built; ``partial``: any part of them under ``top`` will do).
    Without the object concept only a single cup can be moved (``compound`` False)."""
    if parent.get(top) is not None:
        return False
    tree, todo = set(), [top]
    while todo:
        x = todo.pop()
        if x not in tree:
            tree.add(x)
            todo += [k for k, p in parent.items() if p == x]
    if not compound and len(tree) > 1:
        return False
    return tree <= cups and (partial or len(tree) >= min(2, len(cups)))


def _satisfied(parent: dict[str, str | None], goal: Goal) -> bool:
    """Is the goal's target state there: the unit (as a structure) inside the recipient's cup?"""
    cur, seen = goal.top, set()
    while parent.get(cur) is not None and cur not in seen:
        seen.add(cur)
        cur = parent[cur]
        if cur in goal.recipient:
            return True
    return False


def _ready(state: dict[str, str | None], g: Goal, compound: bool) -> float:
    """How much of goal g one act can meet from ``state``: 1 when its unit and recipient stand
    as the structures it was learned with; 0.5 when only part of them does (the unit's outer cup
    goes into the recipient without the cups an earlier goal, not met, should have put into it);
    0 when its outer cups are not free."""
    if not _is_structure(state, set(g.recipient), g.recipient[0], partial=True) or \
            not _is_structure(state, set(g.unit), g.top, compound, partial=True):
        return 0.0
    full = _is_structure(state, set(g.unit), g.top, compound) and _is_structure(state, set(g.recipient), g.recipient[0])
    return 1.0 if full else 0.5


def simulate(goals: list[Goal], parent: dict[str, str | None], compound: bool = True) -> list[Goal] | None:
    """The MCS internal simulation: an order in which every unsatisfied goal can be achieved
    in full from ``parent`` (each goal's unit and recipient exist as free structures when its
    turn comes; earliest learned first among those possible), or None if there is none."""
    todo0 = [g for g in goals if not _satisfied(parent, g)]
    plan, unmet = best_plan(goals, parent, compound)
    state = dict(parent)
    for g in plan:
        if _ready(state, g, compound) < 1.0:
            return None
        state[g.top] = g.into
    return None if unmet or len(plan) > len(todo0) else plan


def best_plan(goals: list[Goal], parent: dict[str, str | None], compound: bool = True,
              limit: int = 20000) -> tuple[list[Goal], list[Goal]]:
    """The internal simulation when not every goal can be met: the order that meets the most
    unsatisfied goals from ``parent`` (a goal met only in part counts half; ties: the earliest
    learned first), and the goals it leaves unmet (partial completion, not paralysis: a wrongly
    learned goal, a goal given up after failed acts).

    A depth-first search over the orders (goals whose unit and recipient exist as free structures
    when their turn comes), with the states already explored remembered; ``limit`` bounds the
    states visited (then the best order found so far)."""
    todo0 = tuple(g for g in goals if not _satisfied(parent, g))
    memo: dict = {}
    visits = [0]

    def search(state: dict, todo: tuple) -> tuple[float, tuple[Goal, ...]]:
        """(goals of ``todo`` met, the order that meets them) from ``state``."""
        key = (tuple(sorted(state.items())), tuple(g.k for g in todo))
        if key in memo:
            return memo[key]
        visits[0] += 1
        best: tuple[float, tuple[Goal, ...]] = (0.0, ())
        if visits[0] <= limit:
            for g in todo:  # earliest learned first; only a strictly better order replaces it
                share = _ready(state, g, compound)
                if share == 0.0:
                    continue
                nxt = dict(state)
                nxt[g.top] = g.into
                rest = tuple(x for x in todo if x is not g and not _satisfied(nxt, x))
                n, tail = search(nxt, rest)
                n += share + (len(todo) - len(rest) - 1)
                if n > best[0]:
                    best = (n, (g,) + tail)
                    if n == len(todo):
                        break
        memo[key] = best
        return best

    plan = list(search(dict(parent), todo0)[1])
    # the goals met on the way count as met; the others are unmet
    state = dict(parent)
    for g in plan:
        state[g.top] = g.into
    unmet = [g for g in todo0 if not _satisfied(state, g)]
    return plan, unmet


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
    waited: float = 0.0  # [s] since the arm was free again after the carry
    bound: bool = True  # the act pursues its stored goal (False: forward acts, and an MCS act
    # that another choice won; k is then the goal whose chain of CAs carries it)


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
        self.unmet: list[Goal] = []  # MCS: stored goals its last simulation could not meet
        self.idle = 0.0  # [s] without an achievable goal
        self.finished = False
        self.clock = Clock(cfg.tick)  # eq. 16 runs on the retrieval network's own step
        self._t: float | None = None  # [s] time of the last tick
        self.log: list[dict] = []  # per tick: t, V (copy), command words
        # call-back model: retrieval strength of each stored target state (recency + noise)
        s = np.array([g.strength for g in self.goals], float) if self.goals else np.zeros(0)
        scale = max(float(s.max()), 1e-6) if s.size else 1.0
        self.strength = s / scale + cfg.goal_noise * self.rng.standard_normal(s.size)

    # -- choosing what to do --------------------------------------------------------------------
    def retrievable(self) -> list[Goal]:
        """The stored target states the model can retrieve: MCS's higher level stores every target
        state; for the forward and call-back models a target state whose CA fell silent by the end
        of the demonstration (activity below ``theta_recall``: mnemonic capacity) is lost."""
        if self.model == "mcs":
            return list(self.goals)
        return [g for g in self.goals if g.strength >= self.cfg.theta_recall]

    def _goal_fit(self, pc: Percept, goal: Goal, o: str, r: str) -> float:
        """Feature satisfaction of the goal's unit and recipient CAs by structures o and r, in
        [0, 1]: with the size concept, the cups it was learned on (``size_concept`` of the
        weight; a cup is bound to a learned one by its colour, size and shape); the rest, the
        number of cups of its target state (a goal that lost the features of its cups is 'a cup
        into cups': 'hand moves any cup', section 7)."""
        n_state = len(goal.unit) + len(goal.recipient)
        count = 1.0 if len(pc.tree(o)) + len(pc.tree(r)) == n_state else 0.0
        ident = 0.5 * float(o == goal.top) + 0.5 * float(goal.into in pc.tree(r) or r in goal.recipient)
        a = self.cfg.size_concept
        return a * ident + (1.0 - a) * count

    def _passed(self, a: np.ndarray, b: np.ndarray, free: dict[str, np.ndarray]) -> int:
        """Free cups a straight reach or carry from a to b passes nearer than b (contiguity)."""
        d = b - a
        L = float(np.linalg.norm(d))
        if L < 1e-9:
            return 0
        u = d / L
        n = 0
        for p in free.values():
            along = float((p - a) @ u)
            if 0.0 < along < L and float(np.linalg.norm((p - a) - along * u)) <= self.cfg.corridor:
                n += 1
        return n

    def options(self, pc: Percept) -> list[tuple[str, str]]:
        """Every (target, recipient) the child could choose now: a graspable structure and
        another structure standing on the table (each named by its outer cup)."""
        objs = pc.objects()
        return [(o, r) for o in objs if pc.graspable(o) for r in objs if r != o]

    def score(self, pc: Percept, o: str, r: str, goal: Goal | None) -> tuple[float, str]:
        """How strongly the act "o into r" is driven, and with which hand: the goal's feature
        satisfaction (none for the forward model), o's saliency (eqs. 4-9), least effort (reach
        plus carry), contiguity (nearer free cups passed): the external constraints of section 7
        (coherence of action is 6.1's continuity: the act, once chosen, goes on to its end)."""
        cfg = self.cfg
        po, pr = pc.position[o][:2], pc.position[r][:2]
        hand = min(pc.hands, key=lambda h: float(np.linalg.norm(pc.hands[h][:2] - po)))
        ph = pc.hands[hand][:2]
        free = {c: pc.position[c][:2] for c in pc.objects() if c not in (o, r)}
        effort = float(np.linalg.norm(ph - po) + np.linalg.norm(po - pr))
        passed = self._passed(ph, po, free) + self._passed(po, pr, free)
        v = cfg.w_saliency * pc.saliency.get(o, 0.0) - effort / cfg.effort_scale - cfg.w_contiguity * passed
        if goal is not None:
            v += cfg.w_goal * self._goal_fit(pc, goal, o, r)
        return v, hand

    def _pick(self, pc: Percept, goal: Goal | None) -> tuple[str, str, str] | None:
        """The act that wins (retrieval noise on each score): (target, recipient, hand)."""
        best, best_v = None, -math.inf
        for o, r in self.options(pc):
            v, hand = self.score(pc, o, r, goal)
            v += self.cfg.choice_noise * float(self.rng.standard_normal())
            if v > best_v:
                best, best_v = (o, r, hand), v
        return best

    def _choose(self, pc: Percept) -> Intention | None:
        if self.model == "mcs":
            parent = {c: pc.parent.get(c) for c in self.cups}
            # sub-goals achieved before stay achieved for the higher level (it saw them done);
            # the whole sequence is simulated first, from what the child sees now (after a failed
            # act too), meeting as many of the stored target states as can be met
            pending = [g for g in self.goals if g.k not in self.given_up and g.k not in self.done]
            self.plan, self.unmet = best_plan(pending, parent, pc.compound)
            if not self.plan:
                return None
            g = self.plan[0]
            pick = self._pick(pc, g)
            if pick is None:
                return None
            o, r, hand = pick
            if o == g.top and (g.into in pc.tree(r) or r in g.recipient):
                r = g.into if g.into in pc.parent else r
                if self.failures.get(g.k, 0) % 2 == 1:  # it failed with that hand: the other one tries
                    hand = "left" if hand == "right" else "right"
                return Intention(g, g.k, o, r, hand)
            return Intention(g, g.k, o, r, hand, bound=False)  # another act won: bound to no stored goal
        if self.model == "callback":
            # a hidden target state called from long-term memory (strongest first); when no act
            # can meet it now it calls back its predecessor (the target state learned before it,
            # 5.4.1: "call-back its predecessors"), and so on, until one is achievable; after one
            # goal is achieved, another
            left = [g for g in self.retrievable() if g.k not in self.given_up and g.k not in self.done]
            if not left:
                return None
            g = max(left, key=lambda g: self.strength[g.k])
            options = self.options(pc)
            chain = sorted((x for x in left if x.created_t <= g.created_t), key=lambda x: -x.created_t)
            for x in chain:
                if any(self._goal_fit(pc, x, o, r) >= self.cfg.theta_p for o, r in options):
                    g = x
                    break
            pick = self._pick(pc, g)
            if pick is None:
                return None
            o, r, hand = pick
            return Intention(g, g.k, o, r, hand)
        # forward: bottom-up, one act per retrievable target state, in the order they become active
        n_acts = len(self.retrievable())
        if self.forward_acts >= n_acts:
            return None
        pick = self._pick(pc, None)
        if pick is None:
            return None
        o, r, hand = pick
        self.forward_acts += 1
        proto = self.goals[min(self.forward_acts - 1, len(self.goals) - 1)]
        return Intention(proto, proto.k, o, r, hand, bound=False)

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
        dt = 0.0 if self._t is None else max(0.0, pc.t - self._t)  # [s] since the last tick
        self._t = pc.t
        if self.intention is None and not busy:
            self.intention = self._choose(pc)
            if self.intention is None:
                self.idle += dt
                if self.idle >= cfg.idle_time:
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
            pc.held.get(it.hand) == it.target
            or (it.target in pc.objects() and pc.graspable(it.target))) else 0.0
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
        for _ in range(self.clock.steps(pc.t)):
            self.V = F_mem(self.S_F + self.S_P + cfg.tau * self.V)  # eq. 16
        self.callback[:] = False
        command = None
        if it is not None and self.S_F[it.k, NEST] > 0:
            self._achieved(it)  # the target state is there: the goal is satisfied
        elif it is not None and it.carried and not busy:
            it.waited += dt  # the act is over: does the target state come about?
            if it.waited > cfg.nest_wait:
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
            self.idle = 0.0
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
        if it.bound and it.k not in self.done and self.model != "forward":
            self.done.append(it.k)
        self.intention = None

    def failed(self) -> None:
        """The last command could not be carried out (the world said no): drop the intention."""
        it = self.intention
        if it is None:
            return
        if it.bound and self.model != "forward":
            self.failures[it.k] += 1
            if self.failures[it.k] >= self.cfg.max_attempts:
                self.given_up.add(it.k)
        self.intention = None
        self.V[it.k] = 0.0


__all__ = ["CHAIN", "Command", "Goal", "Intention", "Percept", "Retrieval", "best_plan", "extract_goals", "simulate"]
