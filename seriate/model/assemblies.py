"""Cell assemblies (section 5.3.3): creation, feature learning, satisfaction, activity, precedence.

All assemblies live in preallocated numpy arrays that double when full; the tick loop has no
Python object per assembly. An assembly i is a copy of the information at the focused location
when an event was detected there:

- members: the objects of the OR subnetwork there (visible and nested), and its feature
  constraints F^CA_i = every OR feature of those objects (each feature of a visible object is
  active: it had an event when the object first appeared, its units jumping from zero, eq. 1);
- w^CA (initialised to w^OR, eq. 13 afterwards) and the feature threshold Theta^CA-F (the running
  mean of w^CA V^F over the ticks the assembly is satisfied) are kept per object-feature entry;
- location: where it was made; it perceives its members only there, within ``location_radius``
  ("a distinct CA is created corresponding to each location and event", 6.2);
- V^SA-O_i = 1 when the focus is on its subnetwork (the focused object is one of its members or
  with one; the observer passes that subnetwork), and the members are at the CA's location;
- A/B of eq. 15: ``per_feature`` sums min(Theta_k, d_k) and max(Theta_k, d_k) over the entries k,
  d_k = w^OR_k V^F_k of the objects now in its members' subnetwork(s) (a positive, symmetric similarity that equals the
  paper's min/max when there is one entry); ``paper_sum`` takes min/max of the two sums, as in the
  paper, where "different combinations of features can satisfy the threshold" (5.3.3);
- S_i = H(A/B, theta_s) V^SA-O_i (eq. 15), V_i(t) = F_mem(S_i + tau V_i(t - 1)) (eq. 14);
- states: satisfied (S > 0), maximally satisfied (in each subnetwork, the newest satisfied one,
  see ``_maximally_satisfied``), active (V > theta_active), silent (otherwise);
- precedence (5.4) is learnt by the maximally satisfied CAs from every other CA with an activity
  (V > 0; the rule is graded by V_j, so a long-decayed predecessor gives a weak link): the
  paper's r_ji encodes "the distance between the moments when the two CAs maximally satisfied
  the state of the world", and a state that recurs (the recursion of the nesting task makes a
  cup held over its recipient look like the grasp of the next step) then does not learn links
  from CAs that come after its own moment.

An event makes a new assembly only if no assembly with the same members is satisfied already
(the event is new to the structure).
"""

from __future__ import annotations

import numpy as np

from ..configbase import validate
from .config import AssemblyConfig
from .precedence import precedence_update
from .recognition import N_F
from .units import F_mem, H_threshold

SILENT, ACTIVE, SATISFIED, MAX_SATISFIED = 0, 1, 2, 3
STATE_NAMES = ("silent", "active", "satisfied", "maximally satisfied")
STRUCTURAL_KINDS = ("visible", "grasp", "nest", "release", "contact")
KINDS = ("visible", "shape", "grasp", "carry", "nest", "reach", "release", "contact", "lower", "move", "rotate", "change")


class CellAssemblies:
    """The CA layer over n objects (entries = n objects x 5 OR features)."""

    def __init__(self, cfg: AssemblyConfig, n_objects: int):
        validate(cfg, prefix="model.assemblies.")
        self.cfg = cfg
        self.n_obj = n_objects
        self.E = n_objects * N_F
        self.m = 0
        self._alloc(cfg.capacity)

    # -- storage -------------------------------------------------------------------------------
    def _alloc(self, cap: int) -> None:
        n, E = self.n_obj, self.E
        self.cap = cap
        self.members = np.zeros((cap, n), bool)
        self.mask = np.zeros((cap, E), bool)
        self.w = np.zeros((cap, E))  # w^CA-F, eq. 13
        self.theta = np.zeros((cap, E))  # Theta^CA-F per entry (masked)
        self.n_upd = np.zeros(cap, np.int64)
        self.loc = np.full((cap, 3), 1e9)  # [m]
        self.kind = np.zeros(cap, np.int16)
        self.visible_ca = np.zeros(cap, bool)
        self.created_t = np.full(cap, np.nan)  # [s]
        self.V = np.zeros(cap)  # eq. 14
        self.S = np.zeros(cap)  # eq. 15
        self.AB = np.zeros(cap)
        self.state = np.zeros(cap, np.int8)
        self.group = np.full(cap, -1, np.int64)  # subnetwork label the CA's members are in now
        self._net = np.full(n, -1)  # subnetwork labels of the objects at the last satisfaction
        self.W_P = np.zeros((cap, cap))  # W_P[j, i] = w_ji^CA-P (section 5.4)

    def _grow(self) -> None:
        old = {k: getattr(self, k) for k in ("members", "mask", "w", "theta", "n_upd", "loc",
                                             "kind", "visible_ca", "created_t", "V", "S", "AB", "state", "group", "W_P")}
        m = self.m
        self._alloc(2 * self.cap)
        for k, a in old.items():
            if k == "W_P":
                self.W_P[:m, :m] = a[:m, :m]
            else:
                getattr(self, k)[:m] = a[:m]

    def add(self, members: np.ndarray, drive: np.ndarray, w_or: np.ndarray, location: np.ndarray,
            kind: str, t: float, visible: bool = False) -> int:
        """Create an assembly inheriting the features of ``members`` (n,) bool; ``drive`` and ``w_or``
        are the (n, 5) current w^OR V^F and w^OR. Returns its index."""
        if self.m == self.cap:
            self._grow()
        i = self.m
        mask = np.repeat(members, N_F)
        self.members[i] = members
        self.mask[i] = mask
        self.w[i] = np.where(mask, w_or.reshape(-1), 0.0)
        self.theta[i] = np.where(mask, drive.reshape(-1), 0.0)
        self.n_upd[i] = 1
        self.loc[i] = np.where(np.isfinite(location), location, 1e9)  # [m]; unknown: never near
        self.kind[i] = KINDS.index(kind)
        self.visible_ca[i] = visible
        self.created_t[i] = t
        self.V[i] = 0.0
        self.S[i] = self.AB[i] = 1.0  # a copy of what the focus sees satisfies it at creation
        self.state[i] = SATISFIED
        self.W_P[i, : self.m + 1] = 0.0
        self.W_P[: self.m + 1, i] = 0.0
        self.m += 1
        return i

    # -- eq. 15 ----------------------------------------------------------------------------------
    def _ab(self, theta: np.ndarray, d: np.ndarray) -> np.ndarray:
        """A/B of eq. 15 for rows of thresholds ``theta`` (k, E) against drives ``d`` (k, E)."""
        if self.cfg.satisfaction == "every_feature":
            lo, hi = np.minimum(theta, d), np.maximum(theta, d)
            ratio = np.divide(lo, hi, out=np.ones_like(lo), where=hi > 0)
            return np.where(hi.any(axis=1), ratio.min(axis=1), 0.0)
        if self.cfg.satisfaction == "feature_sum":
            A = np.minimum(theta, d).sum(axis=1)
            B = np.maximum(theta, d).sum(axis=1)
        else:
            st, sd = theta.sum(axis=1), d.sum(axis=1)
            A, B = np.minimum(st, sd), np.maximum(st, sd)
        return np.divide(A, B, out=np.zeros(len(theta)), where=B > 0)

    def satisfaction(self, net: np.ndarray, position: np.ndarray, drive: np.ndarray,
                     in_focus: np.ndarray) -> None:
        """A/B, V^SA-O and S (eq. 15) of every assembly, and its subnetwork ``group``.

        net: (n,) subnetwork label of each object (-1 out of view); position: (n, 3) [m];
        drive: (n, 5) w^OR V^F; in_focus: (n,) bool, the attended objects (the focused object's
        subnetwork). Each assembly
        compares its thresholds with the current drives of the subnetwork(s) its members are in.
        Only the assemblies the focus covers (V^SA-O = 1) are evaluated: S = 0 for the others.
        """
        m, n = self.m, self.n_obj
        self.AB[:m] = 0.0
        self.S[:m] = 0.0
        self.group[:m] = -1
        self._net = net
        if m == 0 or not in_focus.any():
            return
        cand = np.flatnonzero(self.members[:m] @ in_focus)  # a member is in the focus
        if cand.size == 0:
            return
        mem = self.members[cand]
        ok = np.all(np.isfinite(position), axis=1)
        seen = mem & ok[None, :]
        cnt = seen.sum(axis=1)
        centre = (seen @ np.where(ok[:, None], position, 0.0)) / np.maximum(cnt, 1)[:, None]
        dist2 = np.sum((centre - self.loc[cand]) ** 2, axis=1)
        placed = (cnt > 0) & (dist2 < self.cfg.location_radius**2)  # V^SA-O_i
        cand, mem = cand[placed], mem[placed]
        if cand.size == 0:
            return
        onehot = (net[:, None] == np.arange(n)[None, :]) & (net[:, None] >= 0)  # (objects, labels)
        nets = (mem @ onehot) > 0  # (k, labels): subnetworks its members are in now
        here = (nets @ onehot.T) > 0  # (k, n): the objects there now
        d = np.repeat(here, N_F, axis=1) * drive.reshape(1, -1)
        AB = self._ab(self.theta[cand], d)
        self.AB[cand] = AB
        self.S[cand] = H_threshold(AB, self.cfg.theta_s)
        self.group[cand] = np.argmax(nets, axis=1)

    def knows(self, members: np.ndarray, centre: np.ndarray, d: np.ndarray) -> bool:
        """True if an assembly with exactly these members, made near ``centre`` [m], is satisfied by
        the drives ``d`` (E,) of their subnetwork."""
        m = self.m
        dist2 = np.sum((self.loc[:m] - np.where(np.isfinite(centre), centre, -1e9)) ** 2, axis=1)
        near = dist2 < self.cfg.location_radius**2
        same = np.flatnonzero(np.all(self.members[:m] == members, axis=1) & near)
        if same.size == 0:
            return False
        return bool((self._ab(self.theta[same], np.tile(d, (same.size, 1))) > self.cfg.theta_s).any())

    def made_since_structure(self, members: np.ndarray, kind: str, centre: np.ndarray) -> bool:
        """True if a CA of ``kind`` with exactly these members was made near ``centre`` [m] (within
        ``location_radius``) since the newest CA of those members made by the first parsing or a
        structural event (contact, parting, nesting): "a distinct CA is created corresponding to
        each location and event" (6.2), so a hand turning as it sets off and again over the cup it
        will grasp makes two CAs, a movement that speeds up and slows down in one place one."""
        m = self.m
        made_by_structure = np.isin(self.kind[:m], [KINDS.index(k) for k in STRUCTURAL_KINDS])
        dist2 = np.sum((self.loc[:m] - np.where(np.isfinite(centre), centre, -1e9)) ** 2, axis=1)
        here = dist2 < self.cfg.location_radius**2
        same = np.all(self.members[:m] == members, axis=1) & (made_by_structure | here)
        same = np.flatnonzero(same)
        if same.size == 0:
            return False
        kinds = self.kind[same]
        structural = np.isin(kinds, [KINDS.index(k) for k in STRUCTURAL_KINDS])
        start = same[np.flatnonzero(structural)[-1]] if structural.any() else -1
        return bool(np.any((same > start) & (kinds == KINDS.index(kind))))

    # -- eqs. 13, 14 and precedence ---------------------------------------------------------------
    def update(self, V_F: np.ndarray, dV_F: np.ndarray) -> None:
        """Activities (eq. 14), thresholds, feature weights (eq. 13), precedence links (5.4)."""
        m, cfg = self.m, self.cfg
        if m == 0:
            return
        V = F_mem(self.S[:m] + cfg.tau * self.V[:m])  # eq. 14
        self.V[:m] = V
        sat = self.S[:m] > 0
        vf, dv = V_F.reshape(-1), np.abs(dV_F.reshape(-1))
        si = np.flatnonzero(sat)
        if si.size:  # running feature threshold over the ticks the CA is satisfied
            n = self.n_upd[si][:, None]
            self.theta[si] = (self.theta[si] * n + np.where(self.mask[si], self.w[si] * vf, 0.0)) / (n + 1)
            self.n_upd[si] += 1
        active = V > cfg.theta_active
        ai = np.flatnonzero(active)  # "an activated CA learns" (5.3.3): eq. 13 for the active ones
        if ai.size:
            w = self.w[ai]
            dw = cfg.eta_CA * V[ai, None] * ((1.0 - dv) * (vf - w) - dv * w)  # eq. 13
            self.w[ai] = np.where(self.mask[ai], w + dw, 0.0)
        best = self._maximally_satisfied(sat)
        # 5.4: "a satisfied CA can learn a set of precedence links from other activated CAs", by a
        # rule graded in the predecessor's activity (dw = eta V_j (r_ji - w), r_ji = V_j / V_i): a
        # CA that has decayed far since it was satisfied gives a weak link, "the strength of the
        # connection will reflect the temporal lag". Every CA with an activity is presynaptic, not
        # only those above theta_active (the states' threshold): cut off there, a lag longer than
        # ~10 s between two steps on different subnetworks (the nest of one hand, the grasp of the
        # other after the caretaker's pause for its sentences) left no link at all, and the next
        # move's chain, unanchored, was read inside the one before (docs/speech.md, "Gaze off")
        precedence_update(self.W_P[:m, :m], V, best, V > 0.0, cfg.eta)
        state = np.where(active, ACTIVE, SILENT).astype(np.int8)
        state[sat] = SATISFIED
        state[best] = MAX_SATISFIED
        self.state[:m] = state

    def _maximally_satisfied(self, sat: np.ndarray) -> np.ndarray:
        """(m,) bool: in each subnetwork, the maximally satisfied CA: the newest satisfied one.

        The newest copy of a state is the one that satisfies the present best: "with the creation
        of any new CA, early CAs tend to satisfy in a smaller manner the CSW" (5.3.3). Ranking by
        A/B instead lets a state that recurs in the nesting task (a hand holding a cup over its
        recipient looks like the grasp of the next step) learn precedence links from the CAs that
        came after its own moment; on the scripted demonstrations the order read back then fails
        in 20 of 20 seeds, against 0 of 60 with the newest.
        """
        m = self.m
        best = np.zeros(m, bool)
        idx = np.flatnonzero(sat)
        if idx.size == 0:
            return best
        g = self.group[idx]
        order = np.lexsort((-idx, g))  # by group, newest first
        first = np.ones(idx.size, bool)
        first[1:] = g[order][1:] != g[order][:-1]
        best[idx[order][first]] = True
        return best
