"""The generated robot and cup descriptions: committed = generated, they load in PyBullet and
Pinocchio without warnings, both agree on every link frame, and names, limits, inertias and
special frames (eye cameras, palms) are as documented in docs/robots.md."""

from __future__ import annotations

import colorsys
import ctypes
import math
import shutil
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pinocchio as pin
import pybullet as p
import pytest

from seriate import robots
from seriate.control.robot_model import RobotModel
from seriate.errors import ConfigError, ModelFileError
from seriate.paths import REPO_ROOT
from seriate.robots import cups, humanoid, loading

URDF_DIR = REPO_ROOT / "urdf"
ROBOT_FILES = (robots.CARETAKER_FILE, robots.CHILD_FILE, robots.ROBOTA_FILE)
ALL_FILES = tuple(robots.all_urdfs())


@pytest.fixture(scope="module")
def client():
    cid = p.connect(p.DIRECT)
    yield cid
    p.disconnect(cid)


def _load(client, rel: str, path: Path | None = None) -> int:
    return loading.load(path or URDF_DIR / rel, fixed_base=not rel.startswith("cups/"),
                        client=client)


def _link_index(client, body: int) -> dict[str, int]:
    return loading.link_indices(body, client)


def _printed(capfd) -> str:
    """What C code printed since the last call: flush C's stdio buffers, then read the fds."""
    ctypes.CDLL(None).fflush(None)
    out, err = capfd.readouterr()
    return (out + err).lower()


def _revolute_names(client, body: int) -> tuple[str, ...]:
    infos = [p.getJointInfo(body, i, physicsClientId=client)
             for i in range(p.getNumJoints(body, physicsClientId=client))]
    return tuple(j[1].decode() for j in infos if j[2] == p.JOINT_REVOLUTE)


# ----------------------------------------------------------------------------- generator


def test_committed_files_equal_generator_output():
    for rel, text in robots.all_urdfs().items():
        path = URDF_DIR / rel
        assert path.is_file(), f"{rel} missing: run python tools/generate_urdf.py"
        assert path.read_text("utf-8") == text, f"{rel} is stale: run python tools/generate_urdf.py"


def test_generator_is_byte_identical_on_rerun(tmp_path):
    def written(d):
        return {f.relative_to(d): f.read_bytes() for f in robots.write_all(d)}

    first, second = written(tmp_path / "a"), written(tmp_path / "b")
    assert first == second
    assert len(first) == 3 + cups.N_CUP_SIZES


def test_child_is_the_caretaker_scaled():
    care = ET.fromstring(robots.caretaker_urdf())
    child = ET.fromstring(robots.child_urdf())
    s = robots.CHILD_SCALE
    cj = {j.get("name"): j for j in care.iter("joint")}
    for j in child.iter("joint"):
        a = np.array(cj[j.get("name")].find("origin").get("xyz").split(), float)
        b = np.array(j.find("origin").get("xyz").split(), float)
        np.testing.assert_allclose(b, s * a, atol=1e-9)
    cm = {ln.get("name"): float(ln.find("inertial/mass").get("value")) for ln in care.iter("link")}
    for ln in child.iter("link"):
        m = float(ln.find("inertial/mass").get("value"))
        assert m == pytest.approx(cm[ln.get("name")] * s**3, rel=1e-6)


# ----------------------------------------------------------------------------- loading


@pytest.mark.parametrize("rel", ALL_FILES)
def test_loads_in_pybullet_and_pinocchio_without_warnings(client, rel, capfd):
    _printed(capfd)
    body = _load(client, rel)
    model = pin.buildModelFromUrdf(str(URDF_DIR / rel))
    text = _printed(capfd)
    assert "warning" not in text and "error" not in text and "inertia" not in text, text
    assert p.getNumJoints(body, physicsClientId=client) >= model.nq
    p.removeBody(body, physicsClientId=client)


def test_warning_check_catches_a_bad_inertia(client, tmp_path, capfd):
    """The check above is live: PyBullet does print on a bad inertia tensor."""
    bad = tmp_path / "bad.urdf"
    text = (URDF_DIR / robots.ROBOTA_FILE).read_text("utf-8")
    bad.write_text(text.replace('ixx="', 'ixx="-'), "utf-8")
    _printed(capfd)
    p.removeBody(_load(client, robots.ROBOTA_FILE, bad), physicsClientId=client)
    assert "bad inertia" in _printed(capfd)


def test_robot_model_loads_each_robot():
    for rel in ROBOT_FILES:
        rm = RobotModel.from_urdf(URDF_DIR / rel)
        want = robots.HUMANOID_JOINTS if rel.startswith("humanoid") else robots.ROBOTA_JOINTS
        assert sorted(rm.joint_names) == sorted(want)
        assert np.all(rm.q_min < rm.q_max) and np.all(rm.v_max > 0)


def test_truncated_or_missing_urdf_raises_model_file_error(tmp_path):
    src = URDF_DIR / robots.CHILD_FILE
    cut = tmp_path / "child_truncated.urdf"
    cut.write_bytes(src.read_bytes()[: len(src.read_bytes()) // 2])
    with pytest.raises(ModelFileError, match="malformed"):
        RobotModel.from_urdf(cut)
    with pytest.raises(ModelFileError, match="does not exist"):
        RobotModel.from_urdf(tmp_path / "nope.urdf")
    shutil.copy(src, tmp_path / "ok.urdf")
    assert len(RobotModel.from_urdf(tmp_path / "ok.urdf").joint_names) == 30


def test_pybullet_loader_raises_model_file_error(client, tmp_path):
    src = URDF_DIR / robots.cup_file(0)
    cut = tmp_path / "cup_truncated.urdf"
    cut.write_bytes(src.read_bytes()[:300])
    with pytest.raises(ModelFileError, match="malformed"):
        loading.load(cut, fixed_base=False, client=client)
    with pytest.raises(ModelFileError, match="does not exist"):
        loading.load(tmp_path / "nope.urdf", fixed_base=False, client=client)
    body = loading.load(src, (1.0, 2.0, 0.5), fixed_base=False, client=client)
    pos, rot = loading.link_frame(body, -1, client)  # the link frame, not the centre of mass
    np.testing.assert_allclose(pos, (1.0, 2.0, 0.5), atol=1e-12)
    np.testing.assert_allclose(rot, np.eye(3), atol=1e-12)
    p.removeBody(body, physicsClientId=client)


# ----------------------------------------------------------------------------- names, limits


@pytest.mark.parametrize("rel", [robots.CARETAKER_FILE, robots.CHILD_FILE])
def test_humanoid_names(client, rel):
    body = _load(client, rel)
    names = _revolute_names(client, body)
    assert len(names) == 30 and names == robots.HUMANOID_JOINTS
    assert len(set(names)) == 30
    links = _link_index(client, body)
    assert links[robots.BASE_LINK] == -1 and robots.BASE_LINK == "pelvis"
    want = {"torso", "head", "left_eye", "right_eye", "left_hand", "right_hand", "left_palm",
            "right_palm"}
    assert want <= set(links)
    for side in humanoid.SIDES:
        info = p.getJointInfo(body, links[robots.HAND_LINK[side]], physicsClientId=client)
        assert info[1].decode() == f"{side}_wrist_roll"
        assert robots.ARM_JOINTS[side][-1] == f"{side}_wrist_roll"
    groups = (robots.TRUNK_JOINTS + robots.HEAD_JOINTS + sum(robots.EYE_JOINTS.values(), ())
              + sum(robots.ARM_JOINTS.values(), ()) + sum(robots.LEG_JOINTS.values(), ()))
    assert sorted(groups) == sorted(robots.HUMANOID_JOINTS)
    assert [len(robots.ARM_JOINTS[s]) for s in humanoid.SIDES] == [7, 7]
    p.removeBody(body, physicsClientId=client)


def test_robota_names(client):
    body = _load(client, robots.ROBOTA_FILE)
    assert _revolute_names(client, body) == robots.ROBOTA_JOINTS
    links = _link_index(client, body)
    assert links["base"] == -1 and "hand" in links
    p.removeBody(body, physicsClientId=client)


@pytest.mark.parametrize("rel", ROBOT_FILES)
def test_joint_limits_plausible(rel):
    root = ET.parse(URDF_DIR / rel).getroot()
    revolute = [j for j in root.iter("joint") if j.get("type") == "revolute"]
    assert revolute
    for j in revolute:
        lim = j.find("limit")
        lo, hi = float(lim.get("lower")), float(lim.get("upper"))
        effort, vel = float(lim.get("effort")), float(lim.get("velocity"))
        assert -math.pi <= lo < hi <= math.pi, j.get("name")
        assert 0.0 < effort <= 500.0 and 0.5 <= vel <= 20.0, j.get("name")
        axis = np.array(j.find("axis").get("xyz").split(), float)
        assert abs(np.linalg.norm(axis) - 1.0) < 1e-9


@pytest.mark.parametrize("rel", ALL_FILES)
def test_masses_and_inertias_physical(rel):
    root = ET.parse(URDF_DIR / rel).getroot()
    total = 0.0
    for link in root.iter("link"):
        m = float(link.find("inertial/mass").get("value"))
        a = {k: float(v) for k, v in link.find("inertial/inertia").attrib.items()}
        t = np.array([[a["ixx"], a["ixy"], a["ixz"]], [a["ixy"], a["iyy"], a["iyz"]],
                      [a["ixz"], a["iyz"], a["izz"]]])
        ev = np.linalg.eigvalsh(t)
        assert m > 0 and ev.min() > 0, link.get("name")
        # principal moments of a real body obey the triangle inequality
        assert ev[0] + ev[1] >= ev[2] * (1 - 1e-9), link.get("name")
        total += m
    if rel == robots.CARETAKER_FILE:
        assert 55.0 < total < 90.0
    elif rel == robots.CHILD_FILE:
        assert 10.0 < total < 22.0
    elif rel == robots.ROBOTA_FILE:
        assert 0.05 < total < 0.5
    else:
        assert 0.015 <= total <= 0.065


# ----------------------------------------------------------------------------- forward kinematics


@pytest.mark.parametrize("rel", ROBOT_FILES)
def test_pybullet_and_pinocchio_agree_on_every_link_frame(client, rel):
    body = _load(client, rel)
    model = pin.buildModelFromUrdf(str(URDF_DIR / rel))
    data = model.createData()
    links = _link_index(client, body)
    assert len(links) == model.nbodies or len(links) <= model.nframes
    joints = {p.getJointInfo(body, i, physicsClientId=client)[1].decode(): i
              for i in range(p.getNumJoints(body, physicsClientId=client))}
    rng = np.random.default_rng(20261212)
    worst_pos = worst_rot = 0.0
    for _ in range(100):
        q = rng.uniform(model.lowerPositionLimit, model.upperPositionLimit)
        for jid in range(1, model.njoints):
            p.resetJointState(body, joints[model.names[jid]], q[model.joints[jid].idx_q],
                              physicsClientId=client)
        pin.framesForwardKinematics(model, data, q)
        for name, idx in links.items():
            oMf = data.oMf[model.getFrameId(name, pin.BODY)]
            pos, r_pb = loading.link_frame(body, idx, client)
            worst_pos = max(worst_pos, float(np.abs(pos - oMf.translation).max()))
            worst_rot = max(worst_rot, float(np.linalg.norm(pin.log3(r_pb.T @ oMf.rotation))))
    assert worst_pos < 1e-6 and worst_rot < 1e-6, (worst_pos, worst_rot)
    p.removeBody(body, physicsClientId=client)


# ----------------------------------------------------------------------------- special frames


def _inside(shape, point) -> bool:
    from seriate.robots.urdf_writer import rpy_matrix

    local = rpy_matrix(shape.rpy).T @ (np.asarray(point) - np.array(shape.xyz))
    if shape.kind == "sphere":
        return bool(np.linalg.norm(local) < shape.size[0])
    if shape.kind == "cylinder":
        radial = math.hypot(local[0], local[1])
        return bool(radial < shape.size[0] and abs(local[2]) < shape.size[1] / 2)
    return bool(np.all(np.abs(local) < np.array(shape.size) / 2))


@pytest.mark.parametrize("scale", [robots.CARETAKER_SCALE, robots.CHILD_SCALE])
def test_eye_frames_are_cameras_outside_the_head(scale):
    model = pin.buildModelFromUrdf(str(URDF_DIR / (robots.CARETAKER_FILE if scale == 1.0
                                                   else robots.CHILD_FILE)))
    data = model.createData()
    robot = humanoid.build(scale)
    rng = np.random.default_rng(7)
    head_links = ("head", "left_eye", "right_eye")
    for trial in range(20):
        q = np.zeros(model.nq) if trial == 0 else rng.uniform(model.lowerPositionLimit,
                                                              model.upperPositionLimit)
        pin.framesForwardKinematics(model, data, q)
        for side in humanoid.SIDES:
            eye = data.oMf[model.getFrameId(robots.EYE_LINK[side])]
            if trial == 0:  # zero pose: looking straight ahead (+X), image up = +Z
                np.testing.assert_allclose(eye.rotation, np.eye(3), atol=1e-12)
                assert eye.translation[0] > 0
                assert np.sign(eye.translation[1]) == (1 if side == "left" else -1)
            for link in robot.links:
                if link.name not in head_links:
                    continue
                oMl = data.oMf[model.getFrameId(link.name)]
                local = oMl.actInv(eye.translation)
                for shape in link.visuals + link.collisions:
                    assert not _inside(shape, local), (side, link.name, shape)


def test_eye_pan_and_tilt_turn_the_optical_axis_as_documented():
    model = pin.buildModelFromUrdf(str(URDF_DIR / robots.CHILD_FILE))
    data = model.createData()
    q = np.zeros(model.nq)
    q[model.joints[model.getJointId("left_eye_pan")].idx_q] = 0.3
    q[model.joints[model.getJointId("left_eye_tilt")].idx_q] = 0.2
    pin.framesForwardKinematics(model, data, q)
    axis = data.oMf[model.getFrameId("left_eye")].rotation[:, 0]
    assert axis[1] > 0.25 and axis[2] < -0.15  # + pan looks left, + tilt looks down


def test_palm_frames_face_the_body_in_the_zero_pose():
    model = pin.buildModelFromUrdf(str(URDF_DIR / robots.CARETAKER_FILE))
    data = model.createData()
    pin.framesForwardKinematics(model, data, np.zeros(model.nq))
    for side, sign in (("left", 1.0), ("right", -1.0)):
        palm = data.oMf[model.getFrameId(robots.PALM_LINK[side])]
        hand = data.oMf[model.getFrameId(robots.HAND_LINK[side])]
        np.testing.assert_allclose(palm.rotation[:, 0], [0, -sign, 0], atol=1e-12)  # approach
        np.testing.assert_allclose(palm.rotation[:, 2], [0, 0, -1], atol=1e-12)  # fingertips
        assert hand.translation[2] > palm.translation[2]  # the palm centre is below the wrist
        assert abs(palm.translation[1]) < abs(hand.translation[1])  # on the body side


def _z_extent(shape, oMl) -> tuple[float, float]:
    """Lowest and highest z [m] of a visual shape, its link at pose ``oMl``."""
    from seriate.robots.urdf_writer import rpy_matrix

    r = oMl.rotation @ rpy_matrix(shape.rpy)
    c = oMl.act(np.array(shape.xyz))[2]
    if shape.kind == "sphere":
        half = shape.size[0]
    elif shape.kind == "box":
        half = float(np.abs(r[2]) @ (np.array(shape.size) / 2))
    else:  # cylinder along local z
        rad, length = shape.size
        half = abs(r[2, 2]) * length / 2 + math.hypot(r[2, 0], r[2, 1]) * rad
    return c - half, c + half


@pytest.mark.parametrize("rel,scale", [(robots.CARETAKER_FILE, 1.0), (robots.CHILD_FILE, 0.6)])
def test_standing_height(rel, scale):
    model = pin.buildModelFromUrdf(str(URDF_DIR / rel))
    data = model.createData()
    pin.framesForwardKinematics(model, data, np.zeros(model.nq))
    lo, hi = [], []
    for link in humanoid.build(scale).links:
        for shape in link.visuals:
            a, b = _z_extent(shape, data.oMf[model.getFrameId(link.name)])
            lo.append(a)
            hi.append(b)
    assert -min(lo) == pytest.approx(scale * humanoid.AdultDimensions().hip_height, abs=1e-9)
    height = max(hi) - min(lo)
    assert height == pytest.approx(robots.standing_height(scale), abs=1e-9)
    assert height == pytest.approx(1.7 * scale, rel=0.01)


def test_hands_are_skin_coloured():
    root = ET.fromstring(robots.child_urdf())
    mats = {m.get("name"): m.find("color").get("rgba") for m in root.findall("material")}
    for side in humanoid.SIDES:
        link = next(ln for ln in root.iter("link") if ln.get("name") == robots.HAND_LINK[side])
        names = {v.find("material").get("name") for v in link.findall("visual")}
        assert names == {"skin"}
        np.testing.assert_allclose(np.array(mats["skin"].split(), float), robots.SKIN_RGBA)


# ----------------------------------------------------------------------------- cups


@pytest.mark.parametrize("k", range(cups.N_CUP_SIZES))
def test_cup_file_matches_its_spec(client, k):
    spec = robots.cup_spec(k)
    body = _load(client, robots.cup_file(k))
    shapes = p.getCollisionShapeData(body, -1, physicsClientId=client)
    assert len(shapes) == cups.N_FLOOR_BOXES + spec.n_walls and spec.n_walls >= 16
    assert all(s[2] == p.GEOM_BOX for s in shapes)  # box-box pairs only: no GJK
    lo, hi = (np.array(v) for v in p.getAABB(body, -1, physicsClientId=client))
    # getAABB adds PyBullet's collision margins (~2 mm) on every side
    assert spec.height < hi[2] - lo[2] < spec.height + 0.005
    assert spec.rim_radius < (hi[0] - lo[0]) / 2 < spec.rim_radius + 0.004
    assert p.getDynamicsInfo(body, -1, physicsClientId=client)[0] == pytest.approx(spec.mass)
    model = pin.buildModelFromUrdf(str(URDF_DIR / robots.cup_file(k)))
    assert model.nq == 0 and model.existFrame(spec.name)
    p.removeBody(body, physicsClientId=client)


def test_cup_sizes_nest_with_clearance():
    for k in range(cups.N_CUP_SIZES):
        s = robots.cup_spec(k)
        assert s.base_radius < s.rim_radius  # taper: wider at the rim
        assert 2.0 <= math.degrees(s.taper) <= 10.0
        assert 0.045 <= 2 * s.rim_radius <= 0.135 and 0.035 <= s.height <= 0.085
        for j in range(k + 1, cups.N_CUP_SIZES):
            t = robots.cup_spec(j)
            assert cups.nesting_clearance(k, j) >= cups.MIN_CLEARANCE, (k, j)
            # standing on the floor of j with PyBullet's ~1 mm of contact margin, k's rim is
            # at least 1 mm below j's rim
            assert t.floor_top + 0.001 + s.height < t.height - 0.001, (k, j)
            # upright on k, j's bottom edge covers k's rim
            assert t.base_radius > s.rim_radius + 0.001, (k, j)
    with pytest.raises(ConfigError, match="0..7"):
        robots.cup_spec(cups.N_CUP_SIZES)
    with pytest.raises(ConfigError):
        robots.cup_spec(-1)
    with pytest.raises(ConfigError):
        humanoid.build(5.0)


def test_cup_colours_distinct_saturated_not_skin():
    skin_h, skin_s, _ = colorsys.rgb_to_hsv(*robots.SKIN_RGBA[:3])
    rgbs = [np.array(robots.cup_spec(k).rgba[:3]) for k in range(cups.N_CUP_SIZES)]
    assert len({robots.cup_spec(k).colour for k in range(cups.N_CUP_SIZES)}) == cups.N_CUP_SIZES
    for i, c in enumerate(rgbs):
        h, s, v = colorsys.rgb_to_hsv(*c)
        assert s >= 0.85 and v >= 0.6, c
        assert s - skin_s > 0.4  # skin is a pale colour; every cup is far more saturated
        hue_gap = min(abs(h - skin_h), 1 - abs(h - skin_h)) * 360
        assert hue_gap >= 15.0, (c, hue_gap)  # not orange, beige or skin pink
        for d in rgbs[i + 1 :]:
            assert np.linalg.norm(c - d) >= 0.3


def _frame_after(rel: str, moves: dict[str, float], frame: str):
    model = pin.buildModelFromUrdf(str(URDF_DIR / rel))
    data = model.createData()
    q = np.zeros(model.nq)
    for name, value in moves.items():
        q[model.joints[model.getJointId(name)].idx_q] = value
    pin.framesForwardKinematics(model, data, q)
    return data.oMf[model.getFrameId(frame)]


@pytest.mark.parametrize(
    "rel,moves,frame,origin_of,check",
    [
        # the signs docs/robots.md documents
        (robots.CHILD_FILE, {"left_shoulder_pitch": -1.5}, "left_hand", "left_shoulder_pitch_link",
         lambda d: d[0] > 0.2 and abs(d[2]) < 0.05),  # raised forward to horizontal
        (robots.CHILD_FILE, {"right_shoulder_pitch": -1.5}, "right_hand",
         "right_shoulder_pitch_link", lambda d: d[0] > 0.2),
        (robots.CHILD_FILE, {"left_shoulder_roll": 1.5}, "left_hand", "left_shoulder_pitch_link",
         lambda d: d[1] > 0.2),  # abducted to the left
        (robots.CHILD_FILE, {"right_shoulder_roll": -1.5}, "right_hand",
         "right_shoulder_pitch_link", lambda d: d[1] < -0.2),  # abducted to the right
        (robots.CHILD_FILE, {"left_elbow": -1.5}, "left_hand", "left_forearm",
         lambda d: d[0] > 0.05),  # forearm bent forward
        (robots.CHILD_FILE, {"torso_pitch": 0.5}, "head", "torso_yaw_link",
         lambda d: d[0] > 0.1),  # leans forward
        (robots.CHILD_FILE, {"neck_yaw": 0.5}, "left_eye", "head",
         lambda d: d[1] > 0.03),  # turning left moves the eyes to the left
        (robots.ROBOTA_FILE, {"shoulder_flexion": 1.5}, "hand", "base",
         lambda d: d[0] > 0.15),
        (robots.ROBOTA_FILE, {"shoulder_abduction": 1.5}, "hand", "base",
         lambda d: d[1] < -0.15),  # right arm: away from the body
        (robots.ROBOTA_FILE, {"elbow_flexion": 1.5}, "hand", "forearm",
         lambda d: d[0] > 0.05),
    ],
)
def test_documented_joint_directions(rel, moves, frame, origin_of, check):
    d = _frame_after(rel, moves, frame).translation
    d = d - _frame_after(rel, moves, origin_of).translation
    assert check(d), d
