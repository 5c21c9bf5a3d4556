"""What the child perceives while it imitates, from its own camera's FeatureFrames only.

- Objects are matched to what the child learned by their features: each learned cup keeps the
  mean of its colour, size and shape units over the frames of the demonstration in which it was
  visible (a :class:`Signature`); at the start of imitation each cup in view is assigned to the
  learned cup it resembles most (an optimal assignment on the feature distance). Positions are
  never carried over (section 6.2: generalisation over position), so a rescrambled array is
  found as well as the demonstrated one.
- Object recognition (``seriate.model.recognition``) runs on the frames and tracks a cup that
  vanishes inside another (it moves with its container). A cup out of sight keeps the container
  the child last knew it in: seen, or where it put the cup itself (a cup hidden behind the arm
  is not taken for nested). A cup is placed at the median of the
  centres measured while it was seen whole (its apparent width near the largest seen, not cut by
  the arm) since it last moved. The perceived
  nesting forest: a hidden
  cup is inside the cup it vanished into; of two visible cups that overlap in the image plane
  (centres closer than ``OVERLAP`` of the larger one's radius) the higher one stands on the
  lower when their centres differ in height by more than ``ON_HEIGHT``, else the smaller is
  inside the larger. A cup known inside another and now seen only in part (a sliver above its
  container's rim, whose centre lies off the cup's) stays inside it until it is seen whole.
- Saliency (``seriate.model.attention``) gives the bottom-up saliency of each cup now.
- The child's own hand state (which cup it grips, whether the hand is shaped, the palm position)
  is its proprioception, passed in by the executor.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import linear_sum_assignment

from ..model.attention import Attention
from ..model.config import ModelConfig
from ..model.recognition import ObjectRecognition
from ..model.retrieval import Percept
from ..model.units import COLOUR, SHAPE, SIZE

OVERLAP = 0.8  # share of the larger cup's radius within which two cups' centres overlap
ON_HEIGHT = 0.02  # [m] a cup this much higher than an overlapping one stands on it
WHOLE = 0.9  # a cup seen with at least this share of its largest apparent radius is seen whole
MOVED = 0.01  # [m] a cup seen whole this far from where it stood has moved
HISTORY = 3.0  # [s] of frames of a standing cup whose median centre places it (30 frames at 10 Hz)
_SIG_ROWS = (COLOUR, SIZE, SHAPE)


def signature(units: np.ndarray) -> np.ndarray:
    """(n, 9) colour, size and shape units of each object (rows of FeatureFrame.units)."""
    return units[:, _SIG_ROWS, :].reshape(units.shape[0], -1)


class SignatureMemory:
    """Running mean of each object's signature over the frames in which it is visible."""

    def __init__(self, object_ids, kinds):
        self.object_ids, self.kinds = tuple(object_ids), tuple(kinds)
        n = len(self.object_ids)
        self.sum = np.zeros((n, 3 * len(_SIG_ROWS)))
        self.count = np.zeros(n)
        self.size = np.zeros(n)  # mean size units (extent), for the order within a structure

    def add(self, frame) -> None:
        vis = np.asarray(frame.visible, bool)
        self.sum[vis] += signature(frame.units)[vis]
        self.count[vis] += 1
        self.size = np.where(vis, self.size + (frame.units[:, SIZE].mean(axis=1) - self.size) / np.maximum(self.count, 1),
                             self.size)

    def mean(self) -> np.ndarray:
        return self.sum / np.maximum(self.count, 1)[:, None]

    def cups(self) -> list[str]:
        return [o for o, k, c in zip(self.object_ids, self.kinds, self.count) if k == "cup" and c > 0]

    def sizes(self) -> dict[str, float]:
        return {o: float(s) for o, s in zip(self.object_ids, self.size)}


def match(learned: dict[str, np.ndarray], seen: dict[str, np.ndarray]) -> dict[str, str]:
    """learned id -> seen id, the assignment of least total feature distance."""
    a, b = list(learned), list(seen)
    if not a or not b:
        return {}
    cost = np.array([[float(np.linalg.norm(learned[x] - seen[y])) for y in b] for x in a])
    rows, cols = linear_sum_assignment(cost)
    return {a[r]: b[c] for r, c in zip(rows, cols)}


@dataclass
class _Geometry:
    centre: np.ndarray  # (n, 3) [m]
    radius: np.ndarray  # (n,) [m] horizontal half-extent
    height: np.ndarray  # (n,) [m]


class Perception:
    """FeatureFrames of the child's camera -> Percepts over the learned cups."""

    def __init__(self, memory: SignatureMemory, model_cfg: ModelConfig, weights, max_size: float,
                 workspace_min, workspace_max):
        self.memory = memory
        self.learned = memory.cups()
        self.cfg = model_cfg
        self.weights = weights
        self.max_size = float(max_size)  # [m] extent of size unit 1 (the camera's normalisation)
        self.ws_min, self.ws_max = np.asarray(workspace_min, float), np.asarray(workspace_max, float)
        self.binding: dict[str, str] = {}
        self.recognition: ObjectRecognition | None = None
        self.attention: Attention | None = None
        self.frame = None
        self.ids: tuple[str, ...] = ()
        self.saliency = None
        self.last_percept: Percept | None = None
        self.last_seen: dict[str, np.ndarray] = {}  # learned id -> last perceived centre [m]
        self.last_shape: dict[str, tuple[float, float]] = {}  # learned id -> radius, height [m] seen whole
        self.full_radius: dict[str, float] = {}  # learned id -> largest apparent radius [m]
        self.whole_seen: dict[str, np.ndarray] = {}  # learned id -> centre [m] when last seen whole
        self.history: dict[str, list] = {}  # learned id -> (t, centre) seen whole since it last moved
        self.known_parent: dict[str, str | None] = {}  # learned id -> container, as last known

    def _below(self, inner: str, outer: str) -> bool:
        """Was ``inner`` (transitively) inside ``outer`` as last known?"""
        cur, seen = inner, set()
        while cur is not None and cur not in seen:
            seen.add(cur)
            cur = self.known_parent.get(cur)
            if cur == outer:
                return True
        return False

    def placed(self, cup: str, into: str) -> None:
        """The child put ``cup`` into (or onto) ``into`` itself: it knows where it is when hidden."""
        self.known_parent[cup] = into

    @property
    def bound(self) -> bool:
        return bool(self.learned) and len(self.binding) == len(self.learned)

    def bind(self, frame) -> dict[str, str]:
        """Match the learned cups to the cups in view by their features (call with all in view)."""
        mem = self.memory.mean()
        learned = {o: mem[self.memory.object_ids.index(o)] for o in self.learned}
        sig = signature(frame.units)
        seen = {o: sig[i] for i, (o, k) in enumerate(zip(frame.object_ids, frame.kinds))
                if k == "cup" and frame.visible[i]}
        self.binding = match(learned, seen)
        return self.binding

    def update(self, frame) -> None:
        if self.recognition is None:
            self.ids = tuple(frame.object_ids)
            self.recognition = ObjectRecognition(self.cfg.recognition, tuple(frame.kinds))
            self.attention = Attention(self.cfg.attention, self.weights, len(self.ids))
        if not self.bound and int(np.sum(frame.visible)) > 0:
            self.bind(frame)  # until every learned cup has been seen at once
        self.rec = self.recognition.step(frame)
        self.saliency = self.attention.step(frame).V_SA
        self.frame = frame
        g = self.geometry()
        for lid, sid in self.binding.items():
            i = self.ids.index(sid)
            c = self.rec.position[i]
            if np.all(np.isfinite(c)):
                self.last_seen[lid] = np.asarray(c, float).copy()
            if frame.visible[i] and g.height[i] > 0:
                self.full_radius[lid] = max(self.full_radius.get(lid, 0.0), self._narrow(i))
                if self.whole(lid, i):  # seen whole: not cut by the arm or another cup
                    self.last_shape[lid] = (float(g.radius[i]), float(g.height[i]))
                    pos = np.asarray(frame.positions[i], float).copy()
                    hist = self.history.setdefault(lid, [])
                    if hist and np.linalg.norm(pos - np.median([p for _, p in hist], axis=0)) > MOVED:
                        hist.clear()  # it moved: a new place
                    hist.append((float(frame.t), pos))
                    while hist and hist[0][0] <= frame.t - HISTORY:
                        hist.pop(0)
                    self.whole_seen[lid] = np.median([p for _, p in hist], axis=0)

    def _narrow(self, i: int) -> float:
        """Half the smaller horizontal extent of object i as seen now [m] (cut by an occluder,
        a round cup's image loses width along one axis at least)."""
        ext = self.frame.units[i, SIZE, :] * self.max_size
        return 0.5 * float(min(ext[0], ext[1]))

    def whole(self, lid: str, i: int) -> bool:
        """Is the cup seen whole now (its apparent width near the largest it was seen with)?"""
        r = self._narrow(i)
        return bool(self.frame.visible[i]) and r >= WHOLE * self.full_radius.get(lid, r)

    def best_centre(self, lid: str, depth: int = 0) -> np.ndarray:
        """Where the cup is, as well as the child can tell: its centre when seen whole now; when it
        is cut by the arm, where it was last seen whole; when hidden, where its container is."""
        i = self.ids.index(self.seen_id(lid))
        if self.frame.visible[i]:
            if lid not in self.whole_seen:
                return np.asarray(self.frame.positions[i], float)
            return self.whole_seen[lid]  # the median of where it was seen whole since it last moved
        container = self.known_parent.get(lid)
        if container is not None and container != lid and container in self.binding and depth < len(self.binding):
            return self.best_centre(container, depth + 1)
        if lid in self.whole_seen:  # out of sight (behind the arm): where it was last seen whole
            return self.whole_seen[lid]
        return self.last_seen.get(lid, np.full(3, np.nan))

    # -- geometry as seen -------------------------------------------------------------------------
    def geometry(self) -> _Geometry:
        f = self.frame
        ext = f.units[:, SIZE, :] * self.max_size
        return _Geometry(np.asarray(self.rec.position, float), 0.5 * np.maximum(ext[:, 0], ext[:, 1]), ext[:, 2])

    def seen_id(self, learned_id: str) -> str:
        return self.binding.get(learned_id, learned_id)

    def cup_geometry(self, learned_id: str, memory_height: dict[str, tuple[float, float]]) -> tuple[np.ndarray, float, float]:
        """Perceived centre [m], radius and height [m] of a learned cup (a hidden one: where its
        container is); radius and height of a cup not in view now: as last seen (memory_height)."""
        i = self.ids.index(self.seen_id(learned_id))
        g = self.geometry()
        r, h = self.last_shape.get(learned_id, (float(g.radius[i]), float(g.height[i])))
        return self.best_centre(learned_id), r, h

    def percept(self, t: float, hands: dict[str, np.ndarray], held: dict[str, str | None],
                shaped: dict[str, bool]) -> Percept:
        f, rec = self.frame, self.rec
        g = self.geometry()
        inv = {v: k for k, v in self.binding.items()}
        idx = {lid: self.ids.index(sid) for lid, sid in self.binding.items()}
        parent: dict[str, str | None] = {c: None for c in self.binding}
        vis = {c: bool(f.visible[i]) for c, i in idx.items()}
        for c, i in idx.items():
            if not vis[c]:  # out of sight: where the child last knew it (seen, or put there itself)
                parent[c] = self.known_parent.get(c)
        shown = [c for c in idx if vis[c] and np.all(np.isfinite(g.centre[idx[c]]))]
        for a in shown:
            ia = idx[a]
            best, best_key = None, None
            for b in shown:
                ib = idx[b]
                if a == b:
                    continue
                r = max(g.radius[ia], g.radius[ib])
                if np.linalg.norm(g.centre[ia, :2] - g.centre[ib, :2]) >= OVERLAP * r:
                    continue
                dz = g.centre[ia, 2] - g.centre[ib, 2]
                on = dz > ON_HEIGHT
                inside = abs(dz) <= ON_HEIGHT and g.radius[ia] < g.radius[ib]
                if on or inside:
                    key = g.radius[ib]  # the smallest container / support
                    if best is None or key < best_key:
                        best, best_key = b, key
            known = self.known_parent.get(a)
            if best is not None and known is not None and known != best and self._below(known, best):
                best = known  # still inside the cup it was known in, which is inside ``best``
            if best is None and known is not None and known in idx and not self.whole(a, ia):
                best = known  # a sliver above its container's rim: the centre of what shows is off
            if best is not None:
                parent[a] = best
        # a cup held by the hand stands on nothing
        for c in held.values():
            if c is not None:
                parent[c] = None
        for c in shown:
            self.known_parent[c] = parent[c]
        pos = {c: (np.asarray(rec.position[i], float) if np.all(np.isfinite(rec.position[i]))
                   else self.last_seen.get(c, np.full(3, np.nan))) for c, i in idx.items()}
        sal = {c: float(self.saliency[i]) for c, i in idx.items()}
        self.last_percept = Percept(t, parent, vis, pos, {s: np.asarray(p, float) for s, p in hands.items()},
                                    dict(held), dict(shaped), sal, self.cfg.recognition.object_concept)
        return self.last_percept


__all__ = ["Perception", "SignatureMemory", "match", "signature"]
