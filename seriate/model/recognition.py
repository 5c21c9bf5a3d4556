"""Object recognition (sections 5.3.1, 5.3.2): feature units, events, OR units, subnetworks.

Per tick, for the n known objects and the five OR features F = {colour, shape, size, rotation,
motion} (location is not an OR feature; it decides which objects are co-located):

- feature units (eq. 10): V^F = F(sum_j (V^E_j)^2) over the three components; an invisible
  object has V^E = 0 (eq. 1), hence V^F = F(0) = 1/2;
- events (5.3.1): the variation of each feature unit is integrated since the feature's last
  event, int dV^F = V^F(t) - V^F(t_event); an event fires when |int dV^F| >= Theta^F;
- object-recognition units (eq. 11) V^OR = F(sum_j w^OR_j V^F_j) with the anti-Hebbian rule of
  eq. 12, dw^OR = eta_OR (V^F - w^OR);
- subnetworks: visible objects closer than ``colocation_radius`` form one subnetwork (a hand and
  the cup it holds, a cup standing in another); an object that disappears while co-located with
  a visible object is *inside* it (nested) and stays a member of its container's subnetwork,
  moving with it, until it is seen again. Besides feature events, a subnetwork has structural
  events: contact (objects join), separation (objects part) and disappearance (a member is
  hidden inside another).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from ..configbase import validate
from .config import RecognitionConfig
from .units import COLOUR, MOTION, ROTATION, SHAPE, SIZE, F

if TYPE_CHECKING:
    from ..vision.frame import FeatureFrame

OR_FEATURES = ("colour", "shape", "size", "rotation", "motion")
_UNIT_ROWS = (COLOUR, SHAPE, SIZE, ROTATION, MOTION)  # rows of FeatureFrame.units, OR order
N_F = len(OR_FEATURES)
F_ROTATION, F_MOTION = OR_FEATURES.index("rotation"), OR_FEATURES.index("motion")
OUTSIDE = -1

# Event causes (bit flags per object and tick).
EV_FEATURE, EV_CONTACT, EV_SEPARATION, EV_DISAPPEAR = 1, 2, 4, 8


def feature_units(units: np.ndarray) -> np.ndarray:
    """(n, 5) V^F of eq. 10 from the (n, 6, 3) external units, in ``OR_FEATURES`` order."""
    return F(np.sum(units[:, _UNIT_ROWS, :] ** 2, axis=2))


def components(close: np.ndarray) -> np.ndarray:
    """Connected components of a symmetric (n, n) bool graph: (n,) label = smallest member index."""
    n = close.shape[0]
    label = np.arange(n)
    for _ in range(n):
        new = np.min(np.where(close, label[None, :], n), axis=1)
        new = np.minimum(new, label)
        if np.array_equal(new, label):
            break
        label = new
    return label


@dataclass(frozen=True)
class Recognition:
    """The OR layer after one tick. ``net[l]`` labels l's subnetwork (OUTSIDE if not in view)."""

    V_F: np.ndarray  # (n, 5) feature units, eq. 10
    dV_F: np.ndarray  # (n, 5) variation since the previous tick
    w_OR: np.ndarray  # (n, 5) OR weights, eq. 12
    V_OR: np.ndarray  # (n,) OR units, eq. 11
    net: np.ndarray  # (n,) subnetwork label
    inside: np.ndarray  # (n,) index of the container of a nested object, else OUTSIDE
    position: np.ndarray  # (n, 3) [m] seen position, or the container's for a nested object
    visible: np.ndarray  # (n,) bool
    events: np.ndarray  # (n,) bit flags EV_* of this tick
    feature_events: np.ndarray  # (n, 5) bool: which features had an event this tick

    def members(self, l: int) -> np.ndarray:
        """(n,) bool: the objects of l's subnetwork (visible and nested)."""
        if self.net[l] == OUTSIDE:
            return np.zeros(len(self.net), bool)
        return self.net == self.net[l]


class ObjectRecognition:
    """Feature units, event integrators, OR units and subnetworks of n objects."""

    def __init__(self, cfg: RecognitionConfig, kinds: tuple[str, ...]):
        validate(cfg, prefix="model.recognition.")
        self.cfg = cfg
        n = len(kinds)
        self.is_cup = np.array([k == "cup" for k in kinds])
        self.V_F = np.full((n, N_F), F(0.0))
        self.V_ref = self.V_F.copy()  # value at each feature's last event (5.3.1)
        self.w_OR = self.V_F.copy()
        self.visible = np.zeros(n, bool)
        self.inside = np.full(n, OUTSIDE)
        self.position = np.full((n, 3), np.nan)
        self.net = np.full(n, OUTSIDE)
        self.started = False

    def _containers(self, vanished: np.ndarray, visible: np.ndarray) -> None:
        """An object that just vanished next to a visible one is now inside it (cups first)."""
        for l in np.flatnonzero(vanished):
            p = self.position[l]
            if not np.all(np.isfinite(p)):
                continue
            d = np.linalg.norm(self.position - p, axis=1)
            cand = visible & (d < self.cfg.colocation_radius)
            cand[l] = False
            if not cand.any():
                continue
            pref = cand & self.is_cup if (cand & self.is_cup).any() else cand
            self.inside[l] = int(np.flatnonzero(pref)[np.argmin(d[pref])])

    def step(self, frame: FeatureFrame) -> Recognition:
        cfg = self.cfg
        visible = np.asarray(frame.visible, bool)
        V_F = feature_units(frame.units)
        if not self.started:
            self.V_F = V_F.copy()
            self.V_ref = V_F.copy()
            self.w_OR = V_F.copy()
        dV = V_F - self.V_F
        # events: integrated variation against Theta^F (5.3.1)
        fe = np.abs(V_F - self.V_ref) >= cfg.theta_F
        self.V_ref = np.where(fe, V_F, self.V_ref)
        self.w_OR = self.w_OR + cfg.eta_OR * (V_F - self.w_OR)  # eq. 12
        V_OR = F(np.sum(self.w_OR * V_F, axis=1))  # eq. 11
        # nesting: who vanished, who came back
        vanished = self.visible & ~visible
        self.inside[visible] = OUTSIDE
        if vanished.any():
            self._containers(vanished, visible)
        # positions: seen, or carried by the container (transitively)
        pos = np.where(visible[:, None], frame.positions, np.nan)
        nested = self.inside >= 0
        root = self.inside.copy()
        while nested.any():
            nxt = self.inside[np.maximum(root, 0)]
            deeper = nested & (nxt >= 0) & (nxt != root)
            if not deeper.any():
                break
            root = np.where(deeper, nxt, root)
        if nested.any():
            pos[nested] = pos[root[nested]]
        # subnetworks: co-located visible objects, plus what is nested in them
        ok = visible & np.isfinite(pos).all(axis=1)
        p = np.where(ok[:, None], pos, 0.0)
        d2 = np.sum((p[:, None, :] - p[None, :, :]) ** 2, axis=2)
        close = ok[:, None] & ok[None, :] & (d2 < cfg.colocation_radius**2)
        label = components(close)
        net = np.where(ok, label, OUTSIDE)
        if nested.any():
            net[nested] = np.where(ok[root[nested]], label[root[nested]], OUTSIDE)
        # structural events, reported to every member of the subnetwork where they happened
        events = np.where(fe.any(axis=1), EV_FEATURE, 0)
        if self.started:
            was = self.net
            now_in, was_in = net != OUTSIDE, was != OUTSIDE
            both = now_in & was_in
            same_now = (net[:, None] == net[None, :]) & now_in[:, None]
            same_was = (was[:, None] == was[None, :]) & was_in[:, None]
            joined = (same_now & ~same_was & was_in[None, :]).any(axis=1) & both
            parted = (same_was & ~same_now & now_in[None, :]).any(axis=1) & both
            events = events | np.where(joined, EV_CONTACT, 0) | np.where(parted, EV_SEPARATION, 0)
            for l in np.flatnonzero(vanished & (self.inside >= 0) & now_in):
                events[net == net[l]] |= EV_DISAPPEAR
        self.V_F, self.visible, self.position, self.net = V_F, visible, pos, net
        self.started = True
        return Recognition(V_F, dV, self.w_OR.copy(), V_OR, net.copy(), self.inside.copy(), pos, visible, events, fe)

