"""Issue 14: one configuration is one child at any camera frame rate. The OR layer's learning
(eq. 12) and event check (5.3.1), and the CA layer's satisfaction, making of CAs and eq. 13, run on
the model's own clock (``model.units.Clock``), so the same stimulus seen at 15, 30 or 60 frames/s
gives the same OR weights, the same events and CAs that all take part in learning. Each test fails
on the per-frame code of before (eta_OR per frame; events checked on every frame; a CA made on a
60 Hz frame between ticks never active)."""

import types

import numpy as np
import pytest

from seriate.model import ModelConfig, observe
from seriate.model.config import RecognitionConfig
from seriate.model.recognition import OR_FEATURES, ObjectRecognition
from seriate.model.scripted import ScriptedDemonstration, scene_frame

RATES = (15.0, 30.0, 60.0)


def _hand_velocity(t: float) -> tuple:
    """[m/s] the hand at rest, then speeding up to 0.3 m/s over 1.2-1.5 s; a 10 ms flicker of its
    measured speed at 1.01-1.02 s (only a 60 Hz camera's frame at 61/60 s sees it)."""
    if 1.01 <= t <= 1.02:
        return (0.0, 0.0, 0.45)
    return (0.3 * float(np.clip((t - 1.2) / 0.3, 0.0, 1.0)), 0.0, 0.0)


def _frames(fps: float, seconds: float = 2.0):
    for k in range(int(round(seconds * fps)) + 1):
        t = k / fps
        yield scene_frame(t, [dict(id="cup0", kind="cup", position=(0.3, 0.3, 0.78)),
                              dict(id="hand", kind="hand", position=(0.0, 0.3, 0.9), velocity=_hand_velocity(t))],
                          frame_type=types.SimpleNamespace)


def _run(fps: float):
    rec = ObjectRecognition(RecognitionConfig(), ("cup", "hand"))
    w, events = {}, []
    for frame in _frames(fps):
        r = rec.step(frame)
        w[round(frame.t * 60)] = r.w_OR.copy()  # keyed by 60ths of a second
        for obj, feat in zip(*np.nonzero(r.feature_events)):
            events.append((int(obj), OR_FEATURES[feat], frame.t))
    return w, events


def test_or_weights_learn_per_second_not_per_frame():
    """Eq. 12 after the hand sets off: w^OR of its motion feature at the times every rate sees."""
    runs = {fps: _run(fps)[0] for fps in RATES}
    m = OR_FEATURES.index("motion")
    for key in (76, 80, 84, 92, 100):  # 1.27-1.67 s, while w^OR relaxes towards the new V^F
        w = {fps: runs[fps][key][1, m] for fps in RATES}
        assert w[15.0] == pytest.approx(w[30.0], abs=2e-3), (key, w)  # a frame of two ticks interpolates
        assert w[60.0] == pytest.approx(w[30.0], abs=1e-9), (key, w)
    w0, w1 = runs[30.0][72][1, m], runs[30.0][100][1, m]
    assert w1 - w0 > 0.05  # it did learn: the comparison is not of constants


def test_feature_events_are_the_same_at_15_30_60_hz():
    """The same events, each within one 15 Hz frame; the flicker only a 60 Hz frame sees is no event
    (events are checked once per model tick, as a 30 Hz camera would have seen them)."""
    ev = {fps: _run(fps)[1] for fps in RATES}
    moving = {fps: [(o, f) for o, f, t in e if t > 0.0] for fps, e in ev.items()}
    assert moving[30.0], ev[30.0]  # the hand's setting off is an event
    assert moving[15.0] == moving[30.0] == moving[60.0], moving
    for fps in (15.0, 60.0):
        for (_, _, ta), (_, _, tb) in zip([e for e in ev[fps] if e[2] > 0], [e for e in ev[30.0] if e[2] > 0]):
            assert abs(ta - tb) <= 1 / 15 + 1e-9


@pytest.mark.parametrize("seed", [0, 1, 3])
def test_every_ca_takes_part_at_any_frame_rate(seed):
    """On the scripted demonstration (no noise) at 15, 30 and 60 Hz every hidden CA becomes active
    (eq. 14) and so learns and gives precedence links; at 60 Hz a CA made on a frame between the
    CA layer's ticks used to stay silent (2-4 CAs a demonstration)."""
    cfg = ModelConfig()
    for fps in RATES:
        st = observe(ScriptedDemonstration(3, seed=seed, fps=fps, noise=0.0), cfg)
        peak = st.trace["V_CA"].max(axis=0)
        silent = [st.describe(i) for i in range(len(st)) if not st.visible[i] and peak[i] <= cfg.assemblies.theta_active]
        assert not silent, (fps, silent)
