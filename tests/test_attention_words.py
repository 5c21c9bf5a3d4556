"""The linguistic top-down cue V^T_word in eqs. 4-5 (issue 16) and its constraints 7-10."""

import types

import numpy as np
import pytest

from seriate.model.attention import Attention, word_cue
from seriate.model.config import AttentionConfig, ModelConfig
from seriate.model.scripted import scene_frame
from seriate.model.units import F
from seriate.model.weights import CONSTRAINTS, solve_weights, stimulus
from seriate.model.config import WeightsConfig

CUPS = [dict(id=f"cup{k}", kind="cup", position=(x, 0.3, 0.78)) for k, x in enumerate((-0.15, 0.0, 0.15))]
HANDS = [dict(id="caretaker.left_hand", kind="hand", position=(-0.3, 0.55, 0.9)),
         dict(id="caretaker.right_hand", kind="hand", position=(0.3, 0.55, 0.9))]
KAPPA = 2.0


@pytest.fixture(scope="module")
def weights():
    cfg = ModelConfig()
    return solve_weights(cfg.weights, cfg.attention.skin_contrast)


def test_word_constraints_hold_and_the_gaze_weights_are_those_of_section_5_2(weights):
    assert len(CONSTRAINTS) == 10 and all(weights.margins[c] > 1e-3 for c in CONSTRAINTS)
    assert weights.w_word > 0
    # the weights of constraints 1-6 are the six-constraint solution (docs/model.md), to solver precision
    assert (weights.w_colour, weights.w_motion, weights.w_T) == pytest.approx((0.44174, 4.0, 0.57128), abs=1e-5)
    assert "w_word" in weights.report()


def test_word_constraints_on_saliency_values(weights):
    c = WeightsConfig()
    sal = lambda *a, **k: float(F(stimulus(*a, KAPPA, **k) @ weights.vector))  # noqa: E731
    for d1 in (c.colour_lo, c.colour_hi):
        for d2 in (c.colour_lo, c.colour_hi):
            for m in (c.slow_lo, c.fast_hi):
                assert sal("cup", d1, 0.0, 0, named=True) > sal("cup", d2, m, 0)  # 7
                assert sal("cup", d1, m, 0, named=True) > sal("hand", d2, m, 0)  # 9
            assert sal("cup", d1, c.static_hi, 0, named=True) > sal("hand", d2, 0.0, 0)  # 8
            assert sal("hand", d1, c.fast_lo, 0) > sal("cup", d2, 0.0, 0, named=True)  # 9: the acting hand
            assert sal("cup", d1, 0.0, 1, named=True) > sal("cup", d2, 0.0, 1)  # 10


def test_word_cue_is_the_contrast_of_the_response():
    assert word_cue(np.array([0.3, 0.1, 0.2]), 0.02) == pytest.approx([1.0, 0.0, 0.5])
    assert word_cue(np.array([0.11, 0.10, 0.10]), 0.02) == pytest.approx([0.5, 0.0, 0.0])  # weak words: graded
    assert word_cue(np.array([0.3, np.nan, 0.1]), 0.02) == pytest.approx([1.0, 0.0, 0.0])  # not in view
    assert not word_cue(np.zeros(3), 0.02).any()


def run(weights, word, ticks=240, seed=3):
    rng = np.random.default_rng(seed)
    att = Attention(AttentionConfig(), weights, 5)
    out = []
    for k in range(ticks):
        out.append(att.step(scene_frame(k / 30, CUPS + HANDS, rng=rng, noise=0.003), word=word))
    return out


def test_no_word_is_eq_4_as_before(weights):
    """word=None and a zero cue give the same focus and units, bit for bit."""
    a, b = run(weights, None), run(weights, np.zeros(5))
    assert all(s.V_T_word is None for s in a)
    assert [s.focus for s in a] == [s.focus for s in b]
    assert all(np.array_equal(x.V_SA, y.V_SA) and np.array_equal(x.V_I, y.V_I) for x, y in zip(a, b))


def test_a_named_static_cup_beats_the_static_hands(weights):
    """Without words the hands hold the focus (skin, Figure 3a); naming cup2 takes the focus to it
    first and keeps it there longest, inhibition of return letting the hands in between."""
    silent = np.array([s.focus for s in run(weights, None)])
    assert np.mean(np.isin(silent, (3, 4))) > 0.9
    named = np.array([s.focus for s in run(weights, np.array([0.0, 0.0, 1.0, 0.0, 0.0]))])
    share = np.bincount(named, minlength=5) / len(named)
    assert named[0] == 2 and share[2] == share.max() and share[2] > 0.4
    assert share[3] + share[4] > 0.05  # the hands come back while cup2 is inhibited
