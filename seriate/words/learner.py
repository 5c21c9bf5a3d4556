"""Word units and their associations with the child's OR units and feature units (sections 3,
5.3.2 and 8 of Marian & Billard), for one child or a cohort of S children.

Per tick, for the word forms W heard so far and the child's n object units:

- **word units**: ``V_w(t) = F_mem(h_w(t) + tau V_w(t - 1))`` (the form of eq. 14), h_w = 1 while
  the word form is heard (``words.word_duration``), tau the model's memory decay
  (:func:`~seriate.words.config.memory_tau`): a word stays active for seconds after it is heard;
- **the gate**: what the child attends, the winner-take-all output V^SA-O of eq. 6 (the focus, to
  which the caretaker's gaze contributes through eqs. 4-5: the focus of joint attention); an
  object the child does not attend learns nothing;
- **associations with the OR units** (eq. 11): for the attended object l,
  ``dA_wl = eta dt V_w (V^OR_l - sum_w' V_w' A_w'l)``. The error term is the bootstrapping: the
  words active together predict the attended object by their associations; a word already known
  (A large) explains its referent, leaving little error for the other words of the utterance to
  bind to it, so they bind to what is not yet explained (mutual exclusivity emerges from it; a
  function word heard with everything ends up spread thinly over everything);
- **the alignment** (``words.alignment``): far from its asymptote the error is never small, so
  the error term alone hardly blocks. Each active word's increment (and its co-activity with
  the attended object's feature units, below) is weighted by its share of the credit for the
  object, ``g_w = p(l|w) sum V / sum_w' V_w' p(l|w')`` with ``p(l|w) = (A_wl + lambda) /
  (sum_k A_wk + n lambda)`` (:func:`credit`; Fazly, Alishahi & Stevenson 2010's alignment): a
  word that already names the object takes more of it, one that names another object less (an
  object with a name is a poor referent for another word, Markman & Wachtel 1988); the shares
  sum to what eq. 11 gives (sum V_w g_w = sum V_w), and with nothing learned every g_w = 1.
  The credit is read when the focus moves to another object or a word begins or ends (between
  those the active words' activities decay together), so a tick costs one more product;
- **associations with the feature units** (eq. 10): the scalar feature unit F(sum_j V^E_j^2)
  cannot tell red from green of the same brightness, so each component of the colour, size and
  shape external units feeds a bank of tuned units (a population code of its value,
  :func:`value_units`); B_wu cumulates the word's co-activity with each tuned unit of the
  attended object (dB_wu = V_w a_u dt), B0_u the time each was attended at all. What the word
  is bound to in feature f is where p_w = B_w / m_w exceeds q = B0 / m0 (the lift
  L+ = max(0, p - q)); its *selectivity* c_wf is their distance (total variation, in [0, 1]).
  A colour word heard with red objects of every shape and size has a high c_colour and its lift
  on high R, low G, low B; its c_shape and c_size stay near 0. (The co-activity is gathered per
  object unit and folded into B when that object's units change: exact, and the tuned units of
  a static object are computed once per display rather than every tick.)

The **response** of the active words on object l (the top-down cue a heard word gives the
attention, eq. 5, at test) is ``R_l = sum_w V_w (A_wl + a_w sum_u L+_wu a_u(l) / 9)``,
a_w = max_l A_wl: the OR association for an object the word was bound to, the feature
match for any object, new ones included. The cue itself is V^T = H(R, theta) (eq. 15's threshold,
theta = ``words.recall_threshold``, :meth:`WordLearner.top_down`): a weakly bound word evokes nothing.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from ..model.units import F_mem, H_threshold
from .config import WordsConfig
from .errors import ChildFileError
from .perception import WORD_FEATURES

FORMAT = "seriate.child/1"
N_TUNED = 5  # tuned units per component of a word-relevant feature
TUNED_CENTRES = np.linspace(0.1, 0.9, N_TUNED)  # their preferred values (external units, [0, 1])
TUNING_WIDTH = 0.1  # their tuning width (the spacing of the centres is 0.2)
_NF = len(WORD_FEATURES)
_NU = _NF * 3 * N_TUNED
_STATE = ("A", "m", "B", "m0", "B0")  # what a child's file holds


def value_units(V_E: np.ndarray) -> np.ndarray:
    """(m, 45) feature-value units of (m, 3, 3) colour, size and shape external units: per
    component, N_TUNED units with Gaussian tuning, normalised to sum 1 (a population code of the
    value that the scalar feature unit of eq. 10, F(sum_j V^E_j^2), does not keep: red and green
    of equal brightness have the same V^F)."""
    x = V_E.reshape(len(V_E), _NF * 3, 1)
    g = np.exp(-0.5 * ((x - TUNED_CENTRES) / TUNING_WIDTH) ** 2)
    g /= g.sum(axis=2, keepdims=True)
    return g.reshape(len(V_E), -1)


def credit(A: np.ndarray, A_l: np.ndarray, V: np.ndarray, lam: float) -> np.ndarray:
    """(..., W) each active word's share of the credit for the attended object l, relative to an
    equal share (the alignment of Fazly, Alishahi & Stevenson 2010's cross-situational learner):
    g_w = p(l|w) sum_w' V_w' / sum_w' V_w' p(l|w'), p(l|w) = (A_wl + lam) / (sum_k A_wk + n lam)
    the word's referents so far (A: (..., W, n), A_l: (..., W) its column l). A word that already
    names l takes more of it, one that names something else less: an object with a name is a poor
    referent for another word (Markman & Wachtel 1988). Equal referents (nothing learned yet,
    or lam large) give g = 1: eq. 11 as written. sum_w V_w g_w = sum_w V_w."""
    p = (A_l + lam) / (A.sum(axis=-1) + A.shape[-1] * lam)
    Vp = (V * p).sum(axis=-1, keepdims=True)
    return np.where(Vp > 0, p * V.sum(axis=-1, keepdims=True) / np.where(Vp > 0, Vp, 1.0), 1.0)


class WordLearner:
    """Word units and associations of S children over n object units (arrays grow as needed)."""

    def __init__(self, cfg: WordsConfig, object_ids: tuple[str, ...], S: int = 1, words: tuple[str, ...] = ()):
        self.cfg = cfg
        self.S = S
        self.object_ids: list[str] = []
        self.words: list[str] = []
        self._queue: list = []  # one child's ticks not yet run (step), run in order by _run()
        self._A = np.zeros((S, 0, 0))  # word -> OR unit associations (A)
        self._m = np.zeros((S, 0))  # cumulated co-activity of each word with the focus [s]
        self._B = np.zeros((S, 0, _NU))  # co-activity of each word with each feature-value unit [s]
        self._m0 = np.zeros(S)  # [s] time the child attended anything
        self._B0 = np.zeros((S, _NU))  # time each feature-value unit was attended [s]
        # co-activity per object unit not yet folded into B (exact while an object's units stay
        # the same: the feature-value units are computed once per object and display, not per tick)
        self._C = np.zeros((S, 0, 0))  # [s] word x object
        self._C0 = np.zeros((S, 0))  # [s] object
        self._U = np.zeros((S, 0, _NF * 3))  # the external units they were accumulated with
        self._views = None  # one child's per-column views of A (_run)
        self._units_q: dict = {}  # one child's column -> the bytes of the external units last queued for it
        # one child's co-activity not yet in C: per object, sum V over its ticks, their dt and number
        self._sumV_one, self._dt_one, self._n_one = np.zeros((0, 0)), [], []
        self._V = np.zeros((S, 0))  # word units (V)
        self.heard_until = np.zeros((S, 0))  # [s]
        # h of eq. 14's form, (t < heard_until) as 0/1, kept while t stays in [_h_from, _h_until)
        # (between two ends of hearing; hear() invalidates it); _h_any: some word is heard
        self._h, self._h_from, self._h_until, self._h_any = np.zeros((S, 0)), np.inf, -np.inf, False
        self._V_zero = True  # every word unit exactly 0 (at rest): decaying it changes nothing
        self._h_new = False  # h was recomputed (a word began or ended) since the last step read it
        # the alignment (eq. 11's increment shared by credit): each child's credit per word, the
        # object column it is for, and whether it is to be read again (a word began or ended)
        self._credit, self._credit_col, self._credit_stale = np.ones((S, 0)), np.full(S, -1), np.ones(S, bool)
        self.add_objects(object_ids)
        self.add_words(words)

    # --- vocabulary and objects -------------------------------------------------------------
    def add_words(self, words) -> list[int]:
        """Word units for new word forms; returns the indices of ``words``."""
        new = [w for w in dict.fromkeys(words) if w not in self.words]
        if new:
            self._run()
            self._flush_one(range(len(self._n_one)))
            k = len(new)
            S, n = self.S, len(self.object_ids)
            self.words += new
            self._A = np.concatenate([self._A, np.zeros((S, k, n))], axis=1)
            self._B = np.concatenate([self._B, np.zeros((S, k, _NU))], axis=1)
            self._m = np.concatenate([self._m, np.zeros((S, k))], axis=1)
            self._C = np.concatenate([self._C, np.zeros((S, k, n))], axis=1)
            self._V = np.concatenate([self._V, np.zeros((S, k))], axis=1)
            self.heard_until = np.concatenate([self.heard_until, np.full((S, k), -np.inf)], axis=1)
            self._h_until = -np.inf
            self._credit = np.ones((S, len(self.words)))
            self._credit_stale[:] = True
            self._resize_one()
        return [self.words.index(w) for w in words]

    def add_objects(self, object_ids) -> np.ndarray:
        """Columns for new object units; returns the column of each of ``object_ids``."""
        new = [o for o in dict.fromkeys(object_ids) if o not in self.object_ids]
        if new:
            self._run()
            self._flush_one(range(len(self._n_one)))
            self.object_ids += new
            S, k = self.S, len(new)
            self._A = np.concatenate([self._A, np.zeros((S, len(self.words), k))], axis=2)
            self._C = np.concatenate([self._C, np.zeros((S, len(self.words), k))], axis=2)
            self._C0 = np.concatenate([self._C0, np.zeros((S, k))], axis=1)
            self._U = np.concatenate([self._U, np.full((S, k, _NF * 3), np.nan)], axis=1)
            self._credit_stale[:] = True
            self._resize_one()
        return np.array([self.object_ids.index(o) for o in object_ids], int)

    # --- copies ------------------------------------------------------------------------------
    def __getstate__(self) -> dict:
        """The state without the cached views (of A, V, the per-object sums, h): a copy
        (``copy.deepcopy``, pickle) would otherwise write into copies of them, detached from its
        own arrays (a deep-copied child heard nothing: its word units stayed 0)."""
        self._run()
        d = self.__dict__.copy()
        d["_views"] = None
        d.pop("_sumV_rows", None)
        d.pop("_h_row", None)
        return d

    def __setstate__(self, d: dict) -> None:
        self.__dict__.update(d)
        if "_sumV_one" in d:
            self._sumV_rows = list(self._sumV_one)  # its rows as views, of this copy's sums
        if "_h" in d and self._h.shape[0]:
            self._h_row = self._h[0]

    def _resize_one(self) -> None:
        """One child's per-object sums (_run) for the current words and objects, all folded."""
        n, W = len(self.object_ids), len(self.words)
        self._sumV_one = np.zeros((n, W))
        self._sumV_rows = list(self._sumV_one)  # its rows as views
        self._dt_one, self._n_one = [0.0] * n, [0] * n
        self._incr = np.zeros(W)  # one child's association increment (preallocated)
        self._units_q = {}  # (a column's units are queued again at its next focus: _run compares them)

    # --- hearing and learning ---------------------------------------------------------------
    def start_episode(self) -> None:
        """A new episode, on a clock of its own: the word units at rest, nothing being heard (as
        in a child loaded from its file; an earlier episode's ``heard_until`` is on its clock)."""
        self.rest()
        self.heard_until[:] = -np.inf
        self._h_until = -np.inf

    def rest(self) -> None:
        """The word units at rest (V = 0), as between the trials of a test."""
        self._run()
        self._V[:] = 0.0
        self._V_zero = True
        self._credit_stale[:] = True

    def hear(self, word_index: np.ndarray, t: float) -> None:
        """Child s hears word ``word_index[s]`` from ``t`` [s] (-1: child s hears nothing)."""
        word_index = np.broadcast_to(np.asarray(word_index, int), (self.S,))
        s = np.flatnonzero(word_index >= 0)
        self.heard_until[s, word_index[s]] = t + self.cfg.word_duration
        if len(s):
            self._h_until = -np.inf  # h is recomputed at the next step

    def _hearing(self, t: float) -> bool:
        """h = (t < heard_until) for the step at ``t``, recomputed only when t leaves the interval
        where it stays the same (a word's end of hearing) or a word was heard; True if some h = 1.
        (``_h`` is replaced, never written in place: a queued tick keeps the h it was heard with.)"""
        if not self._h_from <= t < self._h_until:
            hu = self.heard_until
            on = t < hu
            self._h = on.astype(float)
            self._h_row = self._h[0]
            self._h_any = bool(on.any())
            self._h_from = float(hu[~on].max(initial=-np.inf))
            self._h_until = float(hu[on].min(initial=np.inf))
            self._h_new = True
        return self._h_any

    @property
    def V(self) -> np.ndarray:
        """(S, W) the word units."""
        if self._queue:
            self._run()
        return self._V

    @V.setter
    def V(self, value: np.ndarray) -> None:
        self._run()
        self._V, self._V_zero = value, False
        self._credit_stale[:] = True

    @property
    def A(self) -> np.ndarray:
        """(S, W, n) the word -> OR unit associations."""
        if self._queue:
            self._run()
        return self._A

    @A.setter
    def A(self, value: np.ndarray) -> None:
        self._run()
        self._A = value
        self._credit_stale[:] = True

    def step(self, t: float, dt: float, tau: float, V_SA_O: np.ndarray, V_OR: np.ndarray,
             V_E: np.ndarray, columns: np.ndarray | None = None, learn: bool = True) -> None:
        """One tick at ``t`` [s], ``dt`` [s] after the previous one; ``tau`` the per-tick decay.

        V_SA_O, V_OR: (S, n') of the perceived objects; V_E: (S, n', 3, 3); ``columns`` maps
        them to the learner's object units (default: the same order).

        One child (S = 1) queues what the tick needs of its arguments (h, the focus, its V^OR, its
        external units if they changed) and :meth:`_run` runs the queued ticks in order, the same
        operations on the same values as tick by tick (bit-identical), in a loop of their own,
        when 512 are queued or anything reads the learner's state (V, A, m, B, ...; :meth:`flush`).
        """
        if self.S == 1:  # one child: what the tick needs of its arguments, queued (_run runs it)
            hearing = self._h_any if self._h_from <= t < self._h_until else self._hearing(t)
            h = self._h_row if hearing else None
            new, self._h_new = self._h_new, False
            c = f = -1
            o, x = 0.0, None
            if learn and self.words:
                f = int(V_SA_O.argmax())  # the focus (eq. 6)
                if V_SA_O.item(f) > 0:
                    c = f if columns is None else int(columns[f])
                    o = V_OR.item(f)
                    xv = V_E[0, f]
                    units = xv.tobytes()  # the attended object's external units (C order, 72 bytes)
                    if units != self._units_q.get(c):  # not those last queued for its column: queued,
                        x = xv.reshape(-1).copy()  # _run compares them with the units gathered (_U)
                        self._units_q[c] = units
            q = self._queue
            q.append((dt, tau, h, c, o, x, new))
            if len(q) >= 512:
                self._run()
            return
        V = self._V  # eq. 14's form, in place: V = F_mem(h + tau V), h = 1 while heard
        if self._hearing(t):
            np.multiply(V, tau, out=V)
            np.add(V, self._h, out=V)
            np.tanh(V, out=V)
            self._V_zero = False
        elif not self._V_zero:  # at rest (every V exactly 0) and nothing heard: V stays 0
            np.multiply(V, tau, out=V)
            np.tanh(V, out=V)
        if self._h_new:  # a word began or ended: every child reads its words' credit again
            self._h_new = False
            self._credit_stale[:] = True
        if not learn or not self.words:
            return
        has = V_SA_O.max(axis=1) > 0
        if not has.any():
            return
        s = np.flatnonzero(has)
        f = np.argmax(V_SA_O[s], axis=1)  # the focus (eq. 6)
        col = f if columns is None else np.asarray(columns)[f]
        V = V[s]  # (s, W)
        A_f = self._A[s, :, col]  # (s, W)
        err = V_OR[s, f] - np.einsum("sw,sw->s", V, A_f)  # what the active words do not yet explain
        Vc = V
        if self.cfg.alignment:  # each word's share of the credit for the attended object
            read = self._credit_stale[s] | (self._credit_col[s] != col)
            if read.any():
                r = s[read]
                self._credit[r] = credit(self._A[r], A_f[read], V[read], self.cfg.alignment_prior)
                self._credit_stale[r], self._credit_col[r] = False, col[read]
            Vc = V * self._credit[s]
        self._A[s, :, col] = A_f + self.cfg.eta * dt * Vc * err[:, None]
        x = V_E[s, f].reshape(len(s), _NF * 3)  # the attended object's colour, size, shape units
        stale = ~np.all(self._U[s, col] == x, axis=1)  # its units changed: fold what it gathered
        if stale.any():
            self._fold(s[stale], col[stale])
            self._U[s[stale], col[stale]] = x[stale]
        self._C[s, :, col] += Vc * dt  # co-activity this tick [s] (each word's share)
        self._C0[s, col] += dt

    def flush(self) -> None:
        """Run the ticks still queued (reading V, A or anything learned does it too)."""
        self._run()

    def _run(self) -> None:
        """step() of one child, second half: the queued ticks in order. Per tick: eq. 14's form on
        the word units, and for the attended object's column c eq. 11's error rule on A's column
        (a kept view) and the co-activity summed per object as sum V (times its dt when folded:
        dt sum V, not sum dt V, equal to rounding); no work where it is exactly zero (word units
        at rest and nothing heard: V stays 0 and the increments are 0)."""
        q = self._queue
        if not q:
            return
        self._queue = []
        views = self._views
        if views is None or views[0] is not self._A or views[1] is not self._V:
            views = self._views = (self._A, self._V, self._V[0], [self._A[0, :, l] for l in range(len(self.object_ids))])
        V, cols, incr, rows, U = views[2], views[3], self._incr, self._sumV_rows, self._U[0]
        eta, dt_one, n_one = self.cfg.eta, self._dt_one, self._n_one
        # the ufuncs with their output as a positional argument and each scalar operand as a 0-d
        # array (a Python float costs a conversion per call, ~0.2-0.5 us): the same IEEE operations
        multiply, add, tanh, divide, add_reduce = np.multiply, np.add, np.tanh, np.divide, np.add.reduce
        align, A0, g = self.cfg.alignment, views[0][0], self._credit[0]
        stale, gcol, Vc, den = bool(self._credit_stale[0]), int(self._credit_col[0]), incr.copy(), incr.copy()
        lam, nlam = np.array(self.cfg.alignment_prior), np.array(len(self.object_ids) * self.cfg.alignment_prior)
        tau0, e0, k0, tau_last = np.zeros(()), np.zeros(()), np.zeros(()), None
        rest = self._V_zero  # (kept here, written back after the loop)
        for dt, tau, h, c, o, x, new in q:
            stale |= new
            if tau != tau_last:
                tau0[()] = tau_last = tau
            if h is not None:  # V = F_mem(h + tau V), in place
                multiply(V, tau0, V)
                add(V, h, V)
                tanh(V, V)
                rest = False
            elif not rest:
                multiply(V, tau0, V)
                tanh(V, V)
            if c < 0:
                continue
            if x is not None and not (U[c] == x).all():  # its units changed: fold what it gathered
                self._fold(np.zeros(1, int), np.array([c]))
                U[c] = x
            if dt != dt_one[c]:
                self._flush_one((c,))
                dt_one[c] = dt
            n_one[c] += 1
            if rest:
                continue
            A = cols[c]  # A += eta dt (V^OR - V.A) V g (g: the words' credit, 1 without alignment)
            e0[()] = eta * dt * (o - float(V.dot(A)))
            if align:
                if stale or c != gcol:  # a word began or ended, or the focus moved: read the credit
                    add_reduce(A0, 1, None, den)  # credit(), in place: sum_k A_wk
                    add(den, nlam, den)
                    add(A, lam, g)
                    divide(g, den, g)
                    Vp = float(V.dot(g))
                    if Vp > 0:
                        k0[()] = float(add_reduce(V)) / Vp
                        multiply(g, k0, g)
                    else:
                        g.fill(1.0)
                    stale, gcol = False, c
                multiply(V, g, Vc)
                multiply(Vc, e0, incr)
                add(A, incr, A)
                add(rows[c], Vc, rows[c])  # each word's share of the co-activity, / dt
                continue
            multiply(V, e0, incr)
            add(A, incr, A)
            add(rows[c], V, rows[c])  # co-activity this tick, / dt
        self._credit_stale[0], self._credit_col[0], self._V_zero = stale, gcol, rest

    def _flush_one(self, cols) -> None:
        """One child: add the co-activity and attended time summed in _run to C and C0."""
        for l in cols:
            if self._n_one[l]:
                self._C[0, :, l] += self._dt_one[l] * self._sumV_one[l]
                self._C0[0, l] += self._dt_one[l] * self._n_one[l]
                self._sumV_one[l] = 0.0
                self._n_one[l] = 0

    def _fold(self, s: np.ndarray, col: np.ndarray) -> None:
        """B_wu += C_wl a_u(l), m_w += C_wl (and B0, m0) for children s at object units col (one
        column per child), then C = 0 there (the queued ticks run first, unless _run folds)."""
        if self.S == 1:
            self._flush_one(col)
        ok = np.all(np.isfinite(self._U[s, col]), axis=1)
        s, col = s[ok], col[ok]
        if not len(s):
            return
        a = value_units(self._U[s, col].reshape(-1, _NF, 3))  # (k, 45) feature-value units
        C, C0 = self._C[s, :, col], self._C0[s, col]  # (k, W), (k,)
        self._m[s] += C
        self._B[s] += C[:, :, None] * a[:, None, :]
        self._m0[s] += C0
        self._B0[s] += C0[:, None] * a
        self._C[s, :, col] = 0.0
        self._C0[s, col] = 0.0

    def fold(self) -> None:
        """Fold all the co-activity gathered per object into the feature-value sums."""
        self._run()
        rows = np.arange(self.S)
        for l in range(len(self.object_ids)):
            self._fold(rows, np.full(self.S, l))

    @property
    def m(self) -> np.ndarray:
        """(S, W) each word's co-activity with the focus [s]."""
        self.fold()
        return self._m

    @property
    def B(self) -> np.ndarray:
        """(S, W, 45) each word's co-activity with each feature-value unit of the attended objects [s]."""
        self.fold()
        return self._B

    @property
    def m0(self) -> np.ndarray:
        """(S,) the time the child attended anything [s]."""
        self.fold()
        return self._m0

    @property
    def B0(self) -> np.ndarray:
        """(S, 45) the time each feature-value unit was attended [s]."""
        self.fold()
        return self._B0

    # --- reading what was learned -----------------------------------------------------------
    def lift(self) -> np.ndarray:
        """(S, W, 45) L+_wu = max(0, p_wu - q_u): how much more the feature-value unit u is
        attended while word w is active (p) than at all (q)."""
        B, m, B0, m0 = self.B, self.m, self.B0, self.m0
        p = np.divide(B, m[..., None], out=np.zeros_like(B), where=m[..., None] > 0)
        q = np.divide(B0, m0[:, None], out=np.zeros_like(B0), where=m0[:, None] > 0)
        return np.maximum(p - q[:, None, :], 0.0)

    def selectivity(self) -> np.ndarray:
        """(S, W, 3) c_wf in [0, 1]: the distance between what is attended of feature f while the
        word is active and what is attended of it at all (total variation, mean over components)."""
        L = self.lift().reshape(self.S, len(self.words), _NF, 3, N_TUNED)
        return L.sum(axis=4).mean(axis=3)

    def value(self) -> np.ndarray:
        """(S, W, 3, 3) the feature values a word is bound to: each component's tuned centres
        weighted by their lift."""
        L = self.lift().reshape(self.S, len(self.words), _NF, 3, N_TUNED)
        tot = L.sum(axis=4)
        return np.divide(L @ TUNED_CENTRES, tot, out=np.full_like(tot, np.nan), where=tot > 0)

    def referents(self, V_E: np.ndarray, columns: np.ndarray) -> np.ndarray:
        """(S, W, n') each word's response on objects with units V_E (S, n', 3, 3) at the
        learner's columns ``columns`` (-1: an object it never saw): A_wl + a_w sum_u L+_wu a_u(l) / 9."""
        columns = np.asarray(columns)
        A = np.where(columns[None, None, :] >= 0, self.A[:, :, np.maximum(columns, 0)], 0.0)  # (S, W, n')
        a = self.A.max(axis=2, initial=0.0)  # (S, W)
        u = value_units(V_E.reshape(-1, _NF, 3)).reshape(self.S, -1, _NU)  # (S, n', 45)
        match = np.einsum("swu,snu->swn", self.lift(), u) / (3 * _NF)  # in [0, mean selectivity]
        return A + a[..., None] * match

    def top_down(self, R: np.ndarray) -> np.ndarray:
        """The top-down cue V^T (eq. 5) of responses R: H(R, theta) (eq. 15's threshold), R clipped
        to [0, 1], theta = ``words.recall_threshold``: a word too weakly bound evokes nothing, and
        the attention is left to the objects' own saliency."""
        return H_threshold(np.clip(R, 0.0, 1.0), self.cfg.recall_threshold)

    def response(self, V_E: np.ndarray, columns: np.ndarray, words=None) -> np.ndarray:
        """(S, n') R of the active word units (or of ``words``' units at 1) on those objects."""
        V = self.V if words is None else np.eye(len(self.words))[np.asarray(words)]
        return np.einsum("sw,swn->sn", np.broadcast_to(V, (self.S, len(self.words))), self.referents(V_E, columns))

    # --- one child's learned state ------------------------------------------------------------
    def child(self, s: int) -> "WordLearner":
        """Child s of a cohort as a learner of its own."""
        one = WordLearner(self.cfg, tuple(self.object_ids), 1, tuple(self.words))
        self.fold()
        one.A = self.A[s:s + 1].copy()
        for name in ("m", "B", "m0", "B0"):
            setattr(one, "_" + name, getattr(self, "_" + name)[s:s + 1].copy())
        return one

    def lexicon(self, s: int = 0) -> list[dict]:
        """Each word with what it is bound to and how strongly, strongest first."""
        c, value = self.selectivity()[s], np.nan_to_num(self.value()[s], nan=0.5)
        out = []
        for w, word in enumerate(self.words):
            A = self.A[s, w]
            order = np.argsort(-A)
            total = float(A.sum())
            out.append({
                "word": word,
                "strength": float(A.max(initial=0.0)),
                "objects": [{"object": self.object_ids[j], "association": round(float(A[j]), 4)}
                            for j in order[:3] if A[j] > 0],
                "share": round(float(A.max(initial=0.0)) / total, 3) if total > 0 else 0.0,
                "features": {f: {"selectivity": round(float(c[w, i]), 3),
                                 "value": [round(float(v), 3) for v in value[w, i]]}
                             for i, f in enumerate(WORD_FEATURES)},
                "exposure_s": round(float(self.m[s, w]), 3),
            })
        out.sort(key=lambda e: -e["strength"])
        return out

    def save(self, path: str | Path) -> None:
        """Write child 0's learned state as JSON (atomically)."""
        path = Path(path)
        data = {
            "format": FORMAT, "words": self.words, "objects": self.object_ids,
            **{name: getattr(self, name)[0].tolist() for name in _STATE},
        }
        tmp = path.with_suffix(path.suffix + ".tmp")
        tmp.write_text(json.dumps(data))
        tmp.replace(path)

    @classmethod
    def load(cls, path: str | Path, cfg: WordsConfig) -> "WordLearner":
        path = Path(path)
        try:
            data = json.loads(path.read_text())
        except FileNotFoundError:
            raise ChildFileError(f"child file {str(path)!r} does not exist") from None
        except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
            raise ChildFileError(f"child file {str(path)!r} is not a readable JSON child ({exc})") from None
        if not isinstance(data, dict) or data.get("format") != FORMAT:
            raise ChildFileError(f"child file {str(path)!r} is not a {FORMAT} file")
        try:
            words, objs = [str(w) for w in data["words"]], [str(o) for o in data["objects"]]
            W, n = len(words), len(objs)
            one = cls(cfg, tuple(objs), 1, tuple(words))
            shapes = {"A": (W, n), "m": (W,), "B": (W, _NU), "m0": (), "B0": (_NU,)}
            for name, shape in shapes.items():
                arr = np.asarray(data[name], float).reshape(shape)
                if not np.all(np.isfinite(arr)):
                    raise ValueError(f"{name} is not finite")
                getattr(one, name)[0] = arr
        except (KeyError, TypeError, ValueError) as exc:
            raise ChildFileError(f"child file {str(path)!r} is truncated or inconsistent ({exc})") from None
        return one
