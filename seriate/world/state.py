"""The current state of the world (the paper's CSW), derived from physics, not from the script.

From the simulated poses and contacts of the cups, and the grasp constraints held by the
physics engine, :func:`world_state` finds:

- each cup's pose (frame at the centre of the floor's underside, +Z towards the opening);
- the nesting forest: cup A is *inside* cup B when A's body lies within B's tapered inner
  volume (:func:`contained`: A's bottom edge above B's floor and below B's rim, A's walls within
  B's walls up to B's rim, whatever A's tilt) and A rests on B or on a cup inside B (contact);
  A is *on* B when A stands on B's rim (a tower). A cup's parent is its immediate container (the smallest cup it is inside) or
  the cup it stands on;
- which cups are *hidden*: inside another cup with their rim below that cup's rim;
- which cup each hand holds: a grasp constraint between the palm and the cup, with the palm at
  the cup.

A :class:`WorldState` is plain data: queryable (``parent``, ``children``, ``descendants``,
``forest``, ``chain_in_order``) and serialisable (``to_dict`` / ``from_dict``, JSON-ready).
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field

import numpy as np
import pybullet as p

from ..robots import PALM_LINK, cup_spec

INSIDE, ON = "inside", "on"
Z_TOLERANCE = 0.005  # [m] slack on heights (contact margin, sag)
R_TOLERANCE = 0.003  # [m] slack on radii
ON_TOLERANCE = 0.01  # [m] how near B's rim A's underside must be to stand on it
HIDDEN_TOLERANCE = 0.001  # [m] A's rim at most this above B's rim still counts as below it
HOLD_REACH = 0.03  # [m] palm within the cup's rim radius plus this of its rim centre: holding
RING_POINTS = 24  # generators of a cup's wall sampled by the containment test (one per wall box)


@dataclass(frozen=True)
class CupState:
    name: str
    index: int
    position: tuple[float, float, float]  # [m] cup frame origin (centre of the underside), world
    orientation: tuple[float, float, float, float]  # quaternion xyzw
    tilt: float  # [rad] angle between the cup's axis and the world vertical

    @property
    def rim_centre(self) -> np.ndarray:
        """World position [m] of the centre of the cup's opening."""
        R = np.array(p.getMatrixFromQuaternion(self.orientation)).reshape(3, 3)
        return np.asarray(self.position) + R[:, 2] * cup_spec(self.index).height


@dataclass
class WorldState:
    """The CSW at time ``t`` [s]. ``parent[c]`` is None for a cup standing on the table."""

    t: float
    cups: dict[str, CupState]
    parent: dict[str, str | None]
    relation: dict[str, str | None]  # "inside", "on" or None (on the table / in the air)
    hidden: tuple[str, ...]
    held: dict[str, str | None]  # "caretaker.right" -> cup name or None
    contacts: tuple[tuple[str, str], ...] = field(default_factory=tuple)  # touching pairs, "table" too

    # -- queries -----------------------------------------------------------------------------
    def children(self, name: str) -> list[str]:
        return sorted((c for c, par in self.parent.items() if par == name), key=self._order)

    def descendants(self, name: str) -> list[str]:
        out, todo = [], self.children(name)
        while todo:
            c = todo.pop(0)
            out.append(c)
            todo += self.children(c)
        return out

    def roots(self) -> list[str]:
        return sorted((c for c, par in self.parent.items() if par is None), key=self._order)

    def ancestors(self, name: str) -> list[str]:
        out, cur = [], self.parent.get(name)
        while cur is not None and cur not in out:
            out.append(cur)
            cur = self.parent.get(cur)
        return out

    def inside(self, a: str, b: str) -> bool:
        """Is cup ``a`` (transitively) inside cup ``b``?"""
        cur = a
        while self.parent.get(cur) is not None and self.relation.get(cur) == INSIDE:
            cur = self.parent[cur]
            if cur == b:
                return True
        return False

    def forest(self) -> list[dict]:
        """The nesting forest as nested trees: ``{"cup", "relation", "children": [...]}``."""
        def tree(c: str) -> dict:
            return {"cup": c, "relation": self.relation.get(c), "children": [tree(k) for k in self.children(c)]}
        return [tree(r) for r in self.roots()]

    def chain_in_order(self, names: list[str]) -> bool:
        """Is names[0] inside names[1] inside ... names[-1], each directly, the last on the table?"""
        for a, b in zip(names, names[1:]):
            if self.parent.get(a) != b or self.relation.get(a) != INSIDE:
                return False
        return self.parent.get(names[-1]) is None

    def holding(self, hand: str) -> str | None:
        return self.held.get(hand)

    def _order(self, name: str) -> int:
        return self.cups[name].index if name in self.cups else 10**6

    # -- serialisation -----------------------------------------------------------------------
    def to_dict(self) -> dict:
        return {
            "t": self.t,
            "cups": {
                n: {"index": c.index, "position": list(c.position), "orientation": list(c.orientation),
                    "tilt": c.tilt, "parent": self.parent[n], "relation": self.relation[n],
                    "hidden": n in self.hidden}
                for n, c in self.cups.items()
            },
            "forest": self.forest(),
            "hidden": list(self.hidden),
            "held": dict(self.held),
            "contacts": [list(pair) for pair in self.contacts],
        }

    def to_json(self, **kw) -> str:
        return json.dumps(self.to_dict(), **kw)

    @classmethod
    def from_dict(cls, d: dict) -> "WorldState":
        cups = {
            n: CupState(n, int(c["index"]), tuple(c["position"]), tuple(c["orientation"]), float(c["tilt"]))
            for n, c in d["cups"].items()
        }
        return cls(
            t=float(d["t"]),
            cups=cups,
            parent={n: c["parent"] for n, c in d["cups"].items()},
            relation={n: c["relation"] for n, c in d["cups"].items()},
            hidden=tuple(d["hidden"]),
            held=dict(d["held"]),
            contacts=tuple(tuple(x) for x in d.get("contacts", [])),
        )


def _local(R_b: np.ndarray, o_b: np.ndarray, x: np.ndarray) -> np.ndarray:
    return R_b.T @ (x - o_b)


_ANGLES = np.linspace(0.0, 2.0 * math.pi, RING_POINTS, endpoint=False)
_RING = np.stack([np.cos(_ANGLES), np.sin(_ANGLES), np.zeros(RING_POINTS)], axis=1)


def contained(sa, pa: np.ndarray, Ra: np.ndarray, sb, pb: np.ndarray, Rb: np.ndarray) -> bool:
    """Does cup A (spec ``sa``, frame origin ``pa`` [m], rotation ``Ra``) lie within cup B's
    tapered inner volume? A's bottom edge must be above B's floor (``Z_TOLERANCE``) and below
    B's rim, and each of A's wall generators (bottom edge to rim, cut at B's rim: A may stand
    out of B) within B's inner wall (``R_TOLERANCE``). B's inner volume is a truncated cone,
    hence convex: a generator is inside when both its ends are. A tilted cup leaning on its
    container's wall is inside; a cup whose wall went through the container's wall is not."""
    Ra, Rb = np.asarray(Ra, float), np.asarray(Rb, float)
    o = Rb.T @ (np.asarray(pa, float) - np.asarray(pb, float))  # A's origin in B's frame
    M = Rb.T @ Ra
    bottom = o + (_RING * sa.base_radius) @ M.T
    top = o + (_RING * sa.rim_radius + np.array([0.0, 0.0, sa.height])) @ M.T
    zb = bottom[:, 2]
    if np.any(zb < sb.floor_top - Z_TOLERANCE) or np.any(zb > sb.height):
        return False
    zt = top[:, 2]
    above = zt > sb.height  # cut the generator at B's rim
    if np.any(above):
        f = ((sb.height - zb) / np.where(above, zt - zb, 1.0))[:, None]
        top = np.where(above[:, None], bottom + f * (top - bottom), top)
    for pts in (bottom, top):
        r = np.hypot(pts[:, 0], pts[:, 1])
        if np.any(r > sb.inner_radius_at(pts[:, 2]) + R_TOLERANCE):
            return False
    return True


def world_state(scene) -> WorldState:
    """The CSW of ``scene`` now, from the simulated poses, contacts and constraints."""
    c = scene.client
    cups, frames = {}, {}
    for cup in scene.cups:
        pos, orn = scene.cup_pose(cup)
        R = np.array(p.getMatrixFromQuaternion(orn)).reshape(3, 3)
        tilt = math.acos(max(-1.0, min(1.0, float(R[2, 2]))))
        cups[cup.name] = CupState(cup.name, cup.index, tuple(float(x) for x in pos),
                                  tuple(float(x) for x in orn), tilt)
        frames[cup.name] = (pos, R, cup.spec)

    by_body = {cup.body_id: cup.name for cup in scene.cups}
    by_body[scene.table_id] = "table"
    touching: set[tuple[str, str]] = set()
    for cup in scene.cups:
        for cp in p.getContactPoints(bodyA=cup.body_id, physicsClientId=c):
            other = by_body.get(cp[2])
            if other is not None and other != cup.name:
                touching.add(tuple(sorted((cup.name, other))))

    def touch(a: str, b: str) -> bool:
        return tuple(sorted((a, b))) in touching

    # geometric containment: A's body within B's tapered inner volume, below B's rim
    within: dict[str, list[str]] = {n: [] for n in cups}
    on_rim: dict[str, list[str]] = {n: [] for n in cups}
    top_local: dict[tuple[str, str], float] = {}
    for a, (pa, Ra, sa) in frames.items():
        for b, (pb, Rb, sb) in frames.items():
            if a == b:
                continue
            x, y, h = _local(Rb, pb, pa)
            r = math.hypot(x, y)
            if contained(sa, pa, Ra, sb, pb, Rb):
                within[a].append(b)
                top_local[(a, b)] = float(_local(Rb, pb, pa + Ra[:, 2] * sa.height)[2])
            elif abs(h - sb.height) <= ON_TOLERANCE and r <= sb.rim_radius:
                on_rim[a].append(b)

    parent: dict[str, str | None] = {}
    relation: dict[str, str | None] = {}
    hidden: list[str] = []
    for a in cups:
        containers = [
            b for b in within[a]
            if touch(a, b) or any(touch(a, k) for k in cups if k != a and b in within[k])
        ]
        if containers:
            b = min(containers, key=lambda n: cups[n].index)
            parent[a], relation[a] = b, INSIDE
            if any(top_local[(a, k)] <= frames[k][2].height + HIDDEN_TOLERANCE for k in containers):
                hidden.append(a)
            continue
        supports = [b for b in on_rim[a] if touch(a, b)]
        if supports:
            parent[a], relation[a] = min(supports, key=lambda n: cups[n].index), ON
        else:
            parent[a], relation[a] = None, None

    held = _held(scene, frames, by_body)
    return WorldState(scene.time, cups, parent, relation, tuple(sorted(hidden, key=lambda n: cups[n].index)),
                      held, tuple(sorted(touching)))


def _held(scene, frames, by_body) -> dict[str, str | None]:
    """Hand -> cup for every grasp constraint in the physics engine with the palm at the cup."""
    c = scene.client
    palms = {}
    for rname, body in scene.robots.items():
        for side, link in PALM_LINK.items():
            palms[(body.body_id, body.link_index[link])] = (rname, side)
    held = {f"{r}.{s}": None for (r, s) in palms.values()}
    for i in range(p.getNumConstraints(physicsClientId=c)):
        info = p.getConstraintInfo(p.getConstraintUniqueId(i, physicsClientId=c), physicsClientId=c)
        hand = palms.get((info[0], info[1]))
        cup = by_body.get(info[2])
        if hand is None or cup is None or cup == "table":
            continue
        pos, R, spec = frames[cup]
        palm_pos, _ = scene.link_pose(hand[0], info[1])
        rim = pos + R[:, 2] * spec.height
        if np.linalg.norm(palm_pos - rim) <= spec.rim_radius + HOLD_REACH:
            held[f"{hand[0]}.{hand[1]}"] = cup
    return held
