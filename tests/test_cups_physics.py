"""The generated cups behave as nesting cups in plain PyBullet (plane, gravity, 240 Hz):
a smaller cup dropped into a larger one settles on its floor below its rim and stays there; a
larger cup over or on a smaller one forms a stable tower; five cups nest; runs are repeatable."""

from __future__ import annotations

import math

import numpy as np
import pybullet as p
import pybullet_data
import pytest

from seriate import robots
from seriate.robots import cups, loading
from seriate.paths import REPO_ROOT

DT = 1.0 / 240.0  # [s]
UPRIGHT = (0.0, 0.0, 0.0, 1.0)
UPSIDE_DOWN = tuple(p.getQuaternionFromEuler((math.pi, 0.0, 0.0)))


class Scene:
    def __init__(self):
        self.cid = p.connect(p.DIRECT)
        p.setGravity(0, 0, -9.81, physicsClientId=self.cid)
        p.setTimeStep(DT, physicsClientId=self.cid)
        p.loadURDF(pybullet_data.getDataPath() + "/plane.urdf", physicsClientId=self.cid)
        self.bodies: dict[int, int] = {}

    def add(self, k: int, xyz, orn=UPRIGHT) -> int:
        path = REPO_ROOT / "urdf" / robots.cup_file(k)
        self.bodies[k] = loading.load(path, xyz, orn, fixed_base=False, client=self.cid)
        return self.bodies[k]

    def run(self, seconds: float) -> None:
        for _ in range(int(round(seconds / DT))):
            p.stepSimulation(physicsClientId=self.cid)

    def frame(self, k: int) -> tuple[np.ndarray, np.ndarray]:
        """Cup ``k``'s link frame (origin at the underside of its floor), not its inertial frame."""
        return loading.link_frame(self.bodies[k], -1, self.cid)

    def speed(self, k: int) -> float:
        v, w = p.getBaseVelocity(self.bodies[k], physicsClientId=self.cid)
        return float(np.linalg.norm(v) + 0.05 * np.linalg.norm(w))  # [m/s], w at 5 cm lever

    def close(self):
        p.disconnect(self.cid)


@pytest.fixture
def scene():
    s = Scene()
    yield s
    s.close()


def _tilt(rot: np.ndarray) -> float:
    """Angle [rad] between the cup's axis and world up."""
    return float(math.acos(np.clip(rot[2, 2], -1.0, 1.0)))


def _assert_inside(scene: Scene, inner: int, outer: int) -> None:
    (pi, ri), (po, ro) = scene.frame(inner), scene.frame(outer)
    si, so = robots.cup_spec(inner), robots.cup_spec(outer)
    assert _tilt(ro) < math.radians(2) and _tilt(ri) < math.radians(3)
    rim_outer = po[2] + so.height
    assert pi[2] < rim_outer, "bottom of the inner cup is not below the outer cup's rim"
    assert pi[2] + si.height < rim_outer, "the inner cup sticks out above the rim"
    assert po[2] + so.floor_top - 1e-4 < pi[2] < po[2] + so.floor_top + 0.003, (
        "inner cup not resting on the outer cup's floor (tunnelled or wedged)")
    assert np.linalg.norm((pi - po)[:2]) < so.inner_floor_radius - si.base_radius + 1e-3


@pytest.mark.parametrize("inner,outer,offset", [(0, 1, 0.0), (2, 3, 0.002), (1, 4, 0.01)])
def test_smaller_cup_dropped_into_larger_settles_inside_and_stays(scene, inner, outer, offset):
    so = robots.cup_spec(outer)
    scene.add(outer, (0.0, 0.0, 0.0))
    scene.run(0.3)
    tilt_in = p.getQuaternionFromEuler((0.03, 0.0, 0.0))
    scene.add(inner, (offset, 0.0, so.floor_top + 0.02), tilt_in)  # 2 cm drop
    scene.run(1.5)
    _assert_inside(scene, inner, outer)
    settled = scene.frame(inner)[0]
    assert scene.speed(inner) < 1e-3 and scene.speed(outer) < 1e-3
    scene.run(2.0)
    _assert_inside(scene, inner, outer)
    assert np.linalg.norm(scene.frame(inner)[0] - settled) < 5e-4  # it stays put


HALF_SECTOR = math.pi / cups.N_WALLS  # [rad] turn putting rim corners against wall faces


@pytest.mark.parametrize("small,large,yaw", [(0, 1, 0.0), (2, 3, HALF_SECTOR), (1, 3, 0.0),
                                             (3, 4, HALF_SECTOR), (4, 5, 0.0), (4, 5, HALF_SECTOR)])
def test_larger_cup_upside_down_over_smaller_covers_it_or_rests_on_its_rim(
    scene, small, large, yaw
):
    ss, sl = robots.cup_spec(small), robots.cup_spec(large)
    expect = cups.inverted_rest_height(small, large, yaw)  # [m] rim above the ground; 0: covers
    scene.add(small, (0.0, 0.0, 0.0), p.getQuaternionFromEuler((0.0, 0.0, yaw)))
    scene.run(0.3)
    # inverted: its link frame (the walls' bottom edge) is at the top, the rim 5 mm above where
    # it comes to rest
    scene.add(large, (0.0, 0.0, expect + sl.height + 0.005), UPSIDE_DOWN)
    scene.run(2.0)
    (ps, rs), (pl, rl) = scene.frame(small), scene.frame(large)
    assert _tilt(rs) < math.radians(2) and _tilt(rl) > math.radians(178)
    rim = pl[2] - sl.height  # [m] height of the inverted cup's rim
    assert rim == pytest.approx(expect, abs=0.003)
    if expect == 0.0:  # covered: the small cup is hidden under the large one
        assert pl[2] - sl.floor_top > ps[2] + ss.height
    else:  # a tower standing on the small cup's rim, clear of the ground
        assert rim > 0.001
        touching = p.getContactPoints(scene.bodies[small], scene.bodies[large],
                                      physicsClientId=scene.cid)
        assert touching
    assert np.linalg.norm((ps - pl)[:2]) < 0.003
    before = pl.copy()
    scene.run(1.0)
    assert np.linalg.norm(scene.frame(large)[0] - before) < 5e-4 and scene.speed(large) < 1e-3


@pytest.mark.parametrize("small,large", [(0, 1), (2, 3), (3, 4)])
def test_larger_cup_on_smaller_forms_a_stable_tower(scene, small, large):
    ss, sl = robots.cup_spec(small), robots.cup_spec(large)
    scene.add(small, (0.0, 0.0, 0.0))
    scene.run(0.3)
    scene.add(large, (0.0, 0.0, ss.height + 0.006))
    scene.run(2.0)
    (ps, rs), (pl, rl) = scene.frame(small), scene.frame(large)
    assert _tilt(rs) < math.radians(2) and _tilt(rl) < math.radians(2)
    # resting on the small cup's rim (on its wall ring or, for small pairs, on its raised floor)
    assert ps[2] + ss.height - sl.floor_lift - 1e-4 < pl[2] < ps[2] + ss.height + 0.003
    before = pl.copy()
    scene.run(2.0)
    assert np.linalg.norm(scene.frame(large)[0] - before) < 5e-4
    assert scene.speed(large) < 1e-3 and scene.speed(small) < 1e-3


def _nest_five(scene: Scene) -> list[np.ndarray]:
    """Cups 4, 3, 2, 1, 0 dropped one by one into the growing stack; returns the final frames."""
    scene.add(4, (0.0, 0.0, 0.0))
    scene.run(0.3)
    floor = 0.0
    for k in (3, 2, 1, 0):
        floor += robots.cup_spec(k + 1).floor_top + 0.001  # floors plus contact margins
        scene.add(k, (0.001 * k, -0.001 * k, floor + 0.015))
        scene.run(0.8)
    scene.run(1.0)
    return [scene.frame(k)[0] for k in range(5)]


@pytest.fixture(scope="module")
def five_nested():
    """A scene in which five cups were nested, and the frames right after they settled."""
    s = Scene()
    frames = _nest_five(s)
    yield s, frames
    s.close()


def test_five_cups_nest_in_size_order_and_stay(five_nested):
    scene, first = five_nested
    for k in range(4):
        _assert_inside(scene, k, k + 1)
    for k in range(5):
        assert scene.speed(k) < 1e-3
    scene.run(2.0)
    for k in range(5):
        assert np.linalg.norm(scene.frame(k)[0] - first[k]) < 5e-4


def test_nesting_is_deterministic(five_nested):
    again = Scene()
    try:
        frames = _nest_five(again)
    finally:
        again.close()
    for x, y in zip(five_nested[1], frames):
        assert np.array_equal(x, y)


def test_a_carried_nest_keeps_its_cups_at_the_demonstrations_physics_settings():
    """Five nested cups lifted 8 cm, carried 25 cm and put down by a fixed constraint, at the
    world's time step and contact threshold (seriate.world.config), as the caretaker carries
    them: no inner cup sinks through a floor, climbs a wall or falls out. (The cylinder floors
    did not pass this: the nest was still rocking 1.5 s after it was put down.)"""
    from seriate.world.config import WorldConfig

    w = WorldConfig()
    scene = Scene()
    try:
        c = scene.cid
        _nest_five(scene)  # nested at 240 Hz: the demonstration lowers cups gently, not dropping them
        p.setPhysicsEngineParameter(fixedTimeStep=w.time_step, numSolverIterations=w.solver_iterations,
                                    contactBreakingThreshold=w.contact_breaking_threshold, physicsClientId=c)
        for k in range(5):
            p.changeDynamics(scene.bodies[k], -1, lateralFriction=w.cup_friction, physicsClientId=c)
        pos, orn = p.getBasePositionAndOrientation(scene.bodies[4], physicsClientId=c)
        hand = p.createMultiBody(0.5, -1, -1, pos, physicsClientId=c)  # a massive, non-colliding grip
        fix = p.createConstraint(hand, -1, -1, -1, p.JOINT_FIXED, (0, 0, 0), (0, 0, 0), pos, physicsClientId=c)
        grip = p.createConstraint(hand, -1, scene.bodies[4], -1, p.JOINT_FIXED, (0, 0, 0), (0, 0, 0), (0, 0, 0),
                                  physicsClientId=c)

        def move(dx: float, dz: float, seconds: float) -> None:
            nonlocal pos
            start, n = np.array(pos), int(round(seconds / w.time_step))
            for i in range(1, n + 1):
                s = 0.5 - 0.5 * math.cos(math.pi * i / n)  # smooth time scaling
                pos = tuple(start + s * np.array([dx, 0.0, dz]))
                p.changeConstraint(fix, pos, orn, maxForce=50.0, physicsClientId=c)
                p.stepSimulation(physicsClientId=c)

        move(0.0, 0.08, 0.4)
        move(0.25, 0.0, 1.0)
        move(0.0, -0.08 + 0.003, 0.4)
        p.removeConstraint(grip, physicsClientId=c)
        p.removeConstraint(fix, physicsClientId=c)
        scene.run(1.5)
        for k in range(4):
            _assert_inside(scene, k, k + 1)
        for k in range(5):
            assert scene.speed(k) < 1e-3
    finally:
        scene.close()
