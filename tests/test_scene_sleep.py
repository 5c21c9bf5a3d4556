"""Scene.sleep_resting: cups at rest sleep; a rocking nest that goes nowhere counts as settled;
a cup that creeps or is moving does not sleep. Scene.sleep_idle_robots: a robot never commanded
since the build is frozen, its first command wakes it for good."""

from __future__ import annotations

import numpy as np
import pybullet as p
import pytest

from seriate.robots import HUMANOID_JOINTS

from seriate.config import load_config
from seriate.world.scene import build_scene


@pytest.fixture
def scene():
    cfg = load_config(overrides={"world.n_cups": 2, "world.layout": "standard", "world.seed": 0})
    s = build_scene(cfg.world)
    yield s
    s.close()


def _kick(scene, cup, v=(0.0, 0.0, 0.0), w=(0.0, 0.0, 0.0)) -> None:
    p.resetBaseVelocity(cup.body_id, v, w, physicsClientId=scene.client)


def _still(scene, seconds: float) -> None:
    for _ in range(round(seconds / scene.dt)):
        for cup in scene.cups:
            _kick(scene, cup)
        scene.step()


def test_cups_at_rest_sleep(scene):
    _still(scene, 0.1)
    assert scene.sleep_resting() == ["cup0", "cup1"]


def test_a_cup_rocking_in_place_is_settled_after_the_window(scene):
    cup = scene.cups[0]
    _still(scene, 0.1)
    _kick(scene, cup, w=(0.5, 0.0, 0.0))  # [rad/s] spinning now, far above rest_spin
    assert scene.sleep_resting() == []  # no earlier probe: only the instantaneous speed counts
    _still(scene, scene.cfg.rest_window / 2)
    _kick(scene, cup, w=(0.0, -0.5, 0.0))
    assert scene.sleep_resting() == []  # the probe is too recent to judge the drift
    _still(scene, scene.cfg.rest_window)
    _kick(scene, cup, w=(0.5, 0.0, 0.0))
    assert scene.sleep_resting() == ["cup0", "cup1"]  # went nowhere since the probe: settled


def test_a_creeping_cup_does_not_sleep(scene):
    cup = scene.cups[0]
    _still(scene, 0.1)
    for _ in range(4):
        pos, orn = p.getBasePositionAndOrientation(cup.body_id, physicsClientId=scene.client)
        shifted = np.add(pos, (2.0 * scene.cfg.rest_drift, 0.0, 0.0))
        p.resetBasePositionAndOrientation(cup.body_id, shifted, orn, physicsClientId=scene.client)
        _kick(scene, cup, v=(0.02, 0.0, 0.0))  # [m/s] above rest_speed
        assert scene.sleep_resting() == []
        _still(scene, scene.cfg.rest_window)


def test_a_held_cup_and_its_pile_stay_awake(scene):
    cup = scene.cups[1]
    _still(scene, 0.1)
    scene.grasp("caretaker", "left", cup)
    try:
        slept = scene.sleep_resting()
    finally:
        scene.release("caretaker", "left")
    assert "cup1" not in slept and slept == ["cup0"]


def test_robots_sleep_until_their_first_command_which_wakes_them_for_good(scene):
    scene.step(1)  # Bullet freezes a body put to sleep from the end of the next step on
    q0 = {r: scene.joint_positions(r) for r in ("caretaker", "child")}
    scene.step(60)
    for r in q0:  # asleep since the build: not a bit moved
        assert np.array_equal(scene.joint_positions(r), q0[r])
    target = q0["caretaker"] + 0.05
    scene.command("caretaker", HUMANOID_JOINTS, target)
    scene.step(120)
    moved = scene.joint_positions("caretaker")
    assert np.abs(moved - q0["caretaker"]).mean() > 0.03
    assert np.abs(moved - target).mean() < 0.02
    assert np.array_equal(scene.joint_positions("child"), q0["child"])  # never commanded: still frozen
    scene.step(round(3.0 / scene.dt))  # longer than Bullet's own 2 s sleep timeout, no commands
    scene.command("caretaker", HUMANOID_JOINTS, q0["caretaker"])
    scene.step(120)
    assert np.abs(scene.joint_positions("caretaker") - q0["caretaker"]).mean() < 0.02  # still awake
