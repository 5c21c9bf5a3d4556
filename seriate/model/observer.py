"""The child watching: the whole model run over a FeatureFrame stream, and what it learned.

``observe(stream, cfg)`` runs attention (5.1), object recognition (5.3.1-2), the cell assemblies
(5.3.3) and precedence learning (5.4) over the frames, and returns a :class:`LearnedStructure`.
The model reads only the frames (never the simulator), so it runs alike on a live camera stream,
the ground-truth source, a recorded file or a scripted stream.

When a CA is made: at the first sight of each object (the first parsing of the scene), a *visible*
CA for its subnetwork; afterwards a *hidden* CA whenever an event detected in a subnetwork (5.3.1)
is seen by the focus, i.e. the focused object is one of its members or within ``focus_radius`` of
one. An event is integrated over ``event_window`` seconds from its onset (``contact_window`` for
objects meeting, parting or nesting): the events that follow within the window are part of it, and
the CA copies the state at the end of the window, not the first frames of a change. It is lost if
the focus has not seen it within ``event_memory`` seconds. Objects coming into contact, parting or
one disappearing into another always make a new CA (6.2: "whenever two objects come into contact, a
new representation (CA) of the event is constructed"); a feature event makes one only if no CA with
the same members, at that place, is satisfied by the new state already, and if no CA of its kind
and members was made at that place since the subnetwork last changed (a movement that speeds up and
slows down, or a cup carried in jerks, is one event, not one per threshold crossing). A CA is
satisfied (V^SA-O of eq. 15) only while the focus is on its own subnetwork; the wider focus region
is where events are seen. Its kind, from the event
and the members (for reading only): nest (a cup vanished into another), grasp (a hand came to
cups), contact (cups came to cups, or other objects together), release (objects parted), shape
(rotation of a hand alone), reach (motion of a hand alone, or of a hand and not its cups), carry (a
hand moving cups), lower (a hand moving cups while touching another cup, the recipient), move (cups
moving without a hand), rotate (rotation of anything else), change (any other feature).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Iterable

import numpy as np

from ..configbase import validate
from .assemblies import KINDS, STATE_NAMES, CellAssemblies
from .attention import NO_FOCUS, Attention, AttentionState
from .config import ModelConfig
from .errors import StreamError
from .recognition import (EV_CONTACT, EV_DISAPPEAR, EV_SEPARATION, EV_STACK, F_MOTION, F_ROTATION,
                          OUTSIDE, ObjectRecognition, Recognition)
from .structure import LearnedStructure, Trace
from .units import Clock
from .weights import SaliencyWeights, solve_weights

if TYPE_CHECKING:
    from ..vision.frame import FeatureFrame

def event_kind(cause: int, features: np.ndarray, is_hand: np.ndarray, is_cup: np.ndarray,
               visible: np.ndarray) -> str:
    """Name of the event that makes a CA (see the module docstring). Arrays are over the members:
    ``features`` (k, 5) which features had the event, kinds and visibility (k,)."""
    hands, cups = bool(is_hand.any()), bool(is_cup.any())
    if cause & EV_DISAPPEAR:
        return "nest"
    if cause & EV_CONTACT:
        return "grasp" if hands and cups and not cause & EV_STACK else "contact"
    if cause & EV_SEPARATION:
        return "release"
    if hands and not cups:
        if features[:, F_ROTATION].any():
            return "shape"
        return "reach" if features[:, F_MOTION].any() else "change"
    if features[:, F_MOTION].any():
        if features[is_cup, F_MOTION].any():
            if not hands:
                return "move"
            return "lower" if (is_cup & visible).sum() >= 2 else "carry"
        return "reach"
    return "rotate" if features[:, F_ROTATION].any() else "change"


class Observer:
    """Runs the model tick by tick over frames of one fixed object set."""

    def __init__(self, cfg: ModelConfig, object_ids: tuple[str, ...], kinds: tuple[str, ...],
                 weights: SaliencyWeights | None = None, record: bool = True):
        validate(cfg, prefix="model.")
        self.cfg = cfg
        self.object_ids, self.kinds = tuple(object_ids), tuple(kinds)
        n = len(object_ids)
        self.is_hand = np.array([k == "hand" for k in kinds])
        self.is_cup = np.array([k == "cup" for k in kinds])
        self.weights = weights or solve_weights(cfg.weights, cfg.attention.skin_contrast)
        self.attention = Attention(cfg.attention, self.weights, n)
        self.recognition = ObjectRecognition(cfg.recognition, self.kinds)
        self.assemblies = CellAssemblies(cfg.assemblies, n)
        self.clock = Clock(cfg.assemblies.tick)
        self.V_F_tick: np.ndarray | None = None  # V^F at the CA layer's last tick (eq. 13's dV^F)
        self.snap_position: list[np.ndarray] = []  # per CA: (n, 3) positions when it was made
        self.snap_inside: list[np.ndarray] = []  # per CA: (n,) container of each object (OUTSIDE: none)
        self.seen = np.zeros(n, bool)
        self.pending_t = np.full(n, -np.inf)  # [s] onset of each object's pending event
        self.pending_cause = np.zeros(n, np.int64)
        self.pending_features = np.zeros((n, 5), bool)
        self.t_prev = -np.inf
        self.record = record
        self.trace = Trace()
        self.word_trace: list = []  # per recorded tick, the word cue (zeros when none), once a cue was given

    def _check(self, frame: FeatureFrame) -> None:
        n = len(self.object_ids)
        if tuple(frame.object_ids) != self.object_ids:
            raise StreamError(f"frame at t={frame.t} s lists objects {frame.object_ids}, but the stream "
                              f"started with {self.object_ids}; the object set must stay fixed")
        if np.shape(frame.units) != (n, 6, 3) or np.shape(frame.positions) != (n, 3):
            raise StreamError(f"frame at t={frame.t} s: units {np.shape(frame.units)} / positions "
                              f"{np.shape(frame.positions)}, expected ({n}, 6, 3) / ({n}, 3)")
        if not frame.t > self.t_prev:
            raise StreamError(f"frame times must increase: t={frame.t} s after t={self.t_prev} s")

    def step(self, frame: FeatureFrame, top_down: np.ndarray | None = None,
             word: np.ndarray | None = None) -> AttentionState:
        """``word``: the linguistic cue V^T_word of eq. 4 (the words the child hears; None: none)."""
        self._check(frame)
        self.t_prev = frame.t
        att = self.attention.step(frame, top_down, word=word)
        rec = self.recognition.step(frame)
        ca = self.assemblies
        drive = rec.w_OR * rec.V_F  # (n, 5) d_k of eq. 15
        f = att.focus
        in_focus = self._focus_region(rec, f)  # where events are seen
        attended = rec.members(f) if f != NO_FOCUS else np.zeros_like(in_focus)  # V^SA-O of eq. 15
        # the CA layer runs on the model's clock (assemblies.tick), not per camera frame: its
        # satisfaction (eq. 15), the making of CAs and eqs. 13, 14 and precedence, once per frame
        # that ticks. At 60 Hz a CA made on a frame between ticks was satisfied (S = 1 at creation)
        # on no tick: it never became active and learnt no precedence link. The events are
        # registered on every frame (their onsets and windows are in seconds).
        ticks = self.clock.steps(frame.t)
        if ticks:
            ca.satisfaction(rec.net, rec.position, drive, attended)
            self._first_parsing(rec, frame.t, drive)
        self._register_events(rec, frame.t)
        if ticks and in_focus.any():
            self._consume(rec, in_focus, frame.t, drive)
        if ticks:  # eqs. 13, 14, precedence
            # eq. 13's |dV^F| is the variation over one tick (frames between ticks add up; a frame
            # of two ticks spreads its variation over both), V^F interpolated between ticks
            last = self.V_F_tick if self.V_F_tick is not None else rec.V_F
            dV = (rec.V_F - last) / ticks
            for k in range(ticks):
                ca.update(rec.V_F if k == ticks - 1 else last + (k + 1) * dV, dV)
            self.V_F_tick = rec.V_F
        if self.record:
            tr = self.trace
            tr.t.append(frame.t)
            tr.focus.append(f)
            tr.V_SA.append(att.V_SA)
            tr.V_SA_O.append(att.V_SA_O)
            tr.V_I.append(att.V_I)
            tr.V_T.append(att.V_T)
            tr.V_CA.append(ca.V[: ca.m].copy())
            if att.V_T_word is not None or self.word_trace:  # the word cue for Figure 3 (issue 16)
                if not self.word_trace:  # the ticks before the first word: no cue
                    self.word_trace = [np.zeros(len(self.object_ids))] * (len(tr.t) - 1)
                self.word_trace.append(att.V_T_word if att.V_T_word is not None else np.zeros(len(self.object_ids)))
        return att

    def _first_parsing(self, rec: Recognition, t: float, drive: np.ndarray) -> None:
        new = (rec.net != OUTSIDE) & ~self.seen & (rec.inside == OUTSIDE)
        for l in np.flatnonzero(new):
            mem = rec.members(l)
            if self.seen[mem].any():  # appeared next to something known: an event, not a parsing
                continue
            self.seen[mem] = True
            self.assemblies.add(mem, drive, rec.w_OR, self._centre(rec, mem), "visible", t, visible=True)
            self._snapshot(rec)
        self.seen |= rec.net != OUTSIDE

    def _centre(self, rec: Recognition, mem: np.ndarray) -> np.ndarray:
        p = rec.position[mem & np.all(np.isfinite(rec.position), axis=1)]
        return p.mean(axis=0) if len(p) else np.full(3, np.nan)

    def _register_events(self, rec: Recognition, t: float) -> None:
        """Integrate each object's events: an event opens at its onset and gathers the causes and
        features of the events that follow until it is consumed; it is due ``event_window`` after
        its onset."""
        cfg = self.cfg.recognition
        ev = (rec.events != 0) & (rec.net != OUTSIDE)
        stale = self.pending_t < t - cfg.event_memory
        self.pending_cause[stale] = 0
        self.pending_features[stale] = False
        self.pending_t[stale] = -np.inf
        opening = ev & (self.pending_t == -np.inf)
        self.pending_t[opening] = t
        # an open event gathers what follows until the focus consumes it: a change that arrives
        # after its window closed (a wrist turn as the hand sets off) is part of the same event,
        # whose CA copies the state when it is made
        self.pending_cause[ev] |= rec.events[ev]
        self.pending_features[ev] |= rec.feature_events[ev]

    def _focus_region(self, rec: Recognition, f: int) -> np.ndarray:
        """(n,) bool: the objects the focus covers: the focused object's subnetwork and every
        object within ``focus_radius`` of it."""
        n = len(self.object_ids)
        if f == NO_FOCUS or rec.net[f] == OUTSIDE:
            return np.zeros(n, bool)
        dist = np.linalg.norm(np.nan_to_num(rec.position - rec.position[f], nan=np.inf), axis=1)
        return rec.members(f) | ((dist < self.cfg.recognition.focus_radius) & (rec.net != OUTSIDE))

    def _consume(self, rec: Recognition, in_focus: np.ndarray, t: float, drive: np.ndarray) -> None:
        cfg = self.cfg.recognition
        structural = (self.pending_cause & (EV_CONTACT | EV_SEPARATION | EV_DISAPPEAR)) != 0
        due = self.pending_t <= t - np.where(structural, cfg.contact_window, cfg.event_window)
        live = due & (self.pending_t > -np.inf) & (rec.net != OUTSIDE) & in_focus
        for l in np.flatnonzero(live):
            mem = rec.members(l)
            if not (self.pending_t[mem] > -np.inf).any():
                continue  # consumed with another member of the same subnetwork this tick
            cause = int(np.bitwise_or.reduce(self.pending_cause[mem]))
            feats = self.pending_features[mem]
            self.pending_t[mem] = -np.inf
            self.pending_cause[mem] = 0
            self.pending_features[mem] = False
            centre = self._centre(rec, mem)
            d_mem = np.where(np.repeat(mem, 5), drive.reshape(-1), 0.0)
            structural = cause & (EV_CONTACT | EV_SEPARATION | EV_DISAPPEAR)
            if not structural and self.assemblies.knows(mem, centre, d_mem):
                continue  # a feature varied but the structure knows this state: not a new event
            kind = event_kind(cause, feats, self.is_hand[mem], self.is_cup[mem], rec.visible[mem])
            if not structural and self.assemblies.made_since_structure(mem, kind, centre):
                continue  # one CA per kind of feature event and place between changes of the subnetwork
            self.assemblies.add(mem, drive, rec.w_OR, centre, kind, t)
            self._snapshot(rec)

    def _snapshot(self, rec: Recognition) -> None:
        """What the new CA copied of its location (a copy of the information there, 5): each
        object's seen position and the cup it is nested in (its container)."""
        self.snap_position.append(np.asarray(rec.position, float).copy())
        self.snap_inside.append(np.asarray(rec.inside, int).copy())

    def structure(self) -> LearnedStructure:
        ca = self.assemblies
        m = ca.m
        return LearnedStructure(
            object_ids=self.object_ids,
            kinds=[KINDS[k] for k in ca.kind[:m]],
            visible=ca.visible_ca[:m].copy(),
            members=ca.members[:m].copy(),
            created_t=ca.created_t[:m].copy(),
            location=np.where(ca.loc[:m] > 1e8, np.nan, ca.loc[:m]),
            W_P=ca.W_P[:m, :m].copy(),
            V=ca.V[:m].copy(),
            weights=self.weights,
            member_position=np.array(self.snap_position[:m], float).reshape(m, len(self.object_ids), 3),
            container=np.array(self.snap_inside[:m], int).reshape(m, len(self.object_ids)),
            trace=self._trace(),
        )

    def _trace(self) -> dict:
        """The trace's arrays, with ``V_T_word`` (ticks, n) when a word cue was ever given."""
        if not self.record:
            return {}
        tr = self.trace.arrays()
        if self.word_trace:
            tr["V_T_word"] = np.array(self.word_trace)
        return tr

    def states(self) -> list[str]:
        return [STATE_NAMES[s] for s in self.assemblies.state[: self.assemblies.m]]


def observe(stream: Iterable[FeatureFrame], cfg: ModelConfig | None = None, record: bool = True,
            weights: SaliencyWeights | None = None) -> LearnedStructure:
    """Run the model over every frame of ``stream``; return what it learned."""
    cfg = cfg or ModelConfig()
    obs: Observer | None = None
    for frame in stream:
        if obs is None:
            obs = Observer(cfg, frame.object_ids, frame.kinds, weights=weights, record=record)
        obs.step(frame)
    if obs is None:
        raise StreamError("the FeatureFrame stream is empty: nothing to observe")
    return obs.structure()
