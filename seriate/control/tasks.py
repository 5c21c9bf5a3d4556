"""Task errors and Jacobians of the differential IK, as pure functions (pink-style tasks).

Every task returns an error ``e`` (the desired change, expressed in the world = robot base frame)
and a Jacobian ``J`` over the controlled joints, so that ``J @ Delta_q ~= e`` moves the task onto
its target. The controller weighs each task by its cost and minimises
``|cost * (J Delta_q - gain * e)|^2`` (pink's task objective); Jacobians come from Pinocchio in
``LOCAL_WORLD_ALIGNED``: rows 0..2 linear velocity of the frame origin [m], rows 3..5 angular
velocity [rad], both in the world frame.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin


def position_task(p: np.ndarray, J6: np.ndarray, p_target: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Error [m] (3,) from the frame origin ``p`` to ``p_target`` and its Jacobian (3, n)."""
    return p_target - p, J6[:3]


def orientation_task(R: np.ndarray, J6: np.ndarray, R_target: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Rotation vector [rad] (3,), world frame, turning ``R`` onto ``R_target``; Jacobian (3, n)."""
    return pin.log3(R_target @ R.T), J6[3:]


def pose_task(
    p: np.ndarray, R: np.ndarray, J6: np.ndarray, p_target: np.ndarray, R_target: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Position [m] and rotation [rad] errors stacked (6,), with the whole Jacobian (6, n)."""
    return np.concatenate((p_target - p, pin.log3(R_target @ R.T))), J6


ROTATION_TOLERANCE = 1e-6  # largest |R^T R - I| entry and |det R - 1| of a rotation matrix


def rotation_problem(R: np.ndarray) -> str | None:
    """Why the (3, 3) matrix ``R`` is not a rotation matrix (orthonormal, det +1), or None."""
    R = np.asarray(R, dtype=float)
    dev = float(np.max(np.abs(R.T @ R - np.eye(3))))
    if dev > ROTATION_TOLERANCE:
        return f"not orthonormal (|R^T R - I| up to {dev:.3g})"
    det = float(np.linalg.det(R))
    if abs(det - 1.0) > ROTATION_TOLERANCE:
        return f"a reflection (det = {det:.3g})"
    return None


def rotation_angle(R: np.ndarray, R_target: np.ndarray) -> float:
    """Angle [rad] of the rotation between ``R`` and ``R_target``."""
    c = 0.5 * (float(np.vdot(R_target, R)) - 1.0)  # trace(R_target R^T) = sum of R_target * R
    return math.acos(max(-1.0, min(1.0, c)))


def _turn_onto(a: np.ndarray, d: np.ndarray) -> tuple[np.ndarray, float]:
    """The rotation vector [rad] (3,) that turns unit vector ``a`` onto unit vector ``d`` about
    their common normal, and the angle [rad] between them."""
    s = _cross(a, d)
    sin_t = math.sqrt(float(s @ s))
    cos_t = float(a @ d)
    angle = math.atan2(sin_t, cos_t)
    if sin_t > 1e-12:
        return s * (angle / sin_t), angle
    if cos_t < 0.0:  # pointing the opposite way: turn about any axis orthogonal to a
        k = _cross(a, np.eye(3)[np.argmin(np.abs(a))])
        return k * (angle / math.sqrt(float(k @ k))), angle
    return np.zeros(3), angle


def gaze_task(
    o: np.ndarray, R: np.ndarray, J6: np.ndarray, g: np.ndarray, axis: int = 0
) -> tuple[np.ndarray, np.ndarray, float]:
    """Gaze: turn the optical axis (column ``axis`` of the eye rotation ``R``) towards point ``g``.

    o: (3,) [m] eye frame origin; g: (3,) [m] gaze point. Returns the rotation vector [rad] (3,)
    that turns the axis a onto the direction d = (g - o) / |g - o|, the Jacobian (3, n) of the
    axis' rotation relative to d (eye rotation plus the change of d as the eye moves), projected
    orthogonally to a (roll about the optical axis is free), and the gaze angle [rad].
    """
    a = R[:, axis]
    r = g - o
    L = math.sqrt(float(r @ r))
    if L < 1e-9:  # the point is at the eye: every direction is as good
        return np.zeros(3), np.zeros((3, J6.shape[1])), 0.0
    d = r / L
    e, angle = _turn_onto(a, d)
    # relative rate: omega_eye - omega_d, with omega_d = d x d_dot = -(d x v_o) / L
    d_hat = np.array([[0.0, -d[2], d[1]], [d[2], 0.0, -d[0]], [-d[1], d[0], 0.0]])
    J_rel = J6[3:] + (d_hat @ J6[:3]) / L
    J = J_rel - np.outer(a, a @ J_rel)
    return e, J, angle


def axis_task(R: np.ndarray, J6: np.ndarray, d: np.ndarray, axis: int = 0) -> tuple[np.ndarray, np.ndarray, float]:
    """Turn the frame's axis (column ``axis`` of ``R``) onto the unit direction ``d``, the turn
    about the axis left free: rotation vector [rad] (3,), Jacobian (3, n) of the axis' rotation
    projected orthogonally to the axis, and the angle [rad] between axis and d."""
    a = R[:, axis]
    e, angle = _turn_onto(a, d)
    Jw = J6[3:]
    return e, Jw - np.outer(a, a @ Jw), angle


def gaze_angle(o: np.ndarray, R: np.ndarray, g: np.ndarray, axis: int = 0) -> float:
    """Angle [rad] between the optical axis (column ``axis`` of R) and the direction o -> g."""
    a = R[:, axis]
    r = g - o
    s = _cross(a, r)
    return math.atan2(math.sqrt(float(s @ s)), float(a @ r))


def horizon_task(R: np.ndarray, J6: np.ndarray, axis: int = 1) -> tuple[np.ndarray, np.ndarray, float]:
    """Horizon: keep the image's horizontal axis level (column ``axis`` of the eye rotation ``R``;
    the humanoids' eyes: +X optical axis, +Z image up, so image right = X x Z = -Y, column 1).

    The gaze task leaves the roll about the optical axis free; this uses that freedom to bring
    the axis' world z-component h_z to 0. Returns the error (1,) [-] (-h_z), its Jacobian (1, n)
    (dh_z/dt = (h x e_z) . omega, from the rotation rows of J6) and the tilt asin(h_z) [rad].
    """
    h0, h1, h2 = R[:, axis].tolist()
    J = (h1 * J6[3] - h0 * J6[4])[None, :]
    return np.array((-h2,)), J, math.asin(max(-1.0, min(1.0, h2)))


def posture_task(q: np.ndarray, q_ref: np.ndarray) -> np.ndarray:
    """Error [rad] (n,) from the controlled joints ``q`` to the posture ``q_ref``; Jacobian = I."""
    return q_ref - q


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a x b for 3-vectors (np.cross costs ~15 us of axis handling for this)."""
    a0, a1, a2 = a.tolist()
    b0, b1, b2 = b.tolist()
    return np.array((a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0))
