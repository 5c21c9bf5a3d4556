"""The attentional module (section 5.1): contrast, saliency, winner-take-all, inhibition of return.

Per tick, for the n known objects (invisible ones take no part in the competition):

- contrast units (eq. 3): V^C_colour = F(|colour - colour_context| + kappa * skin), the skin term
  kappa (``skin_contrast``) being how skin preference enters at colour contrast (5.1.3);
  V^C_motion = F(|motion - motion_context|);
- top-down unit (eq. 5): V^T = 1 for the object the caretaker's gaze ray points at: the visible
  object whose direction from the ray's origin makes the smallest angle with the ray, if that
  angle is within ``gaze_cone``;
- linguistic top-down unit (issue 16, a second cue of eq. 5): V^T_word in [0, 1], 1 for an object
  the heard words refer to (:func:`word_cue` of the word learner's response), given by the caller;
- saliency (eqs. 4, 9): V^SA = F(w_T V^T + w_word V^T_word + w^C . V^C - V^I), eq. 4 being eq. 9
  with V^I = 0; with no word heard the w_word term is absent (the arithmetic is the same as without it);
- output (eq. 6): V^SA-O = 1 for the most salient visible object;
- inhibitory units (eqs. 7, 8): V^I(t) = F_mem(V^SA H(t - t0) + tau V^I(t - 1)).

t0 = f(V^SA): each unit accumulates the time it holds the focus (its dwell, which leaks by
tau_ii per tick while it is out of the focus); its inhibitory unit is triggered (t = t0) when the
dwell reaches hold_time * V^SA [s], and the dwell restarts. So the larger the saliency, the longer
the unit stays in the focus, but the higher its inhibition (V^SA is the impulse of eq. 7); a unit
that keeps the focus after firing fires again, and inhibition accumulates until the focus moves.
Accumulating the dwell (rather than timing from the last win) lets two units of nearly equal
saliency that trade the focus on noise both reach their t0.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from ..configbase import validate
from .config import AttentionConfig
from .units import COLOUR, MOTION, Clock, F, F_mem
from .weights import SaliencyWeights

if TYPE_CHECKING:
    from ..vision.frame import FeatureFrame

NO_FOCUS = -1


def contrast_units(frame: FeatureFrame, skin_contrast: float) -> np.ndarray:
    """(n, 2) V^C of eq. 3: columns colour contrast (with the skin term) and motion contrast."""
    d_colour = np.linalg.norm(frame.units[:, COLOUR] - frame.colour_context, axis=1)
    d_motion = np.linalg.norm(frame.units[:, MOTION] - frame.motion_context, axis=1)
    skin = np.asarray(frame.skin, dtype=float) * skin_contrast
    return np.stack([F(d_colour + skin), F(d_motion)], axis=1)


def gaze_target(frame: FeatureFrame, cone_deg: float) -> int:
    """Index of the object the caretaker's gaze ray points at (eq. 5), or NO_FOCUS."""
    o, d = np.asarray(frame.gaze_origin, float), np.asarray(frame.gaze_direction, float)
    if not (np.all(np.isfinite(o)) and np.all(np.isfinite(d))) or not np.any(d):
        return NO_FOCUS
    vis = np.asarray(frame.visible, bool) & np.all(np.isfinite(frame.positions), axis=1)
    if not vis.any():
        return NO_FOCUS
    rel = frame.positions[vis] - o
    norm = np.linalg.norm(rel, axis=1) * np.linalg.norm(d)
    cos = np.divide(rel @ d, norm, out=np.full(len(rel), -1.0), where=norm > 0)
    best = int(np.argmax(cos))
    if cos[best] < np.cos(np.radians(cone_deg)):
        return NO_FOCUS
    return int(np.flatnonzero(vis)[best])


def word_cue(response: np.ndarray, scale: float) -> np.ndarray:
    """V^T_word (n,) from the heard words' response R (n,) on the objects (the word learner's
    ``response``): the contrast of each object's response with the least responding object,
    (R_l - min R) / max(max R - min R, scale). The object the words refer to most gets 1 when
    the words set it apart by at least ``scale`` (and less while they are weak or fading), an
    object they do not refer to 0. NaN responses (objects not in view) count as none."""
    R = np.nan_to_num(np.asarray(response, float), nan=-np.inf)
    if not np.isfinite(R).any():
        return np.zeros(len(R))
    lo = np.min(R[np.isfinite(R)])
    spread = max(float(np.max(R)) - lo, float(scale), 1e-12)
    return np.where(np.isfinite(R), (R - lo) / spread, 0.0)


@dataclass(frozen=True)
class AttentionState:
    """The attentional units after one tick (all (n,) but ``focus``)."""

    t: float
    V_C: np.ndarray  # (n, 2) contrast units, eq. 3
    V_T: np.ndarray  # top-down unit, eq. 5
    V_SA: np.ndarray  # saliency after inhibition, eq. 9 (0 for invisible objects)
    V_SA_O: np.ndarray  # winner-take-all output, eq. 6
    V_I: np.ndarray  # inhibitory units, eq. 7
    focus: int  # index of the focused object, or NO_FOCUS
    V_T_word: np.ndarray | None = None  # linguistic top-down unit (None: no word heard)


class Attention:
    """Saliency map with inhibition of return over a fixed set of n objects."""

    def __init__(self, cfg: AttentionConfig, weights: SaliencyWeights, n_objects: int):
        validate(cfg, prefix="model.attention.")
        self.cfg = cfg
        self.w = weights
        self.V_I = np.zeros(n_objects)
        self.focus = NO_FOCUS
        self.dwell = np.zeros(n_objects)  # [s] time each unit has held the focus (for t0, eq. 8)
        self._t_prev = np.nan  # [s]
        self.clock = Clock(cfg.tick)

    def argument(self, V_C: np.ndarray, V_T: np.ndarray, V_T_word: np.ndarray | None = None) -> np.ndarray:
        """The weighted sum of eq. 4 (before the sigmoid and without inhibition)."""
        # joint attention scales the weight of gaze following (a developmental parameter)
        a = self.cfg.joint_attention * self.w.w_T * V_T + V_C @ np.array([self.w.w_colour, self.w.w_motion])
        if V_T_word is not None:  # the linguistic cue (issue 16); absent, eq. 4 is as before
            a = a + self.w.w_word * V_T_word
        return a

    def step(self, frame: FeatureFrame, top_down: np.ndarray | None = None,
             word: np.ndarray | None = None) -> AttentionState:
        """Advance one tick. ``top_down`` (n,) adds further V^T cues (the call-back of 5.4.1);
        ``word`` (n,) is the linguistic cue V^T_word (:func:`word_cue`; None: no word heard)."""
        V_C = contrast_units(frame, self.cfg.skin_contrast)
        V_T = np.zeros(len(frame.object_ids))
        g = gaze_target(frame, self.cfg.gaze_cone) if self.cfg.caretaker_gaze else NO_FOCUS
        if g != NO_FOCUS:
            V_T[g] = 1.0
        if top_down is not None:
            V_T = np.maximum(V_T, top_down)
        visible = np.asarray(frame.visible, bool)
        V_T_word = None if word is None else np.clip(np.asarray(word, float), 0.0, 1.0)
        V_SA = np.where(visible, F(self.argument(V_C, V_T, V_T_word) - self.V_I), 0.0)  # eq. 9
        V_SA_O = np.zeros(len(frame.object_ids))
        dt = frame.t - self._t_prev if np.isfinite(self._t_prev) else 0.0  # [s]
        self._t_prev = frame.t
        n = self.clock.steps(frame.t)  # model ticks this frame covers (decays per tick, eq. 7)
        tau = self.cfg.tau_inhibition
        self.dwell *= tau ** n
        impulse = np.zeros(len(frame.object_ids))
        self.focus = NO_FOCUS
        if visible.any():
            winner = int(np.argmax(V_SA))  # eq. 6
            V_SA_O[winner] = 1.0
            self.focus = winner
            self.dwell[winner] = self.dwell[winner] / tau ** n + dt if tau > 0 else dt  # the winner's dwell does not decay
            if self.dwell[winner] >= self.cfg.hold_time * V_SA[winner]:  # t = t0: H(t - t0) = 1, eq. 8
                impulse[winner] = V_SA[winner]
                self.dwell[winner] = 0.0
        if impulse.any():  # H(t - t0) = 1 at t0: the frame's first tick
            n = max(n, 1)
        for k in range(n):
            self.V_I = F_mem((impulse if k == 0 else 0.0) + tau * self.V_I)  # eq. 7
        return AttentionState(frame.t, V_C, V_T, V_SA, V_SA_O, self.V_I.copy(), self.focus, V_T_word)

