"""Strategy analysis on hand-made world-state sequences: methods and criteria of each act."""

import pytest

from seriate.analysis import (CRITERIA, METHODS, choice_criteria, classify_act, classify_acts,
                              summarise, with_criteria)
from seriate.analysis.criteria import passes_nearer
from seriate.world.state import WorldState


def state(xy, parent=None, relation=None, t=0.0):
    """A WorldState of cups ``cupK`` at ``xy[k]``; ``parent`` maps cup -> container."""
    parent = parent or {}
    cups = {}
    for k, (x, y) in enumerate(xy):
        n = f"cup{k}"
        par = parent.get(n)
        cups[n] = {"index": k, "position": [x, y, 0.72], "orientation": [0, 0, 0, 1], "tilt": 0.0,
                   "parent": par, "relation": (relation or {}).get(n, "inside" if par else None),
                   "hidden": False}
    return WorldState.from_dict({"t": t, "cups": cups, "hidden": [], "held": {}})


XY = [(0.2, -0.15), (0.2, 0.0), (0.2, 0.15), (0.3, -0.1), (0.3, 0.1)]


def test_pairing_pot_subassembly():
    s0 = state(XY)
    s1 = state(XY, {"cup0": "cup1"})
    s2 = state(XY, {"cup0": "cup1", "cup1": "cup2"})
    a = classify_acts([s0, s1, s2])
    assert [x.method for x in a] == ["pairing", "subassembly"]
    assert a[1].unit == ("cup1", "cup0") and a[1].recipient == "cup2"
    # pot: two single cups one by one into cup4
    p1 = state(XY, {"cup3": "cup4"})
    p2 = state(XY, {"cup3": "cup4", "cup2": "cup3"})
    a = classify_acts([s0, p1, p2])
    assert [x.method for x in a] == ["pairing", "pot"]
    assert a[1].recipient_tree == ("cup4", "cup3")


def test_tower_is_a_pairing_on():
    s1 = state(XY, {"cup4": "cup0"}, {"cup4": "on"})
    act = classify_act(state(XY), s1)
    assert act.method == "pairing" and act.relation == "on" and act.target == "cup4"


def test_no_combination_when_nothing_is_combined():
    s0 = state(XY, {"cup0": "cup1"})
    moved = state([(0.1, 0.0)] + XY[1:], {})  # cup0 taken out onto the table
    assert classify_act(s0, moved) is None
    assert classify_act(s0, s0) is None
    assert classify_acts([s0]) == []


def test_criteria_proximity_contiguity_size():
    s0 = state(XY)
    # child: left hand on world -Y. cup0 (y=-0.15) into cup3 (y=-0.1): both on the left
    s1 = state(XY, {"cup0": "cup3"})
    act = classify_act(s0, s1)
    c = choice_criteria(s0, act, "left", (0.4, -0.12), left_sign=-1.0)
    assert c.proximity
    assert not c.size  # cup1 and cup2 are free and in between in size
    assert not choice_criteria(s0, act, "right", (0.4, 0.12), left_sign=-1.0).proximity
    # the same side for the caretaker (left = +Y) is the other hand
    assert choice_criteria(s0, act, "right", (0.4, -0.12), left_sign=+1.0).proximity
    # size: cup0 into cup1 fits the next size up
    act01 = classify_act(s0, state(XY, {"cup0": "cup1"}))
    assert choice_criteria(s0, act01, "left", (0.4, -0.1), -1.0).size
    # contiguity: cup0 carried to cup2 passes cup1 on the way (same x, y between)
    act02 = classify_act(s0, state(XY, {"cup0": "cup2"}))
    assert not choice_criteria(s0, act02, "left", (0.2, -0.3), -1.0).contiguity
    assert choice_criteria(s0, act01, "left", (0.2, -0.3), -1.0).contiguity
    # a reach past a nearer cup: from beyond cup3 to cup0... cup3 at (0.3,-0.1) lies on the path
    # from (0.4, -0.05) to cup0 at (0.2, -0.15)
    assert passes_nearer((0.4, -0.05), (0.2, -0.15), {"cup3": (0.3, -0.1)}) == ["cup3"]
    assert passes_nearer((0.4, -0.05), (0.2, -0.15), {"cup4": (0.3, 0.1)}) == []


def test_summary_counts():
    s0 = state(XY)
    s1 = state(XY, {"cup0": "cup1"})
    s2 = state(XY, {"cup0": "cup1", "cup1": "cup2"})
    acts = [with_criteria(a, b, "left", (0.3, -0.1), -1.0)
            for a, b in zip(classify_acts([s0, s1, s2]), [s0, s1])]
    counts = summarise(acts)
    assert counts.acts == 2
    assert counts.methods == {"pairing": 1, "pot": 0, "subassembly": 1}
    assert counts.criteria["size"] == 2
    row = counts.as_row()
    assert set(row) == {"acts", *METHODS, *CRITERIA}


@pytest.mark.parametrize("n", [3, 5])
def test_full_seriation_by_subassembly_and_by_pot(n):
    xy = XY[:n]
    names = [f"cup{k}" for k in range(n)]
    seq, parent = [state(xy)], {}
    for a, b in zip(names, names[1:]):
        parent[a] = b
        seq.append(state(xy, dict(parent)))
    methods = [x.method for x in classify_acts(seq)]
    assert methods == ["pairing"] + ["subassembly"] * (n - 2)
    seq, parent = [state(xy)], {}
    for a, b in reversed(list(zip(names, names[1:]))):
        parent[a] = b
        seq.append(state(xy, dict(parent)))
    methods = [x.method for x in classify_acts(seq)]
    assert methods == ["pairing"] + ["pot"] * (n - 2)


# -- the judge's containment test (seriate.world.state.contained), on cup geometry -----------
def _rot(angle, axis=(0.0, 1.0, 0.0)):
    import math

    import numpy as np

    a = np.asarray(axis, float) * angle
    K = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]]) / max(abs(angle), 1e-12)
    return np.eye(3) + math.sin(angle) * K + (1 - math.cos(angle)) * K @ K


def test_containment_allows_the_tilt_the_walls_permit():
    import math

    import numpy as np

    from seriate.robots import cup_spec
    from seriate.world.state import contained

    I = np.eye(3)
    s0, s1, s4 = cup_spec(0), cup_spec(1), cup_spec(4)
    assert contained(s0, [0, 0, s1.floor_top], I, s1, [0, 0, 0], I)  # a plain nest
    assert contained(s0, [0.002, 0, s1.floor_top], I, s1, [0, 0, 0], I)  # off-centre by the clearance
    # cup0 leaning 25 deg in the wide cup4: its bottom edge on the floor, its body within the walls
    t = math.radians(25)
    assert contained(s0, [-0.006, 0, s4.floor_top + s0.base_radius * math.sin(t)], _rot(t), s4, [0, 0, 0], I)
    # cup0 standing on something inside cup1, its rim above cup1's rim: still inside
    assert contained(s0, [0, 0, s1.floor_top + 0.012], I, s1, [0, 0, 0], I)
    # its wall through the container's wall (the physics' failure once seen after a jolt): not inside
    assert not contained(s0, [0.0098, 0, s1.floor_top], I, s1, [0, 0, 0], I)
    # bottom inside but tilted so far that the rim would pass through the wall: not inside
    t = math.radians(40)
    assert not contained(s0, [0.012, 0, s4.floor_top + s0.base_radius * math.sin(t)], _rot(t), s4, [0, 0, 0], I)
    # beside it on the table, upside down over it, or below its floor: not inside
    assert not contained(s0, [0.1, 0, 0], I, s1, [0, 0, 0], I)
    assert not contained(s1, [0, 0, s1.height], _rot(math.pi, (1, 0, 0)), s0, [0, 0, 0], I)
    assert not contained(s0, [0, 0, -0.01], I, s1, [0, 0, 0], I)
    # the container's own tilt counts: a nest tipped over together is still a nest
    R = _rot(math.radians(60), (1, 0, 0))
    assert contained(s0, R @ np.array([0, 0, s1.floor_top]), R, s1, [0, 0, 0], R)


def test_chance_is_the_share_of_the_possible_choices():
    """Chance of a criterion: the share of every (structure, structure) choice in the same state
    that fits it. Five lone cups: 20 choices, of which 4 fit size (cupK into cupK+1)."""
    from seriate.analysis import choice_chance, possible_choices

    s0 = state(XY)
    assert len(possible_choices(s0)) == 20
    act01 = classify_act(s0, state(XY, {"cup0": "cup1"}))
    ch = choice_chance(s0, act01, "left", (0.4, -0.1), -1.0)
    assert ch["size"] == pytest.approx(4 / 20)
    assert 0.0 < ch["proximity"] < 1.0 and 0.0 < ch["contiguity"] <= 1.0
    # a nest is one structure: after cup0 into cup1 there are 4 structures, 12 choices
    assert len(possible_choices(state(XY, {"cup0": "cup1"}))) == 12
    # with_criteria fills the chance too
    a = with_criteria(act01, s0, "left", (0.4, -0.1), -1.0)
    assert a.chance == ch and a.criteria["size"]


def test_lift_and_its_interval():
    """Lift = fits / summed chance, with a bootstrap interval over episodes that narrows with
    more episodes and contains the value."""
    from seriate.analysis import lift

    rows = [{"acts": 4, "proximity": 2, "chance_proximity": 2.0, "contiguity": 4, "chance_contiguity": 3.2,
             "size": 4, "chance_size": 1.0} for _ in range(10)]
    rows += [{"acts": 4, "proximity": 1, "chance_proximity": 2.0, "contiguity": 3, "chance_contiguity": 3.2,
              "size": 2, "chance_size": 1.0} for _ in range(10)]
    out = lift(rows)
    assert out["size"].lift == pytest.approx(60 / 20)
    assert out["proximity"].lift == pytest.approx(30 / 40)
    for c in ("proximity", "contiguity", "size"):
        assert out[c].lo <= out[c].lift <= out[c].hi
    assert out["size"].lo > out["contiguity"].hi  # size clearly above contiguity here
    wide = lift(rows[:2] + rows[10:12])
    assert wide["size"].hi - wide["size"].lo > out["size"].hi - out["size"].lo
    assert lift([])["size"].acts == 0


def test_a_cup_lowered_over_a_structure_is_not_a_subassembly():
    """cup4 carried over the nest cup2[cup1], which stays where it was: the nest ends inside cup4,
    but the moved unit is cup4 alone (a pot over a structure), not the cups that did not move."""
    s0 = state(XY, {"cup1": "cup2"})
    xy1 = list(XY)
    xy1[4] = XY[2]  # cup4 now where cup2 stands
    s1 = state(xy1, {"cup1": "cup2", "cup2": "cup4"})
    act = classify_act(s0, s1)
    assert act.method == "pot" and act.unit == ("cup4",) and act.recipient == "cup2" and act.relation == "over"
    # a tower inverted: cup4 on cup0, then lowered around it
    t0 = state(XY, {"cup4": "cup0"}, {"cup4": "on"})
    xy2 = list(XY)
    xy2[4] = (XY[0][0] + 0.05, XY[0][1])
    t1 = state(xy2, {"cup0": "cup4"})
    a2 = classify_act(t0, t1)
    assert a2.method != "subassembly" and a2.unit == ("cup4",)
