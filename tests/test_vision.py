"""Eye cameras and feature channels on the synthetic probe scene (no seriate.world needed)."""

import math

import numpy as np
import pybullet as p
import pytest

from seriate.errors import DataFileError, SeriateError
from seriate.vision import CameraConfig, VisionError
from seriate.vision.camera import EyeCamera, check_frame_rate
from seriate.vision.eyes import CameraSource
from seriate.vision.features import SegLut, is_skin, silhouette_shape
from seriate.vision.ground_truth import GroundTruthSource
from seriate.vision.probe_scene import CUP_COLOURS, TABLE_Z, build_probe_scene
from seriate.vision.stream import StreamRecorder, load_stream, read_meta, replay, save_stream

DT = 1.0 / 240.0


@pytest.fixture(scope="module")
def scene():
    s = build_probe_scene()
    yield s
    s.close()


@pytest.fixture
def sources(scene):
    cfg = CameraConfig()
    return CameraSource(scene.watch(), cfg, DT), GroundTruthSource(scene.watch(), cfg, DT)


def _cups(frame):
    return [i for i, k in enumerate(frame.kinds) if k == "cup"]


def test_frame_shapes_and_ranges(sources):
    cam, gt = sources
    for src in (cam, gt):
        f = src.capture(0.0)
        n = f.n
        assert f.units.shape == (n, 6, 3) and f.colour_context.shape == (n, 3)
        assert f.motion_context.shape == (n, 3) and f.positions.shape == (n, 3)
        assert f.visible.dtype == bool and f.skin.dtype == bool
        assert np.all((f.units >= 0) & (f.units <= 1))
        assert np.all((f.colour_context >= 0) & (f.colour_context <= 1))
        assert f.visible.all(), (src.label, f.visible)
    assert cam.capture(0.0).source == "camera" and gt.capture(0.0).source == "ground_truth"


def test_cup_location_within_1cm_of_ground_truth(sources):
    cam, gt = sources
    f, g = cam.capture(0.0), gt.capture(0.0)
    cups = _cups(f)
    err = np.linalg.norm(f.positions[cups] - g.positions[cups], axis=1)
    assert err.max() < 0.01, err
    # the location units decode back to the positions over the documented workspace box
    lo, hi = np.array(cam.cfg.workspace_min), np.array(cam.cfg.workspace_max)
    np.testing.assert_allclose(lo + f.units[cups, 1] * (hi - lo), f.positions[cups], atol=1e-9)


def test_cup_colour_closest_to_its_true_colour(sources):
    cam, _ = sources
    f = cam.capture(0.0)
    true = np.array([c[:3] for c in CUP_COLOURS[: len(_cups(f))]])
    for i in _cups(f):
        d = np.linalg.norm(true - f.units[i, 0], axis=1)
        assert np.argmin(d) == i, (f.object_ids[i], f.units[i, 0])


def test_hands_are_skin_and_cups_are_not(sources):
    for src in sources:
        f = src.capture(0.0)
        kinds = np.array(f.kinds)
        assert f.skin[kinds == "hand"].all(), (src.label, f.skin)
        assert not f.skin[kinds == "cup"].any(), (src.label, f.skin)


def test_skin_classifier_ignores_brightness_and_refuses_saturated_colours():
    cfg = CameraConfig()
    skin = np.array([0.93, 0.74, 0.60])
    cols = np.array([skin, 0.55 * skin, *[c[:3] for c in CUP_COLOURS], [0.5, 0.5, 0.5], [1, 1, 1], [0, 0, 0]])
    assert is_skin(cols, cfg).tolist() == [True, True] + [False] * (len(CUP_COLOURS) + 3)


def test_moving_cup_has_more_motion_than_static_cups(scene, sources):
    cam, gt = sources
    ref = scene.cups[2]
    (x0, y0, z0), orn = p.getBasePositionAndOrientation(ref.body_id, physicsClientId=scene.client)
    frames = []
    try:
        for k in range(4):  # 0.2 m/s along y, one frame every 1/30 s
            t = k / 30.0
            scene.move(ref, (x0, y0 + 0.2 * t, z0), orn)
            frames.append(cam.capture(t))
    finally:
        scene.move(ref, (x0, y0, z0), orn)
    for f in frames[1:]:
        motion = f.units[:, 2].sum(axis=1)
        i = f.index("cup2")
        others = [j for j in _cups(f) if j != i]
        assert motion[i] > motion[others].max() + 0.1, motion
        assert abs(f.units[i, 2, 1] - 0.2 / cam.cfg.max_speed) < 0.1  # |v_y| / max_speed
        np.testing.assert_allclose(f.motion_context[i], f.units[f.visible, 2].mean(axis=0))
    assert np.all(frames[0].units[:, 2] == 0)  # first frame: no previous frame, no motion


def test_cup_covered_by_inverted_cup_is_invisible_next_frame(scene, sources):
    cam, gt = sources
    small, big = scene.cups[0], scene.cups[4]
    pos0 = p.getBasePositionAndOrientation(big.body_id, physicsClientId=scene.client)
    (sx, sy, _), _ = p.getBasePositionAndOrientation(small.body_id, physicsClientId=scene.client)
    assert cam.capture(0.0).visible[0]
    try:
        scene.move(big, (sx, sy, TABLE_Z + big.height + 0.001), p.getQuaternionFromEuler((math.pi, 0, 0)))
        f, g = cam.capture(1 / 30), gt.capture(1 / 30)
    finally:
        scene.move(big, *pos0)
    for fr in (f, g):
        assert not fr.visible[0] and fr.visible[4], (fr.source, fr.visible)
        assert np.all(fr.units[0] == 0) and np.all(fr.colour_context[0] == 0)
        assert np.isnan(fr.positions[0]).all()


def test_cup_nested_in_larger_cup_is_invisible(scene, sources):
    cam, gt = sources
    small, big = scene.cups[0], scene.cups[4]
    pos0 = p.getBasePositionAndOrientation(small.body_id, physicsClientId=scene.client)
    (bx, by, bz), _ = p.getBasePositionAndOrientation(big.body_id, physicsClientId=scene.client)
    try:
        scene.move(small, (bx, by, bz + 0.0045))
        f, g = cam.capture(0.0), gt.capture(0.0)
    finally:
        scene.move(small, *pos0)
    for fr in (f, g):
        assert not fr.visible[0] and fr.visible[1:].all(), (fr.source, fr.visible)


def test_out_of_view_object_is_invisible(scene, sources):
    cam, gt = sources
    hand = scene.hands[0]
    pos0 = p.getBasePositionAndOrientation(hand.body_id, physicsClientId=scene.client)
    try:
        scene.move(hand, (0.0, -2.0, TABLE_Z + 0.1))  # behind the eyes
        f, g = cam.capture(0.0), gt.capture(0.0)
    finally:
        scene.move(hand, *pos0)
    i = f.index(hand.object_id)
    assert not f.visible[i] and not g.visible[i] and not f.skin[i]


def test_poll_samples_at_the_frame_rate(sources):
    cam, _ = sources
    times = [k * DT for k in range(241) if cam.poll(k * DT) is not None]
    assert len(times) == 31  # 30 Hz over 1 s of 240 Hz steps, both ends included
    np.testing.assert_allclose(np.diff(times), 1 / 30, atol=1e-9)


@pytest.mark.parametrize("w,h", [(0, 96), (128, -1), (0, 0)])
def test_bad_resolution_is_refused(scene, w, h):
    cfg = CameraConfig(width=w, height=h)
    eye = scene.eyes[0]
    with pytest.raises(VisionError, match="resolution"):
        EyeCamera(scene.client, eye.body_id, eye.link_index, eye.name, cfg)
    for source in (CameraSource, GroundTruthSource):
        with pytest.raises(VisionError, match="resolution"):
            source(scene.watch(), cfg, DT)


def test_frame_rate_above_simulation_rate_is_refused(scene):
    with pytest.raises(VisionError, match="above the simulation rate"):
        check_frame_rate(300.0, DT)
    with pytest.raises(VisionError):
        CameraSource(scene.watch(), CameraConfig(fps=241.0), DT)
    check_frame_rate(240.0, DT)


def test_nan_camera_pose_is_refused(scene, sources):
    eye = scene.eyes[0]
    pos0 = p.getBasePositionAndOrientation(eye.body_id, physicsClientId=scene.client)
    cam, _ = sources
    try:
        scene.move(eye, (math.nan, pos0[0][1], pos0[0][2]), pos0[1])
        with pytest.raises(VisionError, match="not finite"):
            cam.capture(0.0)
        scene.move(eye, pos0[0], (math.nan, 0.0, 0.0, 1.0))
        with pytest.raises(VisionError, match="not finite"):
            cam.render()
    finally:
        scene.move(eye, *pos0)
    cam.render()


def test_eye_inside_geometry_is_refused(scene):
    eye = scene.eyes[0]
    pos0 = p.getBasePositionAndOrientation(eye.body_id, physicsClientId=scene.client)
    cam = EyeCamera(scene.client, eye.body_id, -1, eye.name, CameraConfig())
    hand = p.getBasePositionAndOrientation(scene.hands[0].body_id, physicsClientId=scene.client)[0]
    try:
        scene.move(eye, hand, pos0[1])  # inside the hand box
        with pytest.raises(VisionError, match="inside"):
            cam.render()
        scene.move(eye, (hand[0], hand[1] - 0.02, hand[2]), p.getQuaternionFromEuler((0, 0, math.pi / 2)))
        with pytest.raises(VisionError, match="near_clearance"):  # 5 mm in front of its face
            cam.render()
    finally:
        scene.move(eye, *pos0)
    cam.render()


def test_errors_are_seriate_errors():
    assert issubclass(VisionError, SeriateError)


def test_stream_record_and_replay_round_trip(tmp_path, scene, sources):
    cam, _ = sources
    rec = StreamRecorder(meta={"camera": {"width": 128}})
    for k in range(3):
        rec.add(cam.capture(k / 30))
    path = rec.save(tmp_path / "s.npz")
    back = load_stream(path)
    assert len(back) == 3 and read_meta(path)["meta"] == {"camera": {"width": 128}}
    for a, b in zip(rec.frames, back):
        assert b.source == "replay:camera" and b.object_ids == a.object_ids and b.kinds == a.kinds
        assert b.t == a.t
        for name in ("visible", "units", "colour_context", "motion_context", "skin", "positions",
                     "gaze_origin", "gaze_direction"):
            np.testing.assert_array_equal(getattr(b, name), getattr(a, name))
    assert [f.t for f in replay(path)] == [f.t for f in rec.frames]


def test_stream_bad_files_are_refused(tmp_path, sources):
    cam, _ = sources
    with pytest.raises(DataFileError, match="does not exist"):
        load_stream(tmp_path / "missing.npz")
    bad = tmp_path / "bad.npz"
    bad.write_bytes(b"not a zip")
    with pytest.raises(DataFileError, match="truncated"):
        load_stream(bad)
    good = save_stream(tmp_path / "g.npz", [cam.capture(0.0)])
    data = good.read_bytes()
    cut = tmp_path / "cut.npz"
    cut.write_bytes(data[: len(data) // 2])
    with pytest.raises(DataFileError):
        load_stream(cut)
    with pytest.raises(DataFileError, match="at least one frame"):
        save_stream(tmp_path / "e.npz", [])
    other = np.load(good)
    arrays = {k: other[k] for k in other.files}
    arrays["units"] = arrays["units"][:, :2]
    np.savez(tmp_path / "shape.npz", **arrays)
    with pytest.raises(DataFileError, match="shape"):
        load_stream(tmp_path / "shape.npz")


def test_silhouette_shape_of_known_figures():
    dirs = np.deg2rad(np.arange(6) * 60.0)
    # disc of radius R: round (no orientation), compactness pi / (2 sqrt 3)
    R = 20.0
    o, e, c = silhouette_shape(np.array([np.pi * R**2]), np.array([R**2 / 4]), np.array([0.0]),
                               np.array([R**2 / 4]), np.full((1, 6), R))
    assert e[0] < 1e-12 and np.allclose(o, 0) and abs(c[0] - np.pi / (2 * np.sqrt(3))) < 1e-9
    # a 40 x 10 rectangle rotated by 30 deg: axis at 30 deg, elongation 1 - 1/16
    a, b, th = 40.0, 10.0, np.deg2rad(30)
    Rm = np.array([[np.cos(th), -np.sin(th)], [np.sin(th), np.cos(th)]])
    cov = Rm @ np.diag([a**2 / 12, b**2 / 12]) @ Rm.T
    corners = np.array([(x, y) for x in (-a / 2, a / 2) for y in (-b / 2, b / 2)]) @ Rm.T
    h = (corners @ np.stack([np.cos(dirs), np.sin(dirs)])).max(axis=0)[None]
    o, e, c = silhouette_shape(np.array([a * b]), cov[0, 0:1], cov[0, 1:2], cov[1, 1:2], h)
    assert abs(e[0] - (1 - 1 / 16)) < 1e-9
    np.testing.assert_allclose(o[0], e[0] * np.array([np.cos(2 * th), np.sin(2 * th)]), atol=1e-9)
    assert 0.5 < c[0] <= 1.0
    assert np.all(silhouette_shape(np.zeros(1), np.zeros(1), np.zeros(1), np.zeros(1), np.zeros((1, 6)))[1] == 0)


def test_seg_lut_maps_body_and_link():
    lut = SegLut([[(3, -1)], [(5, 18)], [(5, 26), (5, 5)]], 2)
    seg = np.array([-1, 3, 5, 5 + (19 << 24), 5 + (27 << 24), 5 + (6 << 24), 3 + (1 << 24), 4, 9000])
    assert lut(seg).tolist() == [3, 0, 3, 1, 2, 2, 3, 3, 3]


@pytest.mark.parametrize(
    "key,value,needle",
    [
        ("camera.width", 0, "camera.width"),
        ("camera.height", -1, "camera.height"),
        ("camera.fps", 0.0, "camera.fps"),
        ("camera.workspace_min", [1.0, 1.0, 1.0], "below camera.workspace_max"),
        ("camera.workspace_max", [1.0, 1.0], "three finite numbers"),
        ("camera.near_clearance", 0.005, "at least camera.near"),
        ("camera.source", "sonar", "one of"),
    ],
)
def test_bad_camera_configuration_is_refused(key, value, needle):
    from seriate.config import load_config
    from seriate.errors import ConfigError

    with pytest.raises(ConfigError, match=needle):
        load_config(overrides={key: value})


def test_one_eye_sees_as_two(scene, sources):
    import dataclasses

    cam, gt = sources
    one = CameraSource(dataclasses.replace(scene.watch(), child_eyes=scene.watch().child_eyes[:1]), CameraConfig(), DT)
    f1, f2, g = one.capture(0.0), cam.capture(0.0), gt.capture(0.0)
    assert len(one.cameras) == 1 and f1.visible[:7].all() and f2.visible[:7].all()  # the child's hands: image edge
    cups = _cups(f1)
    assert np.linalg.norm(f1.positions[cups] - g.positions[cups], axis=1).max() < 0.01
    np.testing.assert_allclose(f1.units[cups, 0], f2.units[cups, 0], atol=0.05)


def test_counted_labels_are_counted_per_eye_and_not_measured(scene, sources):
    """The caretaker's head (the label after the objects) is only counted: its pixels per eye are
    the mask's own, and the objects' measurements are those of an extractor that measured it."""
    from seriate.vision.features import FeatureExtractor

    cam, _ = sources
    images = cam.render()
    m = cam.extractor.measure(images)
    head = cam.head_label
    for k, im in enumerate(images):
        assert m.counted[k, 0] == int(np.count_nonzero(cam.lut(im.seg) == head))
    assert m.counted.min() > 100 and m.eye_count.shape[1] == head  # the head in view; objects only
    full = SegLut.__new__(SegLut)
    full.__dict__.update(cam.lut.__dict__, n_measured=head + 1, n_counted=0)
    ex = FeatureExtractor(full, cam.rays, cam.cfg.near, cam.cfg.far, cam.radius, cam.container,
                          cam.cfg.min_pixels, len(images))
    ref = ex.measure(images)
    assert (ref.eye_count[:, head] == m.counted[:, 0]).all()
    for name in ("count", "colour", "centre", "extent", "taper", "orient", "compactness", "visible"):
        assert np.array_equal(getattr(ref, name)[:head], getattr(m, name), equal_nan=name != "visible"), name


def test_seg_lut_refuses_more_measured_and_counted_labels_than_groups():
    with pytest.raises(VisionError, match="counted"):
        SegLut([[(3, -1)], [(5, 18)]], 1, n_measured=2, n_counted=1)
