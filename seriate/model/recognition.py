"""Object recognition (sections 5.3.1, 5.3.2): feature units, events, OR units, subnetworks.

Per tick, for the n known objects and the five OR features F = {colour, shape, size, rotation,
motion} (location is not an OR feature; it decides which objects are co-located):

- feature units (eq. 10): V^F = F(sum_j (V^E_j)^2) over the three components; an invisible
  object has V^E = 0 (eq. 1), hence V^F = F(0) = 1/2;
- events (5.3.1): the variation of each feature unit is integrated since the feature's last
  event, int dV^F = V^F(t) - V^F(t_event); an event fires when |int dV^F| >= Theta^F;
- object-recognition units (eq. 11) V^OR = F(sum_j w^OR_j V^F_j) with the anti-Hebbian rule of
  eq. 12, dw^OR = eta_OR (V^F - w^OR);
- the clock: eq. 12 and the event check run once per model tick of ``tick`` seconds
  (``units.Clock``), not per camera frame, so one configuration is one child at 15, 30 or 60
  frames/s: a frame that covers two ticks (15 Hz) learns twice, towards V^F interpolated between
  the last tick's and this frame's; at 60 Hz every other frame ticks (the integrals of the frames
  between are checked at the next tick, as a 30 Hz camera would have seen them). Presence,
  co-location and the structural events (contact, separation, nesting) are read on every frame:
  their times are in seconds already;
- presence: an object unseen for less than ``vanish_time`` is still there with its last seen
  features and position (an arm passing in front of a cup does not take it away);
- subnetworks: a hand and the cup nearest to it within ``colocation_radius`` (the cup it holds,
  not also that cup's neighbour; hands hold cups, not hands), and cups closer than ``cup_radius``
  (a cup standing in another; neighbours on the table are not), form one subnetwork
  (transitively); objects of one subnetwork part only beyond their radius plus ``part_margin``
  (hysteresis). The acting hand, not a resting or passing one: a hand meets a cup once *seen*
  within its radius for ``contact_time`` (contact integrated over time, as events are), and a
  stack is held by one hand, the one holding it already, else the nearest; an unseen object of
  a seen hand's subnetwork moves with the hand (a carried cup the arm hides). A cup that disappears
  next to a visible cup is *inside* it (nested): it stays a member of its container's subnetwork,
  moving with it, until it is seen again. An object that disappears next to something else (a cup
  under the caretaker's hand) is *hidden* there: it stays where it was last seen, a member of
  that object's subnetwork while that object is next to it; hidden in the hand that held it (in
  its subnetwork as it vanished), it moves with that hand however long it stays hidden; a hidden
  cup whose hider comes to touch a visible cup (lowered into it), one it was not with when the
  cup vanished, is then inside that cup. Appearing and vanishing are not
  feature events (the features of an unseen object are unknown); a subnetwork's structural events
  are contact (objects join), separation (objects part) and disappearance (a cup nested into one
  of its cups).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from ..configbase import validate
from .config import RecognitionConfig
from .units import COLOUR, MOTION, ROTATION, SHAPE, SIZE, Clock, F

if TYPE_CHECKING:
    from ..vision.frame import FeatureFrame

OR_FEATURES = ("colour", "shape", "size", "rotation", "motion")
_UNIT_ROWS = (COLOUR, SHAPE, SIZE, ROTATION, MOTION)  # rows of FeatureFrame.units, OR order
N_F = len(OR_FEATURES)
F_ROTATION, F_MOTION = OR_FEATURES.index("rotation"), OR_FEATURES.index("motion")
OUTSIDE = -1

# Event causes (bit flags per object and tick).
EV_FEATURE, EV_CONTACT, EV_SEPARATION, EV_DISAPPEAR, EV_STACK = 1, 2, 4, 8, 16  # EV_STACK: cups met cups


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
    dV_F: np.ndarray  # (n, 5) variation since the previous frame (a per-frame difference: not a rate)
    w_OR: np.ndarray  # (n, 5) OR weights, eq. 12
    V_OR: np.ndarray  # (n,) OR units, eq. 11
    net: np.ndarray  # (n,) subnetwork label
    inside: np.ndarray  # (n,) index of the container of a nested object, else OUTSIDE
    position: np.ndarray  # (n, 3) [m] seen position, or the container's for a nested object
    visible: np.ndarray  # (n,) bool
    events: np.ndarray  # (n,) bit flags EV_* of this tick
    feature_events: np.ndarray  # (n, 5) bool: which features had an event this tick
    ticks: int = 1  # model ticks of the OR layer this frame covered (0: none; events were not checked)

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
        self.V_F_tick = self.V_F.copy()  # V^F at the last model tick (eq. 12 interpolates from it)
        self.clock = Clock(cfg.tick)
        self.visible = np.zeros(n, bool)  # present: seen, or unseen for less than vanish_time
        self.last_seen = np.full(n, -np.inf)  # [s]
        self.V_F_seen = self.V_F.copy()
        self.pos_seen = np.full((n, 3), np.nan)  # [m]
        self.inside = np.full(n, OUTSIDE)  # container cup of a nested cup
        self.seen_in = np.full(n, OUTSIDE)  # the cup a visible cup was last nested in
        self.hider = np.full(n, OUTSIDE)  # what an unseen object vanished next to (not a cup for a cup)
        self.hider_had = np.zeros((n, n), bool)  # [l] the objects in l's hider's subnetwork then
        self.held_at = np.full((n, 3), np.nan)  # [m] where such an object was last seen
        self.position = np.full((n, 3), np.nan)
        self.net = np.full(n, OUTSIDE)
        self.near = np.full(n, OUTSIDE)  # the cup each hand has been seen next to
        self.near_since = np.full(n, np.inf)  # [s] since when (contact_time)
        self.started = False

    def _hide(self, vanished: np.ndarray, visible: np.ndarray, positions: np.ndarray) -> list[int]:
        """Where the objects that just vanished went; returns the cups that received a cup."""
        r2 = self.cfg.colocation_radius**2
        nests = []
        for l in np.flatnonzero(vanished):
            p = self.position[l]
            if not np.all(np.isfinite(p)):
                continue
            d2 = np.sum((np.where(visible[:, None], positions, np.inf) - p) ** 2, axis=1)
            cand = visible & (d2 < r2)
            was_with = (self.net == self.net[l]) & (self.net >= 0)  # its subnetwork a tick ago
            cups = visible & self.is_cup & (was_with | (d2 < self.cfg.cup_radius**2))
            cups[l] = False
            if self.is_cup[l] and cups.any():  # a cup vanishing on another cup: nested in it
                c = int(np.flatnonzero(cups)[np.argmin(d2[cups])])
                self.inside[l] = c
                if self.seen_in[l] != c:  # not a cup seen inside it, hidden again
                    nests.append(c)
            elif cand.any():  # hidden by what is next to it (a hand over it): stays where seen
                self.hider[l] = int(np.flatnonzero(cand)[np.argmin(d2[cand])])
                self.hider_had[l] = (self.net == self.net[self.hider[l]]) & (self.net >= 0)
                self.held_at[l] = p
        return nests

    def _lowered(self, visible: np.ndarray, net: np.ndarray) -> list[int]:
        """A hidden cup whose hider (the hand over it) has come to a visible cup is in that cup; not
        a cup the hider was already with when the cup vanished (the arm of a hand holding one cup
        hid its neighbour: that neighbour did not go into the held cup)."""
        nests = []
        for l in np.flatnonzero((self.hider >= 0) & self.is_cup):
            h = self.hider[l]
            cups = visible & self.is_cup & (net == net[h]) & (net[h] >= 0) & ~self.hider_had[l]
            cups[l] = False
            if cups.any():
                c = int(np.flatnonzero(cups)[0])
                self.inside[l], self.hider[l] = c, OUTSIDE
                net[l] = net[c]
                if self.seen_in[l] != c:
                    nests.append(c)
        return nests

    def _persist(self, frame: FeatureFrame) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Presence, feature units and positions: an object unseen for less than
        ``vanish_time`` (an arm passing in front of it) is still there, as last seen; one that
        was in a hand's subnetwork moves with that hand meanwhile (a carried cup the arm hides
        goes where the hand goes, not left behind where it was last seen)."""
        seen = np.asarray(frame.visible, bool)
        V_F = feature_units(frame.units)
        positions = np.array(frame.positions, float)
        self.last_seen[seen] = frame.t
        self.V_F_seen[seen] = V_F[seen]
        self.pos_seen[seen] = positions[seen]
        held = ~seen & self.visible & (frame.t - self.last_seen < self.cfg.vanish_time)
        V_F[held] = self.V_F_seen[held]
        # an unseen object of a seen hand's subnetwork is carried: it moves with the hand
        hands = ~self.is_cup & seen & (self.net >= 0) & np.all(np.isfinite(self.position), axis=1)
        for l in np.flatnonzero(held & (self.net >= 0) & np.all(np.isfinite(self.position), axis=1)):
            h = np.flatnonzero(hands & (self.net == self.net[l]))
            if h.size:
                self.pos_seen[l] = self.position[l] + positions[h[0]] - self.position[h[0]]
        positions[held] = self.pos_seen[held]
        return seen | held, V_F, positions

    def _close(self, ok: np.ndarray, d2: np.ndarray, seen: np.ndarray, t: float) -> np.ndarray:
        """Co-location: cups within ``cup_radius`` of each other; a hand with the one cup nearest to
        it within ``colocation_radius`` (the cup it holds, not also that cup's neighbour; a hand
        holds cups, not the other hand). Hysteresis: two objects of one subnetwork at the previous
        tick are judged at their distance less ``part_margin`` (they part only beyond the radius
        plus the margin), so a distance hovering about a radius does not meet and part them
        from frame to frame.

        The acting hand: a hand meets a cup only after it has been *seen* within the radius of
        that cup for ``contact_time`` (a hand swinging past the cups, or a jolt of an idle arm,
        touches nothing; a hand's last seen position, kept through an occlusion, is no evidence of
        a meeting), and a stack is held by one hand: the one already holding it, else the nearest
        (an idle hand resting by the structure does not join the acting hand's subnetwork).
        """
        cfg = self.cfg
        n = len(ok)
        together = (self.net[:, None] == self.net[None, :]) & (self.net >= 0)[:, None]
        d = np.maximum(np.sqrt(d2) - cfg.part_margin * together, 0.0)  # [m]
        cups = self.is_cup[:, None] & self.is_cup[None, :]
        close = ok[:, None] & ok[None, :] & cups & (d < cfg.cup_radius)
        hand = ~self.is_cup & ok
        self.near[~hand] = OUTSIDE
        if not hand.any() or not (ok & self.is_cup).any():
            return close | np.eye(n, dtype=bool) & ok[:, None]
        i = np.flatnonzero(hand)
        dd = np.where((ok & self.is_cup)[None, :], d[i], np.inf)
        j = np.argmin(dd, axis=1)  # each hand's nearest cup
        dist = dd[np.arange(len(i)), j]  # [m]
        held = together[i, j]
        near = (dist < cfg.colocation_radius) & (seen[i] | held)
        self.near_since[i] = np.where(near & (self.near[i] == j), self.near_since[i], t)
        self.near[i] = np.where(near, j, OUTSIDE)
        meet = near & (held | (t - self.near_since[i] >= cfg.contact_time))
        if meet.sum() > 1:  # one hand to a stack: the one holding it, else the nearest
            stack = components(close)[j]
            rank = np.where(held, -np.inf, dist)
            for k in np.flatnonzero(meet):
                rivals = meet & (stack == stack[k])
                meet[rivals & (rank > rank[rivals].min())] = False
                if (rivals & meet).sum() > 1:  # equal ranks: the first
                    meet[np.flatnonzero(rivals & meet)[1:]] = False
        close[i[meet], j[meet]] = close[j[meet], i[meet]] = True
        return close | np.eye(n, dtype=bool) & ok[:, None]

    def step(self, frame: FeatureFrame) -> Recognition:
        cfg = self.cfg
        visible, V_F, positions = self._persist(frame)
        if not self.started:
            self.V_F = V_F.copy()
            self.V_ref = V_F.copy()
            self.w_OR = V_F.copy()
            self.V_F_tick = V_F.copy()
        dV = V_F - self.V_F
        flipped = visible != self.visible if self.started else np.zeros(len(visible), bool)
        # events: integrated variation against Theta^F (5.3.1); appearing or vanishing is not a
        # variation of the features (they are unknown while unseen): the integrals restart
        self.V_ref[flipped] = V_F[flipped]
        ticks = self.clock.steps(frame.t)  # on the model's clock, not per frame
        if ticks:
            fe = np.abs(V_F - self.V_ref) >= cfg.theta_F
            self.V_ref = np.where(fe, V_F, self.V_ref)
            last = self.V_F_tick
            for k in range(ticks):  # eq. 12, once per tick; between frames V^F interpolated
                target = V_F if k == ticks - 1 else last + (k + 1) / ticks * (V_F - last)
                self.w_OR = self.w_OR + cfg.eta_OR * (target - self.w_OR)
            self.V_F_tick = V_F
        else:
            fe = np.zeros_like(self.V_ref, dtype=bool)
        V_OR = F(np.sum(self.w_OR * V_F, axis=1))  # eq. 11
        # nesting and hiding
        vanished = self.visible & ~visible
        back = visible & (self.inside >= 0)  # a nested cup seen again (from above, inside)
        self.seen_in[back] = self.inside[back]
        self.inside[visible] = OUTSIDE
        self.hider[visible] = OUTSIDE
        nests = self._hide(vanished, visible, positions) if vanished.any() else []
        self.hider[(self.hider >= 0) & ~visible[np.maximum(self.hider, 0)]] = OUTSIDE  # hider gone
        # positions: seen; nested: the container's (transitively); hidden by a hand: where last seen
        pos = np.where(visible[:, None], positions, np.nan)
        nested = self.inside >= 0
        root = self.inside.copy()
        while nested.any():
            nxt = self.inside[np.maximum(root, 0)]
            deeper = nested & (nxt >= 0) & (nxt != root)
            if not deeper.any():
                break
            root = np.where(deeper, nxt, root)
        hidden = self.hider >= 0
        if hidden.any():
            # hidden in the hand that held it (in its subnetwork when it vanished: a carried cup the
            # hand covers): it moves with that hand; hidden under a hand not holding it: it stays
            h = np.maximum(self.hider, 0)
            carried = hidden & ~self.is_cup[h] & self.hider_had[np.arange(len(h)), np.arange(len(h))]
            carried &= visible[h] & np.isfinite(pos[h]).all(axis=1) & np.isfinite(self.position[h]).all(axis=1)
            self.held_at[carried] += pos[h[carried]] - self.position[h[carried]]
            pos[hidden] = self.held_at[hidden]
        if nested.any():
            pos[nested] = pos[root[nested]]
        # subnetworks: co-located visible objects, plus what is hidden there or nested in them
        ok = visible & np.isfinite(pos).all(axis=1)
        p = np.where(ok[:, None], pos, 0.0)
        d2 = np.sum((p[:, None, :] - p[None, :, :]) ** 2, axis=2)
        close = self._close(ok, d2, np.asarray(frame.visible, bool), frame.t)
        label = components(close)
        net = np.where(ok, label, OUTSIDE)
        for l in np.flatnonzero(hidden):
            h = self.hider[l]
            near = np.sum((pos[h] - self.held_at[l]) ** 2) < cfg.colocation_radius**2
            net[l] = net[h] if near else OUTSIDE
        if nested.any():
            net[nested] = net[root[nested]]
        if (self.hider >= 0).any():
            nests += self._lowered(visible, net)
        kept = self.seen_in >= 0
        if kept.any():  # a cup seen apart from the cup it was in is out of it
            c = np.maximum(self.seen_in, 0)
            apart = kept & visible & ((net != net[c]) | (net == OUTSIDE))
            self.seen_in[apart] = OUTSIDE
        # structural events, reported to every member of the subnetwork where they happened
        events = np.where(fe.any(axis=1) & ~flipped, EV_FEATURE, 0)
        if self.started:
            was = self.net
            now_in, was_in = net != OUTSIDE, was != OUTSIDE
            steady = now_in & was_in & ~flipped
            same_now = (net[:, None] == net[None, :]) & now_in[:, None]
            same_was = (was[:, None] == was[None, :]) & was_in[:, None]
            met = same_now & ~same_was & steady[None, :] & steady[:, None]  # pairs that came together
            joined = met.any(axis=1)
            parted = (same_was & ~same_now & steady[None, :]).any(axis=1) & steady
            cups_met = np.zeros(len(net), bool)
            for l in np.flatnonzero((met & self.is_cup[:, None] & self.is_cup[None, :]).any(axis=1)):
                cups_met |= net == net[l]
            events = (events | np.where(joined, EV_CONTACT, 0) | np.where(parted, EV_SEPARATION, 0)
                      | np.where(cups_met, EV_STACK, 0))
            for c in nests:
                if net[c] != OUTSIDE:
                    events[net == net[c]] |= EV_DISAPPEAR
        self.V_F, self.visible, self.position, self.net = V_F, visible, pos, net
        self.started = True
        return Recognition(V_F, dV, self.w_OR.copy(), V_OR, net.copy(), self.inside.copy(), pos, visible, events, fe,
                           ticks)

