"""What the word learner reads of the child each tick: its focus (eq. 6), its OR units (eq. 11)
and the external units of its feature units (eq. 10), for one child or a cohort of children.

- :class:`ChildPerception`: one child, the model's own ``Attention`` (eqs. 3-9) and
  ``ObjectRecognition`` (eqs. 10-12) stepped on each FeatureFrame;
- :class:`CohortPerception`: S children at once (the subjects of an experiment, each seeing its
  own displays at the same ticks), the same equations on (S, n) arrays so that a 50-subject run
  costs about what one does. Contrast (eq. 3) is the model's ``contrast_units`` of each display's
  frame; saliency with inhibition of return (eqs. 4, 6-9) and the OR units (eqs. 10-12) are the
  model's equations written over the cohort axis: ``tests/test_words_perception.py`` checks that
  they give the model's focus, V^SA, V^I and V^OR tick by tick.

The cohort takes one model tick per call (the experiment's ticks are the model's, 1/30 s).
Both return, per tick, ``(V_SA_O, V_OR, V_E)``: (S, n) winner-take-all output, (S, n) OR units,
(S, n, 3, 3) external units of the word-relevant features (colour, size, shape, eq. 1).
"""

from __future__ import annotations

import numpy as np

from ..model.attention import Attention, contrast_units
from ..model.config import ModelConfig
from ..model.recognition import ObjectRecognition, feature_units
from ..model.units import COLOUR, SHAPE, SIZE, F, F_mem
from ..model.weights import SaliencyWeights, solve_weights
from ..vision.frame import FeatureFrame

WORD_FEATURES = ("colour", "size", "shape")  # what words name (the colour, size, shape)
_ROWS = (COLOUR, SIZE, SHAPE)


def saliency_weights(model_cfg: ModelConfig) -> SaliencyWeights:
    """w^C, w^T of the child (section 5.2), solved once per configuration."""
    key = (repr(model_cfg.weights), model_cfg.attention.skin_contrast)
    if key not in _WEIGHTS:
        _WEIGHTS[key] = solve_weights(model_cfg.weights, model_cfg.attention.skin_contrast)
    return _WEIGHTS[key]


_WEIGHTS: dict = {}


def word_units_of(units: np.ndarray) -> np.ndarray:
    """(..., n, 3, 3) the colour, size and shape external units of (..., n, 6, 3) units."""
    return units[..., _ROWS, :]


class ChildPerception:
    """One child: the model's attention and object recognition over its FeatureFrames."""

    def __init__(self, model_cfg: ModelConfig, object_kinds: tuple[str, ...]):
        self.attention = Attention(model_cfg.attention, saliency_weights(model_cfg), len(object_kinds))
        self.recognition = ObjectRecognition(model_cfg.recognition, object_kinds)
        self.last_attention = None

    def step(self, frame: FeatureFrame, top_down: np.ndarray | None = None):
        att = self.attention.step(frame, top_down=top_down)
        rec = self.recognition.step(frame)
        self.last_attention = att
        return att.V_SA_O[None], rec.V_OR[None], word_units_of(frame.units)[None]


class CohortPerception:
    """S children, each with n object units; eqs. 3-12 over (S, n) arrays."""

    def __init__(self, model_cfg: ModelConfig, S: int, n: int):
        self.cfg = model_cfg
        self.w = saliency_weights(model_cfg)
        self.w_T = getattr(model_cfg.attention, "joint_attention", 1.0) * self.w.w_T  # eq. 4's gaze weight
        a = model_cfg.attention
        self.tau, self.hold = a.tau_inhibition, a.hold_time
        self.eta_OR, self.vanish = model_cfg.recognition.eta_OR, model_cfg.recognition.vanish_time
        self.S, self.n = S, n
        self.V_I = np.zeros((S, n))
        self.dwell = np.zeros((S, n))  # [s]
        self.t_prev = np.nan
        self.V_F = np.full((S, n, 5), F(0.0))
        self.V_F_seen = self.V_F.copy()
        self.w_OR = self.V_F.copy()
        self.present = np.zeros((S, n), bool)
        self.last_seen = np.full((S, n), -np.inf)
        self.started = False
        self._rows = np.arange(S)
        self.set_displays([None] * S)

    def set_displays(self, frames: list[FeatureFrame | None]) -> None:
        """The static display each child sees from now on (None: nothing in view)."""
        S, n = self.S, self.n
        self.visible = np.zeros((S, n), bool)
        self.V_C = np.zeros((S, n, 2))
        self.units = np.zeros((S, n, 6, 3))
        for s, fr in enumerate(frames):
            if fr is not None:
                self.visible[s] = fr.visible
                self.V_C[s] = contrast_units(fr, self.cfg.attention.skin_contrast)  # eq. 3
                self.units[s] = fr.units
        self.bottom_up = self.V_C @ np.array([self.w.w_colour, self.w.w_motion])  # eq. 4 without V^T
        self.V_F_now = feature_units(self.units.reshape(S * n, 6, 3)).reshape(S, n, 5)  # eq. 10
        self.V_E = word_units_of(self.units)

    def step(self, t: float, top_down: np.ndarray | None = None):
        """One tick at time ``t`` [s]; ``top_down`` (S, n) adds V^T cues (eq. 5)."""
        arg = self.bottom_up if top_down is None else self.bottom_up + self.w_T * top_down
        V_SA = np.where(self.visible, F(arg - self.V_I), 0.0)  # eq. 9
        dt = t - self.t_prev if np.isfinite(self.t_prev) else 0.0  # [s]
        self.t_prev = t
        tau = self.tau
        self.dwell *= tau
        any_vis = self.visible.any(axis=1)
        winner = np.argmax(V_SA, axis=1)  # eq. 6
        V_SA_O = np.zeros((self.S, self.n))
        r = self._rows[any_vis]
        wv = winner[any_vis]
        V_SA_O[r, wv] = 1.0
        d = self.dwell[r, wv] / tau + dt if tau > 0 else np.full(len(r), dt)
        fire = d >= self.hold * V_SA[r, wv]  # t = t0, eq. 8
        impulse = np.zeros((self.S, self.n))
        impulse[r[fire], wv[fire]] = V_SA[r[fire], wv[fire]]
        self.dwell[r, wv] = np.where(fire, 0.0, d)
        self.V_I = F_mem(impulse + tau * self.V_I)  # eq. 7
        self.V_SA, self.focus = V_SA, np.where(any_vis, winner, -1)
        # OR units (eqs. 10-12); an object unseen for less than vanish_time keeps its features
        seen = self.visible
        self.last_seen[seen] = t
        self.V_F_seen[seen] = self.V_F_now[seen]
        held = ~seen & self.present & (t - self.last_seen < self.vanish)
        V_F = np.where(held[..., None], self.V_F_seen, self.V_F_now)
        self.present = seen | held
        if not self.started:
            self.w_OR = V_F.copy()
            self.started = True
        self.w_OR += self.eta_OR * (V_F - self.w_OR)  # eq. 12
        V_OR = F(np.sum(self.w_OR * V_F, axis=2))  # eq. 11
        return V_SA_O, V_OR, self.V_E
