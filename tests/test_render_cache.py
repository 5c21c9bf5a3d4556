"""The camera source's reuse of a frame's images when nothing it draws has moved (issue 11).

``CameraSource`` keeps the last images and their measurement with the scene's key (every body's
base pose and link transforms, exactly); an equal key hands them out again instead of drawing.
These tests check that a moved cup, robot joint, eye or a new body draws afresh, that the
reused frames equal what drawing would have given, bit for bit, and that a demonstration with
pauses watched with and without the reuse gives the same FeatureFrames.
"""

import numpy as np
import pybullet as p
import pytest

from seriate.robots import ARM_JOINTS
from seriate.vision import CameraConfig, watch_from_scene
from seriate.vision.eyes import CameraSource
from seriate.vision.frame import FeatureFrame
from seriate.vision.probe_scene import box_body
from seriate.world.config import WorldConfig
from seriate.world.demonstration import plan_demonstration, run_demonstration
from seriate.world.scene import build_scene
from seriate.world.state import world_state

FIELDS = ("t", "object_ids", "visible", "units", "colour_context", "motion_context", "skin", "positions",
          "gaze_origin", "gaze_direction")


def same_frame(a: FeatureFrame, b: FeatureFrame) -> bool:
    return all(np.array_equal(np.asarray(getattr(a, k)), np.asarray(getattr(b, k)),
                              equal_nan=np.asarray(getattr(a, k)).dtype.kind == "f") for k in FIELDS)


def same_images(a, b) -> bool:
    return len(a) == len(b) and all(
        np.array_equal(x.rgb, y.rgb) and np.array_equal(x.depth, y.depth) and np.array_equal(x.seg, y.seg)
        for x, y in zip(a, b))


@pytest.fixture()
def scene():
    sc = build_scene(WorldConfig(n_cups=3, seed=0))
    child = sc.robots["child"]
    for side in ("left", "right"):  # the child's hands on the table, in view
        j = ARM_JOINTS[side]
        for name, q in zip((j[0], j[3]), (-0.8, -0.6)):
            p.resetJointState(child.body_id, child.joint_index[name], q, physicsClientId=sc.client)
    yield sc
    sc.close()


def sources(sc, eyes="both"):
    watch = watch_from_scene(sc, eyes)
    return CameraSource(watch, CameraConfig(), sc.dt), CameraSource(watch, CameraConfig(), sc.dt, reuse=False)


def test_still_scene_reuses_images_and_measurement(scene):
    cached, fresh = sources(scene)
    first = cached.render()
    m1 = cached.extract(first)
    again = cached.render()
    assert again is first and cached.reused == 1 and cached.drawn == 1
    assert cached.extract(again) is m1
    assert same_images(again, fresh.render())  # what drawing now gives
    assert same_frame(cached.frame(0.1, cached.extract(again)), fresh.frame(0.1, fresh.extract(fresh.last_images)))
    for im in again:  # handed out more than once: nobody may change them in place
        assert not (im.rgb.flags.writeable or im.depth.flags.writeable or im.seg.flags.writeable)


def _moves(sc):
    """Changes to the scene, each of which must be drawn afresh."""
    cup = sc.cups[0].body_id
    caretaker, child = sc.robots["caretaker"], sc.robots["child"]

    def move_cup():
        pos, orn = p.getBasePositionAndOrientation(cup, physicsClientId=sc.client)
        p.resetBasePositionAndOrientation(cup, (pos[0] + 0.01, pos[1], pos[2]), orn, physicsClientId=sc.client)

    def turn_cup_slightly():  # far below a pixel, yet a different scene
        pos, orn = p.getBasePositionAndOrientation(cup, physicsClientId=sc.client)
        q = p.getQuaternionFromEuler((0.0, 0.0, 1e-9))
        p.resetBasePositionAndOrientation(cup, pos, p.multiplyTransforms((0, 0, 0), orn, (0, 0, 0), q)[1],
                                          physicsClientId=sc.client)

    def caretaker_arm():
        j = caretaker.joint_index[ARM_JOINTS["right"][0]]
        q = p.getJointState(caretaker.body_id, j, physicsClientId=sc.client)[0]
        p.resetJointState(caretaker.body_id, j, q - 0.3, physicsClientId=sc.client)

    def child_head():  # the eyes move: the view changes
        j = child.joint_index["neck_yaw"]
        q = p.getJointState(child.body_id, j, physicsClientId=sc.client)[0]
        p.resetJointState(child.body_id, j, q + 0.05, physicsClientId=sc.client)

    def new_body():
        box_body(sc.client, (0.0, 0.0, sc.table_top_z + 0.05), (0.02, 0.02, 0.02), (0.1, 0.2, 0.9, 1.0))

    return [move_cup, turn_cup_slightly, caretaker_arm, child_head, new_body]


@pytest.mark.parametrize("k", range(5))
def test_a_change_to_the_scene_draws_afresh(scene, k):
    cached, fresh = sources(scene)
    before = cached.render()
    cached.extract(before)
    change = _moves(scene)[k]
    change()
    after = cached.render()
    assert after is not before and cached.drawn == 2 and cached.reused == 0, change.__name__
    assert same_images(after, fresh.render())
    if change.__name__ != "turn_cup_slightly":  # the others are visible
        assert not same_images(after, before), change.__name__
    assert same_frame(cached.frame(0.0, cached.extract(after)), fresh.frame(0.0, fresh.extract(fresh.last_images)))


def test_demonstration_with_pauses_watched_alike_with_and_without_reuse():
    """The caretaker pauses 4 s at each gaze (as for its look sentences; it comes exactly to rest
    after ~2 s): frames where nothing moved are reused (162 of 650), and every frame equals the
    one drawn and measured afresh."""
    sc = build_scene(WorldConfig(n_cups=3, seed=1))
    try:
        cached, fresh = sources(sc, "left")
        pairs = []

        def on_step(s):
            a = cached.poll(s.time)
            b = fresh.poll(s.time)
            assert (a is None) == (b is None)
            if a is not None:
                pairs.append((a, b))

        plan = plan_demonstration("seriation", world_state(sc))
        run_demonstration(sc, plan, on_step=on_step, on_event=lambda kind, s, **kw: 4.0 if kind == "gaze" else None)
    finally:
        sc.close()
    assert len(pairs) > 300
    assert cached.reused > 100 and cached.drawn + cached.reused == len(pairs) == fresh.drawn
    assert all(same_frame(a, b) for a, b in pairs)


def test_recording_keeps_the_parts_poses_of_a_reused_frame_and_reads_a_moved_one(scene):
    from seriate.recording import Tape
    from seriate.recording.capture import SceneCapture

    cached, _ = sources(scene)
    capture = SceneCapture(scene, Tape(), "watching")

    def sample(t):
        f = cached.capture(t)
        capture.sample(t, cached, -1, None, None, f.positions, f.object_ids)
        return capture.phase.samples[-1]

    a = sample(0.0)
    b = sample(0.1)  # nothing moved: the camera reused its images, the recording its poses
    assert cached.last_reused and b.poses is a.poses and b.palms is a.palms
    assert np.array_equal(b.poses, capture.poses())
    cup = scene.cups[1].body_id
    pos, orn = p.getBasePositionAndOrientation(cup, physicsClientId=scene.client)
    p.resetBasePositionAndOrientation(cup, (pos[0], pos[1] + 0.02, pos[2]), orn, physicsClientId=scene.client)
    c = sample(0.2)
    assert not cached.last_reused and c.poses is not a.poses
    assert np.array_equal(c.poses, capture.poses()) and not np.array_equal(c.poses, a.poses)
