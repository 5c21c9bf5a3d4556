"""Cell assemblies (5.3.3), precedence learning (5.4), recognition units (5.3.1-2), figures."""

import numpy as np
import pytest

from seriate.errors import ConfigError
from seriate.model.assemblies import MAX_SATISFIED, SATISFIED, SILENT, CellAssemblies
from seriate.model.config import AssemblyConfig, RecognitionConfig
from seriate.model.precedence import precedence_update, read_order
from seriate.model.recognition import EV_CONTACT, EV_DISAPPEAR, ObjectRecognition, components, feature_units
from seriate.model.scripted import scene_frame
from seriate.model.units import F, F_mem


def test_precedence_rule_both_branches():
    W = np.array([[0.0, 0.2, 0.3], [0.1, 0.0, 0.0], [0.4, 0.0, 0.0]])
    V = np.array([0.4, 0.8, 0.9])
    sat = np.array([False, True, False])  # CA1 is the postsynaptic one
    act = np.ones(3, bool)
    before = W.copy()
    precedence_update(W, V, sat, act, eta=0.01)
    r01 = 0.4 / 0.8  # < 1: dw = eta V_j (r - w)
    assert W[0, 1] == pytest.approx(before[0, 1] + 0.01 * 0.4 * (r01 - before[0, 1]))
    r21 = 0.9 / 0.8  # >= 1: dw = eta V_j (-w)
    assert W[2, 1] == pytest.approx(before[2, 1] - 0.01 * 0.9 * before[2, 1])
    assert W[1, 1] == 0.0
    assert np.array_equal(W[:, [0, 2]], before[:, [0, 2]])  # only the satisfied CA learns


def test_precedence_weight_converges_to_the_activity_ratio():
    W = np.zeros((2, 2))
    V = np.array([0.3, 0.9])
    for _ in range(5000):
        precedence_update(W, V, np.array([False, True]), np.ones(2, bool), eta=0.01)
    assert W[0, 1] == pytest.approx(1 / 3, rel=1e-3)  # r_ji = V_j / V_i: the lag
    assert W[1, 0] == 0.0


def test_read_order_follows_links_and_outvotes_a_weak_backward_link():
    # chain 0 -> 1 -> 2 -> 3 with one accidental backward link 3 -> 0 weaker than the chain
    W = np.zeros((4, 4))
    W[0, 1], W[1, 2], W[2, 3], W[0, 2] = 0.5, 0.4, 0.6, 0.1
    W[3, 0] = 0.05
    assert list(read_order(W)) == [0, 1, 2, 3]
    perm = np.array([2, 0, 3, 1])
    assert list(perm[read_order(W[np.ix_(perm, perm)])]) == [0, 1, 2, 3]


def test_arrays_grow_and_keep_what_they_hold():
    ca = CellAssemblies(AssemblyConfig(capacity=1), 2)
    drive = np.full((2, 5), 0.4)
    for k in range(5):
        ca.add(np.array([True, k % 2 == 1]), drive, drive, np.array([0.1 * k, 0, 0]), "grasp", float(k))
        ca.W_P[: ca.m, k] = 0.01 * (k + 1)
    assert ca.m == 5 and ca.cap >= 5
    assert ca.created_t[:5].tolist() == [0.0, 1.0, 2.0, 3.0, 4.0]
    assert ca.W_P[0, 4] == pytest.approx(0.05) and ca.W_P[3, 2] == 0.0
    assert ca.members[:5, 1].tolist() == [False, True, False, True, False]


def test_satisfaction_activity_and_states():
    cfg = AssemblyConfig()
    ca = CellAssemblies(cfg, 2)
    pos = np.array([[0.0, 0.3, 0.8], [0.5, 0.3, 0.8]])
    net = np.array([0, 1])
    V_F = np.array([[0.7, 0.65, 0.55, 0.68, 0.5], [0.75, 0.65, 0.55, 0.68, 0.5]])
    w_OR = V_F.copy()  # eq. 12 at rest
    drive = w_OR * V_F
    still = np.zeros((2, 5))
    i = ca.add(np.array([True, False]), drive, w_OR, pos[0], "visible", 0.0, visible=True)
    ca.update(V_F, still)
    assert ca.V[i] == pytest.approx(F_mem(1.0))  # satisfied at creation (eq. 15, A/B = 1)
    focus_on_0 = np.array([True, False])
    ca.satisfaction(net, pos, drive, focus_on_0)
    assert ca.AB[i] == pytest.approx(1.0) and ca.S[i] > 0
    ca.update(V_F, still)
    assert ca.state[i] == MAX_SATISFIED
    # the world changed: one feature far from what the CA knows -> unsatisfied, activity decays
    changed = drive.copy()
    changed[0, 3] = 0.5 * drive[0, 3]
    ca.satisfaction(net, pos, changed, focus_on_0)
    assert 0 < ca.AB[i] < cfg.theta_s and ca.S[i] == 0
    v = ca.V[i]
    ca.update(V_F, still)
    assert ca.V[i] == pytest.approx(F_mem(cfg.tau * v))  # eq. 14 without satisfaction
    # out of the focus, or moved away from where it was made: V^SA-O = 0
    ca.satisfaction(net, pos, drive, np.array([False, True]))
    assert ca.S[i] == 0
    moved = pos.copy()
    moved[0, 0] += 2 * cfg.location_radius
    ca.satisfaction(net, moved, drive, focus_on_0)
    assert ca.S[i] == 0
    for _ in range(2000):
        ca.update(V_F, still)
    assert ca.state[i] == SILENT


def test_paper_sum_satisfaction_accepts_other_feature_combinations():
    """The paper's scalar sums let a different combination of features satisfy the threshold
    (its own remark); the per-feature measure does not."""
    drive = np.array([[0.5, 0.4, 0.3, 0.45, 0.25]])
    swapped = drive[:, [1, 0, 2, 3, 4]]
    for mode, satisfied in (("paper_sum", True), ("every_feature", False), ("feature_sum", True)):
        ca = CellAssemblies(AssemblyConfig(satisfaction=mode), 1)
        ca.add(np.array([True]), drive, drive, np.zeros(3), "visible", 0.0, visible=True)
        ca.satisfaction(np.array([0]), np.zeros((1, 3)), swapped, np.array([True]))
        assert (ca.S[0] > 0) == satisfied, mode


def test_newest_satisfied_ca_of_a_subnetwork_is_the_maximally_satisfied():
    ca = CellAssemblies(AssemblyConfig(), 1)
    drive = np.array([[0.5, 0.4, 0.3, 0.45, 0.25]])
    for k in range(3):
        ca.add(np.array([True]), drive, drive, np.zeros(3), "grasp", float(k))
    ca.satisfaction(np.array([0]), np.zeros((1, 3)), drive, np.array([True]))
    ca.update(F(drive), np.zeros((1, 5)))
    assert ca.state[:3].tolist() == [SATISFIED, SATISFIED, MAX_SATISFIED]


@pytest.mark.parametrize("field,value", [("eta", 0.0), ("eta", -1e-3), ("tau", 1.0), ("tau", -0.5),
                                          ("theta_s", 1.01), ("theta_active", -0.1), ("eta_CA", 0.0)])
def test_assemblies_refuse_bad_parameters(field, value):
    with pytest.raises(ConfigError, match=field):
        CellAssemblies(AssemblyConfig(**{field: value}), 2)


@pytest.mark.parametrize("field,value", [("theta_F", 0.0), ("theta_F", 1.5), ("eta_OR", 0.0)])
def test_recognition_refuses_bad_parameters(field, value):
    with pytest.raises(ConfigError, match=field):
        ObjectRecognition(RecognitionConfig(**{field: value}), ("cup", "hand"))


def test_feature_units_eq10_and_components():
    units = np.zeros((2, 6, 3))
    units[0, 0] = (0.8, 0.2, 0.2)
    V = feature_units(units)
    assert V[0, 0] == pytest.approx(F(0.72))  # colour: F(sum of squares)
    assert V[1] == pytest.approx(np.full(5, 0.5))  # invisible: F(0)
    close = np.array([[1, 1, 0, 0], [1, 1, 1, 0], [0, 1, 1, 0], [0, 0, 0, 1]], bool)
    assert components(close).tolist() == [0, 0, 0, 3]


def test_grasp_forms_a_subnetwork_and_nesting_keeps_the_hidden_cup_in_it():
    rec = ObjectRecognition(RecognitionConfig(vanish_time=0.0), ("cup", "cup", "hand"))
    cup0, cup1, hand = (0.0, 0.3, 0.78), (0.3, 0.3, 0.8), (0.0, 0.5, 0.9)

    def frame(t, p0, ph, visible0=True):
        return scene_frame(t, [dict(id="cup0", kind="cup", position=p0, visible=visible0),
                               dict(id="cup1", kind="cup", position=cup1),
                               dict(id="hand", kind="hand", position=ph)])

    r = rec.step(frame(0.0, cup0, hand))
    assert len(set(r.net.tolist())) == 3
    r = rec.step(frame(0.1, cup0, (0.0, 0.35, 0.8)))  # the hand reaches the cup
    assert r.net[0] != r.net[2] and not r.events[0] & EV_CONTACT  # not yet: seen there for contact_time
    r = rec.step(frame(0.1 + RecognitionConfig().contact_time, cup0, (0.0, 0.35, 0.8)))
    assert r.net[0] == r.net[2] != r.net[1] and r.events[0] & EV_CONTACT
    r = rec.step(frame(0.4, (0.3, 0.3, 0.82), (0.3, 0.35, 0.84)))  # carried into cup1
    r = rec.step(frame(0.5, (0.3, 0.3, 0.8), (0.3, 0.35, 0.84), visible0=False))  # cup0 vanishes
    assert r.inside[0] == 1 and r.events[1] & EV_DISAPPEAR
    r = rec.step(frame(0.6, (0.3, 0.3, 0.8), (0.3, 0.6, 0.95), visible0=False))  # the hand leaves
    assert r.net[0] == r.net[1] != r.net[2]  # the nested cup stays with its container
    assert np.allclose(r.position[0], r.position[1])


def _hands_and_cups(kinds_positions, t, seen=None):
    seen = seen or [True] * len(kinds_positions)
    return scene_frame(t, [dict(id=f"o{k}", kind=kind, position=p, visible=v)
                           for k, ((kind, p), v) in enumerate(zip(kinds_positions, seen))])


def test_a_hand_swinging_past_a_cup_does_not_meet_it():
    cfg = RecognitionConfig()
    rec = ObjectRecognition(cfg, ("cup", "hand"))
    cup = (0.0, 0.3, 0.78)
    rec.step(_hands_and_cups([("cup", cup), ("hand", (0.0, 0.5, 0.9))], 0.0))
    dt = 1 / 30
    brief = int(cfg.contact_time / dt)  # within the radius for less than contact_time, then away
    for k in range(1, brief):
        r = rec.step(_hands_and_cups([("cup", cup), ("hand", (0.0, 0.34, 0.82))], k * dt))
        assert r.net[0] != r.net[1] and r.events[0] == 0
    r = rec.step(_hands_and_cups([("cup", cup), ("hand", (0.0, 0.5, 0.9))], brief * dt))
    assert r.net[0] != r.net[1] and r.events[0] == 0
    for k in range(brief + 1, 3 * brief + 2):  # the hand that stays meets the cup
        r = rec.step(_hands_and_cups([("cup", cup), ("hand", (0.0, 0.34, 0.82))], k * dt))
    assert r.net[0] == r.net[1]


def test_a_hand_last_seen_by_a_cup_does_not_meet_it():
    """An occluded hand's kept position is no evidence of contact."""
    rec = ObjectRecognition(RecognitionConfig(vanish_time=1.0), ("cup", "hand"))
    cup, by_cup = ("cup", (0.0, 0.3, 0.78)), ("hand", (0.0, 0.34, 0.82))
    rec.step(_hands_and_cups([cup, ("hand", (0.0, 0.5, 0.9))], 0.0))
    rec.step(_hands_and_cups([cup, by_cup], 1 / 30))  # seen there once, then occluded
    for k in range(2, 20):
        r = rec.step(_hands_and_cups([cup, by_cup], k / 30, seen=[True, False]))
        assert r.visible[1] and r.net[0] != r.net[1]


def test_one_hand_holds_a_stack_and_hands_do_not_hold_hands():
    """The idle hand resting by the cup the acting hand holds stays out of its subnetwork."""
    rec = ObjectRecognition(RecognitionConfig(), ("cup", "hand", "hand"))
    cup, acting = (0.0, 0.3, 0.78), (0.0, 0.34, 0.82)
    away = (0.3, 0.6, 0.9)
    t = 0.0
    for _ in range(10):  # the acting hand grasps the cup
        r = rec.step(_hands_and_cups([("cup", cup), ("hand", acting), ("hand", away)], t))
        t += 1 / 30
    assert r.net[0] == r.net[1] != r.net[2]
    idle = (0.04, 0.3, 0.79)  # 4 cm from the cup: nearer than the acting hand (5.7 cm)
    for _ in range(20):
        r = rec.step(_hands_and_cups([("cup", cup), ("hand", acting), ("hand", idle)], t))
        t += 1 / 30
    assert r.net[0] == r.net[1] != r.net[2]
    rec = ObjectRecognition(RecognitionConfig(), ("cup", "hand", "hand"))
    for k in range(20):  # two hands side by side, far from the cup
        r = rec.step(_hands_and_cups([("cup", cup), ("hand", away), ("hand", (0.33, 0.6, 0.9))], k / 30))
    assert len(set(r.net.tolist())) == 3


def test_a_carried_cup_hidden_by_the_arm_moves_with_the_hand():
    rec = ObjectRecognition(RecognitionConfig(vanish_time=0.4), ("cup", "hand"))
    t = 0.0
    for _ in range(10):
        r = rec.step(_hands_and_cups([("cup", (0.0, 0.3, 0.78)), ("hand", (0.0, 0.34, 0.82))], t))
        t += 1 / 30
    assert r.net[0] == r.net[1]
    for k in range(1, 10):  # carried 10 cm, unseen
        dx = 0.01 * k
        r = rec.step(_hands_and_cups([("cup", (dx, 0.3, 0.78)), ("hand", (dx, 0.34, 0.82))], t, seen=[False, True]))
        t += 1 / 30
        assert r.visible[0] and r.net[0] == r.net[1]
        assert r.position[0] == pytest.approx((dx, 0.3, 0.78), abs=1e-3)


def test_brief_occlusion_is_not_a_disappearance():
    rec = ObjectRecognition(RecognitionConfig(vanish_time=0.25), ("cup", "hand"))

    def frame(t, seen):
        return scene_frame(t, [dict(id="cup0", kind="cup", position=(0.0, 0.3, 0.78), visible=seen),
                               dict(id="hand", kind="hand", position=(0.3, 0.5, 0.9))])

    rec.step(frame(0.0, True))
    for k in range(1, 6):  # unseen for 5 frames of 1/30 s: still there, as last seen
        r = rec.step(frame(k / 30, False))
        assert r.visible[0] and r.net[0] == 0 and r.events[0] == 0
        assert r.V_F[0, 0] > 0.6  # its last seen colour, not F(0)
    r = rec.step(frame(0.4, False))
    assert not r.visible[0] and r.net[0] == -1


def test_figures_are_written(tmp_path):
    from seriate.model import ModelConfig, observe
    from seriate.model.figures import attention_figure, structure_figure, write_figures
    from seriate.model.scripted import ScriptedDemonstration

    st = observe(ScriptedDemonstration(3, seed=0), ModelConfig())
    paths = write_figures(st, tmp_path / "run")
    assert [p.name for p in paths] == ["fig3_attention.png", "fig4_structure.png"]
    assert all(p.stat().st_size > 10000 and p.read_bytes()[:4] == b"\x89PNG" for p in paths)
    attention_figure(st, tmp_path / "w.png", t_range=(3.0, 7.0))
    from seriate.model.errors import ModelError

    with pytest.raises(ModelError, match="cannot write"):
        structure_figure(st, tmp_path / "w.png" / "x.png")
