"""Acceptance of the eye cameras on the world's scene and the caretaker's demonstration.

One seriation demonstration (5 cups, seed 0) runs with the camera source and the ground-truth
source polled at 30 Hz of simulated time; the tests check the issue's acceptance criteria on
the frames it produced.
"""

import numpy as np
import pybullet as p
import pytest

from seriate.robots import ARM_JOINTS
from seriate.robots.cups import CUP_COLOURS
from seriate.vision import CameraConfig, watch_from_scene
from seriate.vision.eyes import CameraSource
from seriate.vision.ground_truth import GroundTruthSource
from seriate.vision.stream import StreamRecorder, load_stream
from seriate.world.config import WorldConfig
from seriate.world.demonstration import plan_demonstration, run_demonstration
from seriate.world.scene import build_scene
from seriate.world.state import world_state

N_CUPS = 5
CHILD_ARMS_FORWARD = {"shoulder_pitch": -0.8, "elbow": -0.6}  # [rad]: hands on the table, in view


@pytest.fixture(scope="module")
def demo():
    """Frames of one demonstration: per frame the camera and ground-truth FeatureFrames and
    whether each object's outline touches only the scene (table, background) in every eye
    that sees it (fully visible: no hand, arm or other cup on or around it)."""
    scene = build_scene(WorldConfig(n_cups=N_CUPS, seed=0))
    cfg = CameraConfig()
    watch = watch_from_scene(scene)
    cam, gt = CameraSource(watch, cfg, scene.dt), GroundTruthSource(watch, cfg, scene.dt)
    other = cam.lut.n_labels
    rows = []

    def on_step(sc):
        f = cam.poll(sc.time)
        if f is None:
            return
        m = cam.last_measurement
        seen = m.eye_count >= cfg.min_pixels  # (E, L)
        clear = np.all((m.contact_label == other) | ~seen[..., None], axis=(0, 2)) & seen.any(axis=0)
        rows.append((f, gt.capture(sc.time), clear[: f.n]))

    result = run_demonstration(scene, plan_demonstration("seriation", world_state(scene)), on_step=on_step)
    yield rows, result, cam
    scene.close()


def test_demo_ran_and_was_sampled_at_30hz(demo):
    rows, result, _ = demo
    assert result.outcome.matches
    t = np.array([f.t for f, _, _ in rows])
    assert len(rows) > 300
    np.testing.assert_allclose(np.diff(t), 1 / 30, atol=1 / 240 + 1e-9)
    assert all(f.source == "camera" and g.source == "ground_truth" for f, g, _ in rows)


def test_fully_visible_cups_located_within_1cm(demo):
    rows, _, _ = demo
    per_cup = np.zeros(N_CUPS, int)
    worst = 0.0
    for f, g, clear in rows:
        for i in range(N_CUPS):
            if clear[i] and f.visible[i] and g.visible[i]:
                worst = max(worst, float(np.linalg.norm(f.positions[i] - g.positions[i])))
                per_cup[i] += 1
    assert worst < 0.01, worst
    assert (per_cup > 20).all(), per_cup  # every cup was measured, many times


def test_cup_colour_closest_to_true_colour_in_every_frame(demo):
    rows, _, _ = demo
    true = np.array([c[1][:3] for c in CUP_COLOURS])  # all 8 cup colours compete
    n = 0
    for f, _, _ in rows:
        for i in np.flatnonzero(f.visible[:N_CUPS]):
            assert np.argmin(np.linalg.norm(true - f.units[i, 0], axis=1)) == i, (f.t, f.object_ids[i])
            n += 1
    assert n > 1000


def test_moving_cup_has_more_motion_than_static_cups(demo):
    rows, _, _ = demo
    compared = 0
    prev = None
    for f, g, clear in rows:
        speed = np.linalg.norm(g.units[:N_CUPS, 2], axis=1) * CameraConfig().max_speed  # [m/s]
        moving = [i for i in range(N_CUPS) if speed[i] > 0.1 and f.visible[i] and prev is not None and prev.visible[i]]
        static = [i for i in range(N_CUPS) if speed[i] < 0.0025 and f.visible[i] and clear[i]]
        motion = np.linalg.norm(f.units[:N_CUPS, 2], axis=1)
        for i in moving:
            if static:
                assert motion[i] > motion[static].max(), (f.t, i, motion)
                compared += 1
        prev = f
    assert compared > 50


def test_covered_cup_becomes_invisible_within_one_frame(demo):
    rows, _, _ = demo
    gvis = np.array([g.visible[:N_CUPS] for _, g, _ in rows])
    cvis = np.array([f.visible[:N_CUPS] for f, _, _ in rows])
    events = 0
    for i in range(N_CUPS):
        for k in np.flatnonzero(gvis[:-2, i] & ~gvis[1:-1, i] & ~gvis[2:, i]) + 1:  # nested from frame k on
            assert not cvis[k:, i][:2].all(), (i, k)
            assert not cvis[k + 1 : k + 6, i].any(), (i, k, cvis[k - 1 : k + 6, i])
            events += 1
    assert events == N_CUPS - 1  # seriation nests every cup but the largest
    last = rows[-1][0]
    assert last.visible.tolist()[:N_CUPS] == [False] * (N_CUPS - 1) + [True]
    assert np.all(last.units[: N_CUPS - 1] == 0)  # eq. 1: hidden objects' units are zero


def test_caretaker_hands_are_skin_whenever_visible(demo):
    rows, _, _ = demo
    for f, _, _ in rows:
        hands = [f.index("caretaker.left_hand"), f.index("caretaker.right_hand")]
        assert (f.skin[hands] == f.visible[hands]).all(), (f.t, f.skin, f.visible)
        assert not f.skin[:N_CUPS].any()
    assert np.mean([f.visible[hands].all() for f, _, _ in rows]) > 0.8


def test_gaze_ray_given_while_head_in_view(demo):
    rows, _, _ = demo
    with_gaze = [f for f, _, _ in rows if np.all(np.isfinite(f.gaze_origin))]
    assert len(with_gaze) > 0.8 * len(rows)
    for f in with_gaze:
        assert abs(np.linalg.norm(f.gaze_direction) - 1) < 1e-9
        # from the caretaker's head (its side of the table, above it), looking down at the table
        assert f.gaze_origin[0] < 0.0 and f.gaze_origin[2] > 0.72 + 0.2 and f.gaze_direction[2] < 0


def test_demo_stream_replays_identically(demo, tmp_path):
    rows, _, _ = demo
    rec = StreamRecorder()
    for f, _, _ in rows:
        rec.add(f)
    back = load_stream(rec.save(tmp_path / "demo.npz"))
    assert len(back) == len(rows)
    for (a, _, _), b in zip(rows, back):
        np.testing.assert_array_equal(a.units, b.units)
        np.testing.assert_array_equal(a.visible, b.visible)


def test_both_robots_hands_are_skin():
    scene = build_scene(WorldConfig(n_cups=N_CUPS, seed=0))
    try:
        child = scene.robots["child"]
        for side in ("left", "right"):
            j = ARM_JOINTS[side]
            p.resetJointState(child.body_id, child.joint_index[j[0]], CHILD_ARMS_FORWARD["shoulder_pitch"],
                              physicsClientId=scene.client)
            p.resetJointState(child.body_id, child.joint_index[j[3]], CHILD_ARMS_FORWARD["elbow"],
                              physicsClientId=scene.client)
        watch = watch_from_scene(scene)
        for src in (CameraSource(watch, CameraConfig(), scene.dt), GroundTruthSource(watch, CameraConfig(), scene.dt)):
            f = src.capture(scene.time)
            kinds = np.array(f.kinds)
            assert f.visible.all(), (src.label, f.visible)
            assert f.skin[kinds == "hand"].all() and not f.skin[kinds == "cup"].any(), (src.label, f.skin)
    finally:
        scene.close()


def test_record_tool_writes_a_replayable_stream(tmp_path, capsys):
    from seriate.vision.record import main
    from seriate.vision.stream import read_meta

    out = tmp_path / "features.npz"
    assert main(["--out", str(out), "--cups", "2", "--strategy", "pairing", "--source", "ground_truth"]) == 0
    frames = load_stream(out)
    assert len(frames) > 100 and frames[0].source == "replay:ground_truth"
    assert frames[0].object_ids[:2] == ("cup0", "cup1") and not frames[-1].visible[0]  # cup0 nested
    assert read_meta(out)["meta"]["world"]["n_cups"] == 2
    assert "feature stream" in capsys.readouterr().out
    assert main(["--out", str(out), "--source", "sonar"]) == 2  # a bad value: one-line error, code 2
    assert "camera.source" in capsys.readouterr().err
