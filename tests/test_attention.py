"""Attention (section 5.1): contrast, gaze cue, winner-take-all, inhibition of return (Figure 3)."""

import types

import numpy as np
import pytest

from seriate.errors import ConfigError
from seriate.model.attention import NO_FOCUS, Attention, contrast_units, gaze_target
from seriate.model.config import AttentionConfig, ModelConfig
from seriate.model.scripted import scene_frame
from seriate.model.units import F
from seriate.model.weights import solve_weights

CUPS = [dict(id=f"cup{k}", kind="cup", position=(x, 0.3, 0.78)) for k, x in enumerate((-0.15, 0.0, 0.15))]
HANDS = [dict(id="caretaker.left_hand", kind="hand", position=(-0.3, 0.55, 0.9)),
         dict(id="caretaker.right_hand", kind="hand", position=(0.3, 0.55, 0.9))]
LEFT, RIGHT = 3, 4


@pytest.fixture(scope="module")
def weights():
    cfg = ModelConfig()
    return solve_weights(cfg.weights, cfg.attention.skin_contrast)


def episodes(focus):
    """[(start tick, object, length)] of the focus sequence."""
    out, start = [], 0
    for k in range(1, len(focus) + 1):
        if k == len(focus) or focus[k] != focus[start]:
            out.append((start, int(focus[start]), k - start))
            start = k
    return out


def test_contrast_units_eq3_with_skin_term():
    f = scene_frame(0.0, CUPS[:1] + HANDS[:1], frame_type=types.SimpleNamespace)
    V_C = contrast_units(f, skin_contrast=2.0)
    d_cup = np.linalg.norm(f.units[0, 0] - f.colour_context[0])
    d_hand = np.linalg.norm(f.units[1, 0] - f.colour_context[1])
    assert V_C[0, 0] == pytest.approx(F(d_cup))
    assert V_C[1, 0] == pytest.approx(F(d_hand + 2.0))  # skin preference at colour contrast
    assert V_C[:, 1] == pytest.approx([0.5, 0.5])  # static: no motion contrast, F(0)


def test_gaze_target_smallest_angle_within_cone():
    objs = CUPS + HANDS
    f = scene_frame(0.0, objs, gaze_at=1, frame_type=types.SimpleNamespace)
    assert gaze_target(f, cone_deg=12.0) == 1
    away = types.SimpleNamespace(**{**vars(f), "gaze_direction": np.array([0.0, 1.0, 0.0])})
    assert gaze_target(away, cone_deg=12.0) == NO_FOCUS  # looking away from the table
    unseen = types.SimpleNamespace(**{**vars(f), "gaze_direction": np.full(3, np.nan)})
    assert gaze_target(unseen, cone_deg=12.0) == NO_FOCUS
    hidden = scene_frame(0.0, [dict(o) for o in objs], gaze_at=1, frame_type=types.SimpleNamespace)
    hidden.visible[1] = False
    hidden.positions[1] = np.nan
    assert gaze_target(hidden, cone_deg=12.0) != 1


def test_figure_3a_two_static_hands_alternate_through_inhibition(weights):
    """Static scene: the hands win over the cups (skin) and take turns in the focus; each turn
    ends when the holder's inhibitory unit fires (eqs. 7-9)."""
    rng = np.random.default_rng(3)
    att = Attention(AttentionConfig(), weights, 5)
    focus, V_I = [], []
    for k in range(360):
        s = att.step(scene_frame(k / 30, CUPS + HANDS, rng=rng, noise=0.003))
        focus.append(s.focus)
        V_I.append(s.V_I)
    focus, V_I = np.array(focus), np.array(V_I)
    late = episodes(focus[120:])
    owners = [o for _, o, _ in late]
    assert set(owners) <= {LEFT, RIGHT, 0, 1, 2}
    hand_turns = [o for o in owners if o in (LEFT, RIGHT)]
    assert len(hand_turns) >= 8
    assert all(a != b for a, b in zip(hand_turns, hand_turns[1:]))  # strict alternation
    assert np.mean(np.isin(focus[120:], (LEFT, RIGHT))) > 0.9
    for start, owner, length in late[:-1]:
        k = 120 + start + length  # first tick of the next owner
        if owner in (LEFT, RIGHT):
            assert length >= 8  # holds for t0 = hold_time * V^SA, not a flicker
            assert V_I[k - 1, owner] > 0.5  # its inhibitory unit fired: inhibition of return
            assert V_I[k - 1, owner] > V_I[k - 2 - length // 2, owner]


def test_figure_3b_gazed_acting_cup_holds_the_focus_longest(weights):
    """Resting hand, acting hand and the acting cup it carries, with the caretaker's gaze on the
    cup: the cup wins, keeps the focus longest, and inhibition lets the acting hand in."""
    rng = np.random.default_rng(4)
    att = Attention(AttentionConfig(), weights, 5)
    focus = []
    for k in range(300):
        t = k / 30
        v = (0.2 * np.cos(1.5 * t), 0.1, 0.0)  # [m/s]
        p = (0.2 * np.sin(1.5 * t) / 1.5, 0.3, 0.85)
        objs = [CUPS[0], dict(id="cup1", kind="cup", position=p, velocity=v), CUPS[2], HANDS[0],
                dict(id="caretaker.right_hand", kind="hand", position=(p[0], 0.35, 0.88), velocity=v)]
        focus.append(att.step(scene_frame(t, objs, gaze_at=1, rng=rng, noise=0.003)).focus)
    focus = np.array(focus)
    share = np.bincount(focus, minlength=5) / len(focus)
    assert share[1] > 0.6 and share[1] == share.max()
    assert share[RIGHT] > 0.05  # the acting hand gets the focus when the cup is inhibited
    eps = episodes(focus)
    longest = {o: max(n for _, p, n in eps if p == o) for o in set(focus.tolist())}
    assert longest[1] > max(v for o, v in longest.items() if o != 1)
    assert focus[0] == 1  # the gazed acting cup wins first


def test_invisible_objects_never_win(weights):
    objs = [dict(o) for o in CUPS + HANDS]
    objs[RIGHT]["visible"] = False
    objs[LEFT]["visible"] = False
    att = Attention(AttentionConfig(), weights, 5)
    for k in range(60):
        s = att.step(scene_frame(k / 30, objs))
        assert s.focus in (0, 1, 2)
        assert s.V_SA[LEFT] == 0.0 and s.V_SA_O[RIGHT] == 0.0


@pytest.mark.parametrize("field,value", [("tau_inhibition", 1.0), ("tau_inhibition", -0.1), ("hold_time", 0.0),
                                          ("gaze_cone", 0.0)])
def test_attention_refuses_bad_parameters(weights, field, value):
    with pytest.raises(ConfigError, match=field):
        Attention(AttentionConfig(**{field: value}), weights, 3)
