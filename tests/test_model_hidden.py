"""Object recognition: a cup hidden for longer than vanish_time in the hand that holds it moves
with that hand; a cup hidden under a hand that does not hold it stays where it was seen.

(Live seeds 207 and 212, cameras: the caretaker's hand hid the cup it carried for most of the
carry; left where it was last seen, the cup parted from the hand, and when it was seen again in
the hand a second grasp was read after the carry.)"""

import pytest

from seriate.model.config import RecognitionConfig
from seriate.model.recognition import EV_CONTACT, EV_SEPARATION, ObjectRecognition
from seriate.model.scripted import scene_frame

DT = 1 / 30  # [s]


def _frame(t, cup, hand, cup_seen=True):
    return scene_frame(t, [dict(id="cup0", kind="cup", position=cup, visible=cup_seen),
                           dict(id="hand", kind="hand", position=hand)])


def test_a_cup_hidden_in_the_hand_that_holds_it_is_carried_with_it():
    cfg = RecognitionConfig()
    rec = ObjectRecognition(cfg, ("cup", "hand"))
    t = 0.0
    for _ in range(10):  # the hand grasps the cup
        r = rec.step(_frame(t, (0.0, 0.3, 0.78), (0.0, 0.34, 0.82)))
        t += DT
    assert r.net[0] == r.net[1]
    steps = int(3 * cfg.vanish_time / DT)  # unseen three times vanish_time, carried 1 cm a frame
    for k in range(1, steps + 1):
        dx = 0.01 * k
        r = rec.step(_frame(t, (dx, 0.3, 0.9), (dx, 0.34, 0.94), cup_seen=False))
        t += DT
        assert r.net[0] == r.net[1] and not r.events[1] & EV_SEPARATION, (k, r.net)
    assert not r.visible[0]  # not present any more: hidden, in the hand
    assert r.position[0] == pytest.approx((0.01 * steps, 0.3, 0.9), abs=1e-3)  # moved as the hand did
    r = rec.step(_frame(t, (0.01 * steps, 0.3, 0.9), (0.01 * steps, 0.34, 0.94)))  # seen again, held
    assert r.net[0] == r.net[1] and not r.events[1] & (EV_CONTACT | EV_SEPARATION)


def test_a_cup_hidden_under_a_hand_that_does_not_hold_it_stays():
    """The arm hides the cup; the hand comes over it and it vanishes there before the hand has
    met it (contact_time): the hand then moves on, the cup stays where it was seen."""
    cfg = RecognitionConfig()
    rec = ObjectRecognition(cfg, ("cup", "hand"))
    cup, over = (0.0, 0.3, 0.78), (0.0, 0.33, 0.82)
    rec.step(_frame(0.0, cup, (0.0, 0.6, 0.9)))
    t = DT
    while t < cfg.vanish_time - cfg.contact_time / 2:  # unseen (the arm), the hand still away
        r = rec.step(_frame(t, cup, (0.0, 0.6, 0.9), cup_seen=False))
        t += DT
    while t < cfg.vanish_time + 2 * DT:  # the hand over it, shorter than contact_time, as it vanishes
        r = rec.step(_frame(t, cup, over, cup_seen=False))
        t += DT
    assert not r.visible[0] and r.net[0] == r.net[1]  # hidden under the hand, where it was seen
    for k in range(1, 10):  # the hand moves on: the cup stays
        r = rec.step(_frame(t, cup, (0.03 * k, 0.33, 0.9), cup_seen=False))
        t += DT
    assert r.position[0] == pytest.approx(cup, abs=1e-6) and r.net[0] != r.net[1]
