"""The saliency weights w^C, w^T and w^T_word solved from the constraints of section 5.2, with
four more for the linguistic cue (issue 16).

The argument of the saliency sigmoid (eq. 4) is linear in the weights,
``a = w_colour V^C_colour + w_motion V^C_motion + w_T V^T``, and the sigmoid is monotone, so
"the saliency of x is higher than that of y" is the linear inequality ``(phi_x - phi_y) . w > 0``
with ``phi = (V^C_colour, V^C_motion, V^T)`` the stimulus' unit activities. Each constraint is
written on a grid of stimulus cases: a cup or a hand, with colour distance to its context in
[colour_lo, colour_hi], static (motion distance in [0, static_hi]), slow ([slow_lo, slow_hi]) or
fast ([fast_lo, fast_hi]), in the gazed focus (V^T = 1, "global" saliency) or outside it (V^T = 0,
"bottom-up" saliency). Skin preference enters the colour contrast (eq. 3) as a term
kappa = ``skin_contrast`` added to the colour distance of skin objects: V^C_colour = F(d + kappa).

Readings of the constraints (winner > loser, every combination of the grid values):
  1. skin: static hand > static cup.
  2. moving: moving cup or hand (slow or fast) > static cup or hand.
  3. motion vs skin: fast cup > slow hand; hand > cup at the same speed (slow or fast).
  4. gaze vs moving objects: gazed static cup > moving cup (slow or fast) outside the focus.
  5. gaze vs skin: gazed static cup > static hand outside the focus.
  6. gaze vs moving hands: fast hand > gazed static cup; gazed moving cup > hand moving at the
     same speed. The "moving end-effector" of 6 moves fast (the acting hand): a slow hand beating
     the gazed cup would contradict 3 and 4 (slow hand > gazed static cup > fast cup > slow hand).

The linguistic cue V^T_word (eqs. 4-5, a second top-down unit: 1 for an object the heard words
refer to, "named"; docs/speech.md) is weighted by w_word, phi = (V^C_colour, V^C_motion, V^T,
V^T_word). Its constraints mirror gaze following's, words being "another source of information"
integrated with it (sections 2, 8); every case below is outside the gazed focus unless it says so:
  7. words vs moving objects: named static cup > unnamed moving cup (slow or fast).
  8. words vs skin: named static cup > unnamed static hand.
  9. words vs moving hands: fast (acting) hand > named static cup; named moving cup > unnamed
     hand moving at the same speed (the words do not take the child's eyes off the acting hand,
     as the gaze does not, constraint 6).
 10. words disambiguate the gaze: named gazed static cup > unnamed gazed static cup (two cups in
     the gaze cone, or the gaze on one cup and the words on another: the named one wins).
With no word heard V^T_word = 0 everywhere and w_word drops out of eq. 4; constraints 1-6 do not
involve it, so their margins and the weights they fix stay as they were (the optimum of the
smallest margin is set by 1-6, and 7-10 only bound w_word from below).

The weights maximise the smallest margin t: max t subject to A w >= t, 0 <= w <= w_max, a linear
programme solved with qpsolvers (a tiny quadratic term on w makes the optimum unique).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import warnings

import numpy as np

from ..configbase import validate
from .config import WeightsConfig
from .errors import InfeasibleWeightsError
from .units import F

CONSTRAINTS = (
    "1 skin color preference",
    "2 preference for moving stimuli",
    "3 motion versus skin color",
    "4 gaze following versus moving objects",
    "5 gaze following versus skin color",
    "6 gaze following versus moving end-effectors",
    "7 words versus moving objects",
    "8 words versus skin color",
    "9 words versus moving end-effectors",
    "10 words disambiguate gaze following",
)
N_WEIGHTS = 4  # w_colour, w_motion, w_T, w_word
_REG = 1e-6  # quadratic regularisation of w in the margin LP (makes the optimum unique)


@dataclass(frozen=True)
class SaliencyWeights:
    """w^C = (w_colour, w_motion), w^T and w^T_word of eq. 4, with the margin of each constraint."""

    w_colour: float
    w_motion: float
    w_T: float
    margins: dict[str, float] = field(default_factory=dict)
    w_word: float = 0.0  # weight of the linguistic cue V^T_word (0: the child ignores words)

    @property
    def vector(self) -> np.ndarray:
        return np.array([self.w_colour, self.w_motion, self.w_T, self.w_word])

    @property
    def margin(self) -> float:
        return min(self.margins.values()) if self.margins else float("nan")

    def report(self) -> str:
        lines = [f"w_colour = {self.w_colour:.4f}, w_motion = {self.w_motion:.4f}, w_T = {self.w_T:.4f}, "
                 f"w_word = {self.w_word:.4f}"]
        lines += [f"  constraint {name}: margin {m:+.4f}" for name, m in self.margins.items()]
        return "\n".join(lines)


def stimulus(kind: str, d_colour: float, d_motion: float, gazed: bool, skin_contrast: float,
             named: bool = False) -> np.ndarray:
    """phi = (V^C_colour, V^C_motion, V^T, V^T_word) of one stimulus case (eqs. 3 and 5)."""
    skin = skin_contrast if kind == "hand" else 0.0
    return np.array([float(F(d_colour + skin)), float(F(d_motion)), 1.0 if gazed else 0.0, 1.0 if named else 0.0])


def constraint_rows(cfg: WeightsConfig, skin_contrast: float) -> dict[str, np.ndarray]:
    """For each constraint, the rows phi_winner - phi_loser over the stimulus grid (shape (m, 4))."""
    k = cfg.grid_points
    D = np.linspace(cfg.colour_lo, cfg.colour_hi, k)
    S = np.linspace(0.0, cfg.static_hi, k)
    SL = np.linspace(cfg.slow_lo, cfg.slow_hi, k)
    FA = np.linspace(cfg.fast_lo, cfg.fast_hi, k)
    MOV = np.concatenate([SL, FA])

    def phi(kind, d, m, g, named=False):
        return stimulus(kind, d, m, g, skin_contrast, named)

    rows: dict[str, list[np.ndarray]] = {c: [] for c in CONSTRAINTS}
    for d1 in D:
        for d2 in D:
            for s1 in S:
                for s2 in S:
                    rows[CONSTRAINTS[0]].append(phi("hand", d1, s1, 0) - phi("cup", d2, s2, 0))
                    rows[CONSTRAINTS[4]].append(phi("cup", d1, s1, 1) - phi("hand", d2, s2, 0))
                    rows[CONSTRAINTS[7]].append(phi("cup", d1, s1, 0, True) - phi("hand", d2, s2, 0))
                    rows[CONSTRAINTS[9]].append(phi("cup", d1, s1, 1, True) - phi("cup", d2, s2, 1))
                for m in MOV:
                    for ka in ("cup", "hand"):
                        for kb in ("cup", "hand"):
                            rows[CONSTRAINTS[1]].append(phi(ka, d1, m, 0) - phi(kb, d2, s1, 0))
                    rows[CONSTRAINTS[3]].append(phi("cup", d1, s1, 1) - phi("cup", d2, m, 0))
                    rows[CONSTRAINTS[6]].append(phi("cup", d1, s1, 0, True) - phi("cup", d2, m, 0))
            for f in FA:
                for sl in SL:
                    rows[CONSTRAINTS[2]].append(phi("cup", d1, f, 0) - phi("hand", d2, sl, 0))
                for s in S:
                    rows[CONSTRAINTS[5]].append(phi("hand", d1, f, 0) - phi("cup", d2, s, 1))
                    rows[CONSTRAINTS[8]].append(phi("hand", d1, f, 0) - phi("cup", d2, s, 0, True))
            for m in MOV:
                rows[CONSTRAINTS[2]].append(phi("hand", d1, m, 0) - phi("cup", d2, m, 0))
                rows[CONSTRAINTS[5]].append(phi("cup", d1, m, 1) - phi("hand", d2, m, 0))
                rows[CONSTRAINTS[8]].append(phi("cup", d1, m, 0, True) - phi("hand", d2, m, 0))
    return {c: np.array(r) for c, r in rows.items()}


def constraint_margins(w: np.ndarray, rows: dict[str, np.ndarray]) -> dict[str, float]:
    """The smallest (phi_winner - phi_loser) . w of each constraint: > 0 where it holds."""
    return {c: float(np.min(r @ w)) for c, r in rows.items()}


def solve_weights(cfg: WeightsConfig | None = None, skin_contrast: float = 2.0) -> SaliencyWeights:
    """Weights with the largest smallest margin over the constraints (section 5.2 and 7-10).

    Raises :class:`InfeasibleWeightsError` naming the constraints that cannot hold together.
    """
    import qpsolvers

    cfg = cfg or WeightsConfig()
    validate(cfg, prefix="model.weights.")
    rows = constraint_rows(cfg, skin_contrast)
    A = np.concatenate(list(rows.values()))
    m = A.shape[0]
    # x = (w_colour, w_motion, w_T, w_word, t); minimise -t + REG |w|^2 subject to t - A w <= 0.
    P = np.diag([_REG] * (N_WEIGHTS + 1))
    q = np.array([0.0] * N_WEIGHTS + [-1.0])
    G = np.hstack([-A, np.ones((m, 1))])
    h = np.zeros(m)
    t_bound = 10.0 * cfg.w_max
    lb = np.array([0.0] * N_WEIGHTS + [-t_bound])
    ub = np.array([cfg.w_max] * N_WEIGHTS + [t_bound])
    solver = cfg.solver if cfg.solver in qpsolvers.available_solvers else "osqp"
    opts = {"polish": True} if solver == "osqp" else {}
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # qpsolvers' dense-to-sparse conversion notice
            x = qpsolvers.solve_qp(P, q, G, h, lb=lb, ub=ub, solver=solver, **opts)
    except Exception as exc:  # the backend's own error types differ; report them as ours
        raise InfeasibleWeightsError(f"the margin LP of section 5.2 failed in {solver}: {exc}") from None
    if x is None:
        raise InfeasibleWeightsError(f"the margin LP of section 5.2 found no solution ({solver})")
    w = np.clip(x[:N_WEIGHTS], 0.0, cfg.w_max)
    margins = constraint_margins(w, rows)
    bad = [c for c, v in margins.items() if not v > 0.0]
    if bad:
        detail = "; ".join(f"constraint {c}: margin {margins[c]:+.4g}" for c in bad)
        raise InfeasibleWeightsError(
            "the attentional constraints (section 5.2 and the word cue's) cannot all hold on this stimulus grid "
            f"({detail}); widen the gaps between the static, slow and fast motion ranges "
            "(model.weights.*), narrow the colour range, or raise model.attention.skin_contrast"
        )
    return SaliencyWeights(float(w[0]), float(w[1]), float(w[2]), margins, float(w[3]))
