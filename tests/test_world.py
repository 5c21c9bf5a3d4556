"""The scene, the layouts and the world state (CSW) derived from physics."""

import dataclasses
import json

import numpy as np
import pybullet as p
import pytest

from seriate.control.robot_model import RobotModel
from seriate.errors import LayoutError
from seriate.robots import HUMANOID_JOINTS, cup_spec
from seriate.world.config import WorldConfig
from seriate.world.layout import check_layout, random_layout, rim_radii, standard_layout
from seriate.world.scene import build_scene
from seriate.world.state import INSIDE, ON, WorldState, world_state


def cfg(**kw):
    return dataclasses.replace(WorldConfig(), **kw)


@pytest.fixture(scope="module")
def scene():
    s = build_scene(cfg(seed=3))
    yield s
    s.close()


def test_scene_contract(scene):
    assert set(scene.robots) == {"caretaker", "child"}
    assert [c.name for c in scene.cups] == [f"cup{k}" for k in range(5)]
    for r in scene.robots.values():
        assert set(HUMANOID_JOINTS) <= set(r.joint_index)
        for side in ("left", "right"):
            assert scene.hand_link(r.name, side) == r.link_index[f"{side}_hand"]
            assert scene.eye_link(r.name, side) == r.link_index[f"{side}_eye"]
    # the two robots face each other across the table
    care, child = scene.robots["caretaker"], scene.robots["child"]
    assert care.base_position[0] < 0 < child.base_position[0]
    assert np.allclose(care.base_rotation[:, 0], [1, 0, 0])
    assert np.allclose(child.base_rotation[:, 0], [-1, 0, 0], atol=1e-9)


def test_cups_rest_on_the_table_apart(scene):
    s = world_state(scene)
    assert all(v is None for v in s.parent.values())
    assert s.hidden == ()
    assert all(v is None for v in s.held.values())
    for c in scene.cups:
        pos, _ = scene.cup_pose(c)
        assert scene.table_top_z - 1e-3 < pos[2] < scene.table_top_z + 3e-3  # ~1 mm contact margin
        assert s.cups[c.name].tilt < 1e-2
    assert all("table" in pair for pair in s.contacts)


def test_pybullet_and_pinocchio_agree_on_the_placed_robots(scene):
    for name, body in scene.robots.items():
        model = RobotModel.from_urdf(body.urdf_path)
        q = scene.joint_positions(name, model.joint_names)
        for link in ("left_palm", "right_eye", "head"):
            pw, _ = scene.link_pose(name, body.link_index[link])
            pm, _ = model.frame_pose(q, link)
            assert np.allclose(body.to_world(pm), pw, atol=1e-6)


def test_child_looks_at_the_cups(scene):
    """The child's eyes look down at the cups' area: cups, caretaker's hands and head in view."""
    for side in ("left", "right"):
        pos, orn = scene.link_pose("child", scene.eye_link("child", side))
        axis = np.array(p.getMatrixFromQuaternion(orn)).reshape(3, 3)[:, 0]
        assert axis[2] < -0.2  # looking down
        def off_axis(point):  # [deg]
            d = point - pos
            return np.degrees(np.arccos(axis @ d / np.linalg.norm(d)))

        for c in scene.cups:
            assert off_axis(scene.cup_pose(c)[0]) < 25.0
        for hand in ("left", "right"):  # the caretaker's hands, and its head (gaze cue), in view
            assert off_axis(scene.link_pose("caretaker", scene.hand_link("caretaker", hand))[0]) < 25.0
        assert off_axis(scene.link_pose("caretaker", scene.robots["caretaker"].link_index["head"])[0]) < 28.0


def test_state_json_round_trip(scene):
    s = world_state(scene)
    d = json.loads(s.to_json())
    back = WorldState.from_dict(d)
    assert back.parent == s.parent and back.hidden == s.hidden and back.held == s.held
    assert back.forest() == s.forest()


@pytest.mark.parametrize("seed", range(30))
def test_random_layouts_fit(seed):
    c = cfg(seed=seed, n_cups=8)
    xy = random_layout(c)
    check_layout(c, xy)
    r = rim_radii(8)
    for i in range(8):
        for j in range(i + 1, 8):
            assert np.hypot(*(xy[i] - xy[j])) >= r[i] + r[j] + c.cup_gap - 1e-12


def test_layouts_are_seeded():
    assert np.array_equal(random_layout(cfg(seed=4)), random_layout(cfg(seed=4)))
    assert not np.array_equal(random_layout(cfg(seed=4)), random_layout(cfg(seed=5)))


@pytest.mark.parametrize("n", range(2, 9))
def test_standard_layout_is_a_scrambled_row(n):
    c = cfg(n_cups=n)
    xy = standard_layout(c)
    check_layout(c, xy)
    order = list(np.argsort(xy[:, 1] + 10 * xy[:, 0]))
    assert order != sorted(order)


def test_layout_that_cannot_fit():
    with pytest.raises(LayoutError, match="do not fit"):
        random_layout(cfg(n_cups=8, layout_width=0.2, layout_depth=0.1))
    with pytest.raises(LayoutError, match="do not fit"):
        standard_layout(cfg(n_cups=8, layout_width=0.2, layout_depth=0.1))
    with pytest.raises(LayoutError, match="interpenetrate"):
        check_layout(cfg(n_cups=2), np.array([[-0.2, 0.0], [-0.2, 0.01]]))
    with pytest.raises(LayoutError, match="off the table"):
        check_layout(cfg(n_cups=2), np.array([[-0.2, 0.0], [-0.2, 0.49]]))


def _place(scene, name, xyz):
    """Set-up only (before anything runs): put a cup somewhere, then let physics settle."""
    cup = scene.cup(name)
    com = np.asarray(xyz) + np.asarray(cup.inertial_pos)
    p.resetBasePositionAndOrientation(cup.body_id, com, (0, 0, 0, 1), physicsClientId=scene.client)


def test_nesting_forest_hidden_and_tower():
    s = build_scene(cfg(n_cups=4, seed=1))
    try:
        top = s.table_top_z + 0.001
        base = s.cup_pose(s.cup("cup3"))[0]
        _place(s, "cup1", base + [0, 0, cup_spec(3).floor_top + 0.004])  # cup1 into cup3
        other = s.cup_pose(s.cup("cup0"))[0]
        _place(s, "cup2", other + [0, 0, cup_spec(0).height + 0.003])  # cup2 on top of cup0
        s.step(240)
        st = world_state(s)
        assert st.parent["cup1"] == "cup3" and st.relation["cup1"] == INSIDE
        assert st.parent["cup2"] == "cup0" and st.relation["cup2"] == ON
        assert st.hidden == ("cup1",)
        assert st.inside("cup1", "cup3") and not st.inside("cup2", "cup0")
        assert {t["cup"] for t in st.forest()} == {"cup0", "cup3"}
        assert st.cups["cup1"].position[2] > top
    finally:
        s.close()


def test_constraint_far_from_the_palm_is_not_holding():
    s = build_scene(cfg(n_cups=2, seed=2))
    try:
        cup = s.cup("cup0")
        # a constraint with the palm far from the cup is not holding it
        palm = s.link_pose("caretaker", s.palm_link("caretaker", "right"))[0]
        assert np.linalg.norm(palm - s.cup_pose(cup)[0]) > 0.1
        s.grasp("caretaker", "right", cup)
        assert world_state(s).held["caretaker.right"] is None
        s.release("caretaker", "right")
        assert world_state(s).held["caretaker.right"] is None
    finally:
        s.close()


def test_primitives_build_a_tower_and_report_unreachable_targets():
    """A larger cup carried onto a smaller one stands on its rim (a tower), judged by the CSW;
    a point out of reach ends as unreachable with the distance still to go."""
    from seriate.control import primitives as prim

    s = build_scene(cfg(n_cups=3, layout="standard"))
    try:
        servo = prim.MotorServo(s, "caretaker", "dls")
        big, small = s.cup("cup2"), s.cup("cup0")
        pos = s.cup_pose(big)[0]
        side = "left" if pos[1] > 0 else "right"
        grasp_pt = pos + [0, 0, big.spec.height + 0.008]
        assert prim.reach(servo, side, grasp_pt + [0, 0, 0.06], 1.0, 0.01, 1.0).ok
        assert prim.reach(servo, side, grasp_pt, 0.4, 0.01, 1.0).ok
        assert prim.grasp(servo, side, big, grasp_pt, 0.02).ok
        assert world_state(s).held[f"caretaker.{side}"] == "cup2"
        top = s.table_top_z + 0.12
        r = prim.carry_onto(servo, side, small, top, 0.003, 1.0, 0.4, 0.01, 1.0)
        assert r.ok, str(r)
        assert prim.release(servo, side).ok
        servo.hold(0.5)
        st = world_state(s)
        assert st.parent["cup2"] == "cup0" and st.relation["cup2"] == ON
        assert st.cups["cup2"].tilt < 0.1 and st.held[f"caretaker.{side}"] is None
        far = prim.reach(servo, side, np.array([1.5, 0.0, 1.0]), 0.5, 0.01, 2.0)
        assert far.status == prim.UNREACHABLE and far.remaining > 0.3
        assert not prim.release(servo, side).ok  # nothing held
    finally:
        s.close()


def test_control_rates_are_whole_divisions_of_the_physics_rate(scene):
    from seriate.errors import SeriateError

    hz = round(1.0 / scene.dt)
    assert scene.steps_per_control(hz / 4) == 4
    assert scene.steps_per_control(hz) == 1
    for bad in (0.0, -30.0, hz * 2, hz / 2.5):
        with pytest.raises(SeriateError, match="does not divide the physics rate"):
            scene.steps_per_control(bad)
