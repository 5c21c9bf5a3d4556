"""The damped least-squares solver behind the caretaker's motion primitives, and make_solver."""

import numpy as np
import pytest

from seriate.control.base import Targets
from seriate.control.dls import DLSSolver, _gaze
from seriate.control.factory import make_solver
from seriate.control.primitives import PALM_DOWN, level, min_jerk, palm_down
from seriate.control.robot_model import RobotModel
from seriate.control.tasks import gaze_task
from seriate.errors import ConfigError, ControlError
from seriate.paths import urdf_dir
from seriate.robots import ARM_JOINTS, EYE_JOINTS, HEAD_JOINTS, TRUNK_JOINTS

ARM = TRUNK_JOINTS + ARM_JOINTS["right"]
GAZE = HEAD_JOINTS + EYE_JOINTS["left"] + EYE_JOINTS["right"]


@pytest.fixture(scope="module")
def model():
    return RobotModel.from_urdf(urdf_dir() / "humanoid_caretaker.urdf")


def test_reaches_a_point_with_the_palm_down(model):
    s = DLSSolver(model, ARM, hand_frame="right_palm")
    t = Targets(hand_position=np.array([0.35, -0.2, 0.3]), hand_rotation=PALM_DOWN)
    r = s.settle(np.zeros(model.model.nq), t, 0.02, 300)
    assert r.position_error < 1e-4 and r.rotation_error < 1e-3
    p, R = model.frame_pose(r.q, "right_palm")
    assert np.allclose(p, t.hand_position, atol=1e-4)
    assert np.all(r.q >= model.q_min - 1e-12) and np.all(r.q <= model.q_max + 1e-12)


def test_unreachable_target_settles_at_the_closest_point(model):
    s = DLSSolver(model, ARM, hand_frame="right_palm")
    far = Targets(hand_position=np.array([2.0, -0.2, 0.3]))
    q = np.zeros(model.model.nq)
    errs = []
    for _ in range(400):
        r = s.step(q, far, 0.02)
        q = r.q
        errs.append(r.position_error)
    assert errs[-1] > 0.9  # still far: it cannot get there (arm + trunk reach ~1 m)
    assert abs(errs[-1] - errs[-50]) < 1e-4  # but it has stopped moving
    assert np.all(q >= model.q_min - 1e-12) and np.all(q <= model.q_max + 1e-12)
    assert np.max(np.abs(r.dq)) < 0.05


def test_velocity_limits_bound_every_step(model):
    s = DLSSolver(model, ARM, hand_frame="right_palm")
    q = np.zeros(model.model.nq)
    r = s.step(q, Targets(hand_position=np.array([0.4, 0.3, 0.6])), 0.02)
    assert np.all(np.abs(r.dq) <= s.v_max + 1e-9)
    untouched = [i for i, n in enumerate(model.joint_names) if n not in ARM]
    assert np.all(r.q[untouched] == 0.0)


def test_both_eyes_fixate_a_point(model):
    s = DLSSolver(model, GAZE, eye_frames=("left_eye", "right_eye"))
    r = s.settle(np.zeros(model.model.nq), Targets(gaze_point=np.array([0.5, 0.2, -0.3])), 0.02, 300)
    assert r.gaze_error < 1e-3


def test_gaze_task_matches_the_shared_one():
    import pinocchio as pin

    rng = np.random.default_rng(1)
    for _ in range(30):
        R, o, g, J = pin.exp3(rng.normal(size=3)), rng.normal(size=3), rng.normal(size=3), rng.normal(size=(6, 9))
        e1, J1 = _gaze(o, R, J, g)
        e2, J2, _ = gaze_task(o, R, J, g)
        assert np.allclose(e1, e2) and np.allclose(J1, J2)


def test_bad_requests(model):
    s = DLSSolver(model, ARM, hand_frame="right_palm")
    with pytest.raises(ControlError, match="gaze point"):
        s.step(np.zeros(model.model.nq), Targets(gaze_point=np.zeros(3)), 0.02)
    with pytest.raises(ControlError, match="finite"):
        s.step(np.zeros(model.model.nq), Targets(hand_position=np.array([np.nan, 0, 0])), 0.02)
    with pytest.raises(ControlError, match="dt"):
        s.step(np.zeros(model.model.nq), Targets(), 0.0)
    with pytest.raises(ControlError, match="no joint"):
        DLSSolver(model, ("elbow_of_nobody",))


def test_make_solver(model):
    assert isinstance(make_solver("dls", model, ARM, hand_frame="right_palm"), DLSSolver)
    qp = make_solver("qp", model, ARM, hand_frame="right_palm")
    assert type(qp).__name__ == "QPController"
    with pytest.raises(ConfigError, match="unknown kinematic solver"):
        make_solver("ik9000", model, ARM)


def test_palm_orientations_and_time_scaling():
    rng = np.random.default_rng(2)
    import pinocchio as pin

    for _ in range(20):
        L = level(pin.exp3(rng.normal(size=3)))
        assert np.allclose(L[:, 0], [0, 0, -1]) and np.allclose(L.T @ L, np.eye(3))
    R = palm_down(np.pi / 2)
    assert np.allclose(R[:, 0], [0, 0, -1]) and np.allclose(R[:, 2], [0, 1, 0], atol=1e-12)
    assert min_jerk(0.0) == 0.0 and min_jerk(1.0) == 1.0 and abs(min_jerk(0.5) - 0.5) < 1e-12
    s = np.linspace(0, 1, 101)
    v = np.diff([min_jerk(x) for x in s])
    assert np.all(v >= 0) and v[0] < 1e-4 and v[-1] < 1e-4
