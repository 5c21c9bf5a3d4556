"""The 30-DOF humanoid of the paper (section 4), one description scaled for caretaker and child.

Head 3, arms 7 x 2, trunk 3, legs 3 x 2, eyes 4 (pan and tilt per eye) = 30 revolute joints; the
base link ``pelvis`` is fixed at the hips (load with ``useFixedBase=True``). In the robot's frame
the robot faces +X, +Y is its left, +Z is up; in the zero configuration it stands upright with
the arms hanging and the palms facing the thighs. Dimensions below are for the adult (scale
1.0, about 1.7 m standing); a robot of scale ``s`` has lengths x s, masses x s^3, inertias x s^5
and joint torques x s^4 (so it holds its own weight as well as the adult does).

Frames (see docs/robots.md):
- ``left_eye`` / ``right_eye``: camera frames; optical axis = +X, image up = +Z, image left = +Y.
  The frame origin (the optical centre) lies just in front of the eyeball, outside every shape.
- ``left_palm`` / ``right_palm``: grasp frames at the centre of the palm surface; +X = outward
  palm normal (the approach direction), +Z = from the palm towards the fingertips.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from ..errors import ConfigError
from .urdf_writer import Joint, Link, Robot, Shape, rpy_from_matrix, solid, to_urdf

SIDES = ("left", "right")

TRUNK_JOINTS = ("torso_yaw", "torso_pitch", "torso_roll")
HEAD_JOINTS = ("neck_yaw", "neck_pitch", "neck_roll")
EYE_JOINTS = {s: (f"{s}_eye_pan", f"{s}_eye_tilt") for s in SIDES}
ARM_JOINTS = {
    s: tuple(
        f"{s}_{j}"
        for j in (
            "shoulder_pitch",
            "shoulder_roll",
            "shoulder_yaw",
            "elbow",
            "wrist_yaw",
            "wrist_pitch",
            "wrist_roll",
        )
    )
    for s in SIDES
}
WRIST_JOINTS = {s: ARM_JOINTS[s][4:] for s in SIDES}  # shaping the hand
LEG_JOINTS = {s: (f"{s}_hip_pitch", f"{s}_knee", f"{s}_ankle") for s in SIDES}

#: All 30 joints in the order of the URDF (= PyBullet joint index order of the revolute joints).
HUMANOID_JOINTS = (
    TRUNK_JOINTS
    + HEAD_JOINTS
    + EYE_JOINTS["left"]
    + EYE_JOINTS["right"]
    + ARM_JOINTS["left"]
    + ARM_JOINTS["right"]
    + LEG_JOINTS["left"]
    + LEG_JOINTS["right"]
)

BASE_LINK = "pelvis"
TORSO_LINK = "torso"
HEAD_LINK = "head"
EYE_LINK = {s: f"{s}_eye" for s in SIDES}
HAND_LINK = {s: f"{s}_hand" for s in SIDES}
PALM_LINK = {s: f"{s}_palm" for s in SIDES}

CARETAKER_SCALE = 1.0
CHILD_SCALE = 0.6

SKIN_RGBA = (0.93, 0.74, 0.60, 1.0)
BODY_RGBA = (0.55, 0.57, 0.62, 1.0)
EYE_RGBA = (0.97, 0.97, 0.97, 1.0)
PUPIL_RGBA = (0.05, 0.05, 0.08, 1.0)


@dataclass(frozen=True)
class AdultDimensions:
    """Adult (scale 1.0) sizes [m] and masses [kg]; standing height ~1.70 m."""

    hip_half_width: float = 0.09
    waist_height: float = 0.10  # torso joints above the pelvis origin
    shoulder_height: float = 0.40  # shoulder centres above the torso frame
    shoulder_half_width: float = 0.20
    neck_height: float = 0.48  # neck joints above the torso frame
    head_radius: float = 0.095
    head_centre: tuple[float, float, float] = (0.01, 0.0, 0.12)  # in the head frame
    eye_forward: float = 0.105  # optical centre ahead of the neck axis
    eye_half_spacing: float = 0.032
    eye_height: float = 0.125  # above the neck joints
    eyeball_radius: float = 0.013
    upper_arm: float = 0.30
    forearm: float = 0.25
    palm_length: float = 0.10
    palm_width: float = 0.085
    palm_thickness: float = 0.03
    finger_length: float = 0.08
    wrist_gap: float = 0.01  # wrist joint centre to the top of the palm
    thumb: tuple[float, float, float] = (0.022, 0.022, 0.06)  # box; beside the palm, at +X
    thigh: float = 0.40
    shank: float = 0.42
    ankle_height: float = 0.08
    m_pelvis: float = 11.0
    m_torso: float = 25.0
    m_head: float = 5.0
    m_upper_arm: float = 2.0
    m_forearm: float = 1.3
    m_hand: float = 0.5
    m_thigh: float = 8.0
    m_shank: float = 3.5
    m_foot: float = 1.0
    m_eye: float = 0.01
    m_small: float = 0.1  # intermediate links between the axes of a 2- or 3-DOF joint group
    m_wrist_link: float = 0.05  # intermediate links of the wrist
    m_frame: float = 0.001  # the palm frames' links (fixed to the hand)

    @property
    def hip_height(self) -> float:
        """Pelvis origin (hip joint centres) above the soles in the zero configuration [m]."""
        return self.thigh + self.shank + self.ankle_height


# name: (axis, lower, upper [rad], effort at scale 1 [N m], velocity [rad/s])
_X, _Y, _Z = (1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0)
_LIMITS = {
    "torso_yaw": (_Z, -0.8, 0.8, 150.0, 2.0),
    "torso_pitch": (_Y, -0.3, 1.0, 200.0, 2.0),  # + leans forward
    "torso_roll": (_X, -0.5, 0.5, 150.0, 2.0),  # + leans right
    "neck_yaw": (_Z, -1.3, 1.3, 30.0, 4.0),  # + turns left
    "neck_pitch": (_Y, -0.6, 0.9, 30.0, 4.0),  # + looks down
    "neck_roll": (_X, -0.6, 0.6, 30.0, 4.0),
    "eye_pan": (_Z, -0.7, 0.7, 2.0, 10.0),  # + looks left
    "eye_tilt": (_Y, -0.6, 0.6, 2.0, 10.0),  # + looks down
    "shoulder_pitch": (_Y, -3.0, 1.0, 80.0, 4.0),  # - raises the arm forward
    "shoulder_roll": (_X, -0.5, 2.8, 80.0, 4.0),  # left arm: + abducts (mirrored for right)
    "shoulder_yaw": (_Z, -1.5, 1.5, 40.0, 5.0),
    "elbow": (_Y, -2.6, 0.0, 50.0, 5.0),  # - flexes
    "wrist_yaw": (_Z, -1.6, 1.6, 15.0, 6.0),  # pronation / supination
    "wrist_pitch": (_Y, -0.7, 0.7, 15.0, 6.0),  # radial / ulnar deviation
    "wrist_roll": (_X, -1.2, 1.2, 15.0, 6.0),  # palm flexion / extension
    "hip_pitch": (_Y, -2.0, 0.5, 200.0, 3.0),  # - flexes
    "knee": (_Y, 0.0, 2.4, 150.0, 3.0),  # + flexes
    "ankle": (_Y, -0.7, 0.7, 80.0, 3.0),
}
_MIRRORED = ("shoulder_roll",)  # joints whose range flips sign on the right side
_DAMPING_PER_EFFORT = 0.01  # [s/rad]: joint damping = this x effort limit


def drawn(shape: Shape) -> Shape:
    """The visual of a limb, neck, shoulder or eye shape: its bounding box.

    PyBullet's TinyRenderer (the child's eyes) draws a cylinder as a finely tessellated hull and
    a sphere as a detailed mesh, each ~5 times the cost of a box even out of view; boxes make the
    two robots about a sixth cheaper to render (benchmarks/README.md, episode_bench). The head
    stays a sphere (drawn apart). Collision shapes and inertias keep the true primitives."""
    if shape.kind == "cylinder":
        r, length = shape.size
        return dataclasses.replace(shape, kind="box", size=(2 * r, 2 * r, length))
    if shape.kind == "sphere":
        r = shape.size[0]
        return dataclasses.replace(shape, kind="box", size=(2 * r, 2 * r, 2 * r))
    return shape


def _sphere_link(name: str, mass: float, radius: float) -> Link:
    """An intermediate link between two joint axes: no geometry, a small solid inertia."""
    return Link(name, solid(mass, Shape("sphere", (radius,))), material="body", rgba=BODY_RGBA)


class _Builder:
    def __init__(self, scale: float, dims: AdultDimensions):
        self.s = scale
        self.d = dims
        self.links: list[Link] = []
        self.joints: list[Joint] = []

    def L(self, x: float) -> float:  # a length at this scale [m]
        return x * self.s

    def M(self, m: float) -> float:  # a mass at this scale [kg]
        return m * self.s**3

    def P(self, *xyz: float) -> tuple[float, float, float]:
        return (self.L(xyz[0]), self.L(xyz[1]), self.L(xyz[2]))

    def link(self, name, mass, main: Shape, visuals=(), collide=True, rgba=BODY_RGBA, mat="body",
             round_main=False):
        """A link whose inertia is that of the solid ``main`` shape; visuals drawn as boxes
        (:func:`drawn`), ``main`` as it is when ``round_main``."""
        vis = [main if round_main else drawn(main), *map(drawn, visuals)]
        col = [main] if collide else []
        self.links.append(Link(name, solid(mass, main), vis, col, rgba, mat))

    def small(self, name: str) -> None:
        self.links.append(_sphere_link(name, self.M(self.d.m_small), self.L(0.03)))

    def revolute(self, name, key, parent, child, xyz, side: str = "") -> None:
        axis, lo, hi, effort, vel = _LIMITS[key]
        if side == "right" and key in _MIRRORED:
            lo, hi = -hi, -lo
        eff = effort * self.s**4
        self.joints.append(
            Joint(name, parent, child, xyz, axis=axis, lower=lo, upper=hi, effort=eff,
                  velocity=vel, damping=_DAMPING_PER_EFFORT * eff)
        )

    def fixed(self, name, parent, child, xyz, rpy) -> None:
        self.joints.append(Joint(name, parent, child, xyz, rpy, kind="fixed"))


def build(scale: float = 1.0, name: str = "humanoid") -> Robot:
    """The humanoid at ``scale`` (1.0 = adult caretaker, 0.6 = child) as a :class:`Robot`."""
    if not (0.1 <= scale <= 2.0):
        raise ConfigError(f"humanoid scale {scale} outside 0.1..2.0")
    d = AdultDimensions()
    b = _Builder(scale, d)
    L, M, P = b.L, b.M, b.P

    # pelvis (base) and trunk: yaw, pitch, roll about one point above the hips
    b.link("pelvis", M(d.m_pelvis), Shape("box", P(0.20, 0.30, 0.15), P(0, 0, 0.025)))
    b.small("torso_yaw_link")
    b.small("torso_pitch_link")
    torso = Shape("box", P(0.22, 0.32, 0.44), P(0, 0, 0.24))
    b.link("torso", M(d.m_torso), torso)
    waist = P(0, 0, d.waist_height)
    b.revolute("torso_yaw", "torso_yaw", "pelvis", "torso_yaw_link", waist)
    b.revolute("torso_pitch", "torso_pitch", "torso_yaw_link", "torso_pitch_link", (0, 0, 0))
    b.revolute("torso_roll", "torso_roll", "torso_pitch_link", "torso", (0, 0, 0))

    # neck and head
    b.small("neck_yaw_link")
    b.small("neck_pitch_link")
    head = Shape("sphere", (L(d.head_radius),), P(*d.head_centre))
    neck = Shape("cylinder", (L(0.045), L(0.08)), P(0, 0, 0.01))
    b.link("head", M(d.m_head), head, visuals=[neck], rgba=SKIN_RGBA, mat="skin", round_main=True)
    b.links[-1].collisions.append(neck)
    b.revolute("neck_yaw", "neck_yaw", "torso", "neck_yaw_link", P(0, 0, d.neck_height))
    b.revolute("neck_pitch", "neck_pitch", "neck_yaw_link", "neck_pitch_link", (0, 0, 0))
    b.revolute("neck_roll", "neck_roll", "neck_pitch_link", "head", (0, 0, 0))

    # eyes: pan about the head's Z, tilt about Y; the eye frame is the camera frame and all of
    # the eyeball lies behind its origin (-X), so a camera there sees out of the head.
    r_eye = L(d.eyeball_radius)
    for side in SIDES:
        sign = 1.0 if side == "left" else -1.0
        pan_link, eye = f"{side}_eye_pan_link", EYE_LINK[side]
        b.links.append(_sphere_link(pan_link, M(d.m_eye * 0.5), r_eye))
        ball = Shape("sphere", (r_eye,), (-r_eye - L(0.002), 0.0, 0.0))
        pupil = Shape("sphere", (0.4 * r_eye,), (-0.4 * r_eye - L(0.001), 0.0, 0.0),
                      material="pupil", rgba=PUPIL_RGBA)
        b.links.append(Link(eye, solid(M(d.m_eye), ball), [drawn(ball), drawn(pupil)], [], EYE_RGBA,
                             "eye_white"))
        xyz = P(d.eye_forward, sign * d.eye_half_spacing, d.eye_height)
        b.revolute(f"{side}_eye_pan", "eye_pan", "head", pan_link, xyz)
        b.revolute(f"{side}_eye_tilt", "eye_tilt", pan_link, eye, (0, 0, 0))

    # arms: shoulder pitch, roll, yaw; elbow; wrist yaw, pitch, roll (shaping the hand)
    for side in SIDES:
        sign = 1.0 if side == "left" else -1.0
        j = ARM_JOINTS[side]
        names = [f"{side}_shoulder_pitch_link", f"{side}_shoulder_roll_link"]
        for n in names:
            b.small(n)
        upper = Shape("cylinder", (L(0.045), L(d.upper_arm)), P(0, 0, -d.upper_arm / 2))
        ball = Shape("sphere", (L(0.05),))
        b.link(f"{side}_upper_arm", M(d.m_upper_arm), upper, visuals=[ball])
        fore = Shape("cylinder", (L(0.038), L(d.forearm)), P(0, 0, -d.forearm / 2))
        b.link(f"{side}_forearm", M(d.m_forearm), fore)
        wl = [f"{side}_wrist_yaw_link", f"{side}_wrist_pitch_link"]
        for n in wl:
            b.links.append(_sphere_link(n, M(d.m_wrist_link), L(0.02)))
        # hand: palm facing the body (-Y on the left, +Y on the right), fingers down, thumb
        # forward; its inertia is that of one box around palm and fingers
        top, hand_z = d.wrist_gap, d.palm_length + d.finger_length
        hand_box = Shape("box", P(d.palm_width, d.palm_thickness, hand_z),
                         P(0, 0, -top - hand_z / 2))
        palm = Shape("box", P(d.palm_width, d.palm_thickness, d.palm_length),
                     P(0, 0, -top - d.palm_length / 2))
        fingers = Shape("box", P(d.palm_width * 0.94, d.palm_thickness * 0.75, d.finger_length),
                        P(0, 0, -top - d.palm_length - d.finger_length / 2))
        tx, ty, tz = d.thumb
        thumb = Shape("box", P(*d.thumb), P(d.palm_width / 2 + tx / 2, -sign * ty / 4, -top - tz))
        shapes = [palm, fingers, thumb]
        b.links.append(Link(HAND_LINK[side], solid(M(d.m_hand), hand_box), shapes, shapes,
                            SKIN_RGBA, "skin"))
        # palm frame: +X out of the palm (-Y sign), +Z towards the fingertips (-Z)
        rot = np.column_stack([(0.0, -sign, 0.0), (-sign, 0.0, 0.0), (0.0, 0.0, -1.0)])
        b.links.append(_sphere_link(PALM_LINK[side], M(d.m_frame), L(0.005)))
        palm_xyz = P(0, -sign * d.palm_thickness / 2, -top - d.palm_length / 2)

        shoulder = P(0, sign * d.shoulder_half_width, d.shoulder_height)
        b.revolute(j[0], "shoulder_pitch", "torso", names[0], shoulder, side)
        b.revolute(j[1], "shoulder_roll", names[0], names[1], (0, 0, 0), side)
        b.revolute(j[2], "shoulder_yaw", names[1], f"{side}_upper_arm", (0, 0, 0), side)
        elbow = P(0, 0, -d.upper_arm)
        b.revolute(j[3], "elbow", f"{side}_upper_arm", f"{side}_forearm", elbow, side)
        b.revolute(j[4], "wrist_yaw", f"{side}_forearm", wl[0], P(0, 0, -d.forearm), side)
        b.revolute(j[5], "wrist_pitch", wl[0], wl[1], (0, 0, 0), side)
        b.revolute(j[6], "wrist_roll", wl[1], HAND_LINK[side], (0, 0, 0), side)
        b.fixed(f"{side}_palm_joint", HAND_LINK[side], PALM_LINK[side], palm_xyz,
                rpy_from_matrix(rot))

    # legs: hip pitch, knee, ankle. The base is held at the hips and ground contact is not
    # modelled (paper, section 4), so the legs have no collision shapes.
    for side in SIDES:
        sign = 1.0 if side == "left" else -1.0
        hip, knee, ankle = LEG_JOINTS[side]
        thigh = Shape("cylinder", (L(0.07), L(d.thigh)), P(0, 0, -d.thigh / 2))
        b.link(f"{side}_thigh", M(d.m_thigh), thigh, collide=False)
        shank = Shape("cylinder", (L(0.05), L(d.shank)), P(0, 0, -d.shank / 2))
        b.link(f"{side}_shank", M(d.m_shank), shank, collide=False)
        foot = Shape("box", P(0.24, 0.09, 0.05), P(0.05, 0, -(d.ankle_height - 0.025)))
        b.link(f"{side}_foot", M(d.m_foot), foot, collide=False)
        b.revolute(hip, "hip_pitch", "pelvis", f"{side}_thigh", P(0, sign * d.hip_half_width, 0))
        b.revolute(knee, "knee", f"{side}_thigh", f"{side}_shank", P(0, 0, -d.thigh))
        b.revolute(ankle, "ankle", f"{side}_shank", f"{side}_foot", P(0, 0, -d.shank))

    _order_joints(b)
    return Robot(name, b.links, b.joints, _comment(scale, d))


def _order_joints(b: _Builder) -> None:
    """Put the revolute joints in HUMANOID_JOINTS order, the fixed joints last."""
    rank = {n: i for i, n in enumerate(HUMANOID_JOINTS)}
    rev = sorted((j for j in b.joints if j.kind == "revolute"), key=lambda j: rank[j.name])
    if tuple(j.name for j in rev) != HUMANOID_JOINTS:
        raise AssertionError("humanoid joint set differs from HUMANOID_JOINTS")
    fixed = [j for j in b.joints if j.kind == "fixed"]
    b.joints = rev + fixed


def standing_height(scale: float) -> float:
    """Height [m] from the soles to the top of the head in the zero configuration."""
    d = AdultDimensions()
    top = d.waist_height + d.neck_height + d.head_centre[2] + d.head_radius
    return scale * (d.hip_height + top)


def _comment(scale: float, d: AdultDimensions) -> str:
    return f"""Generated by tools/generate_urdf.py (seriate.robots.humanoid); do not edit by hand.
30-DOF humanoid of Marian & Billard, section 4, at scale {scale:g} (standing height
{standing_height(scale):.3f} m; hip height {scale * d.hip_height:.3f} m).
Base link pelvis, fixed at the hips.
Robot frame: faces +X, +Y = its left, +Z up.
Eye links left_eye / right_eye are camera frames: optical axis = +X, image up = +Z.
Palm links left_palm / right_palm: +X = outward palm normal (approach), +Z = towards fingertips.
Load in PyBullet with flags=URDF_USE_INERTIA_FROM_FILE (and without URDF_MERGE_FIXED_LINKS)."""


def humanoid_urdf(scale: float = 1.0, name: str = "humanoid") -> str:
    """URDF text of the humanoid at ``scale``."""
    return to_urdf(build(scale, name))


def caretaker_urdf() -> str:
    return humanoid_urdf(CARETAKER_SCALE, "humanoid_caretaker")


def child_urdf() -> str:
    return humanoid_urdf(CHILD_SCALE, "humanoid_child")


__all__ = [
    "HUMANOID_JOINTS", "TRUNK_JOINTS", "HEAD_JOINTS", "EYE_JOINTS", "ARM_JOINTS", "WRIST_JOINTS",
    "LEG_JOINTS", "BASE_LINK", "TORSO_LINK", "HEAD_LINK", "EYE_LINK", "HAND_LINK", "PALM_LINK",
    "CARETAKER_SCALE", "CHILD_SCALE", "SKIN_RGBA", "build", "humanoid_urdf", "caretaker_urdf",
    "child_urdf", "standing_height",
]
