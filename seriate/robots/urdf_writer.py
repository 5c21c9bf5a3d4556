"""A small, deterministic URDF writer: links of primitive shapes, joints, and their inertias.

The robot descriptions (``humanoid.py``, ``robota.py``, ``cups.py``) build a :class:`Robot` of
:class:`Link` and :class:`Joint` values; :func:`to_urdf` turns it into URDF text. Numbers are
printed with 15 significant digits, so the same description gives byte-identical files.

Inertias are those of solid primitives of uniform density about their centre of mass
(:func:`box_inertia`, :func:`cylinder_inertia`, :func:`sphere_inertia`) and :func:`compound`
combines several shapes into one rigid body (parallel-axis theorem). All lengths [m], masses
[kg], inertias [kg m^2], angles [rad].
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

Vec3 = tuple[float, float, float]
ZERO: Vec3 = (0.0, 0.0, 0.0)


@dataclass(frozen=True)
class Shape:
    """One primitive: ``kind`` is "box" (size = full extents), "cylinder" (size = (radius,
    length), axis along local Z) or "sphere" (size = (radius,)), placed at ``xyz``/``rpy``
    in the link frame."""

    kind: str
    size: tuple[float, ...]
    xyz: Vec3 = ZERO
    rpy: Vec3 = ZERO
    material: str | None = None  # visual only: overrides the link's material (name, rgba)
    rgba: tuple[float, float, float, float] | None = None


@dataclass(frozen=True)
class Inertial:
    """Mass [kg], centre of mass ``com`` [m] in the link frame, inertia (3, 3) about the com."""

    mass: float
    com: Vec3
    inertia: np.ndarray


@dataclass
class Link:
    name: str
    inertial: Inertial
    visuals: list[Shape] = field(default_factory=list)
    collisions: list[Shape] = field(default_factory=list)
    rgba: tuple[float, float, float, float] = (0.6, 0.6, 0.6, 1.0)
    material: str = "grey"
    lateral_friction: float | None = None  # PyBullet <contact> extension; None: PyBullet default
    friction_anchor: bool = False  # PyBullet <contact>: correct friction drift of resting contacts


@dataclass(frozen=True)
class Joint:
    """A revolute joint (limits given) or a fixed joint (``kind="fixed"``, no limits)."""

    name: str
    parent: str
    child: str
    xyz: Vec3 = ZERO
    rpy: Vec3 = ZERO
    kind: str = "revolute"
    axis: Vec3 = (0.0, 0.0, 1.0)
    lower: float = 0.0  # [rad]
    upper: float = 0.0  # [rad]
    effort: float = 0.0  # [N m]
    velocity: float = 0.0  # [rad/s]
    damping: float = 0.0  # [N m s/rad]


@dataclass
class Robot:
    name: str
    links: list[Link]
    joints: list[Joint]
    comment: str = ""


# ----------------------------------------------------------------------------- inertia


def box_inertia(mass: float, size: tuple[float, float, float]) -> np.ndarray:
    x, y, z = size
    return np.diag([y * y + z * z, x * x + z * z, x * x + y * y]) * (mass / 12.0)


def cylinder_inertia(mass: float, radius: float, length: float) -> np.ndarray:
    """Solid cylinder with its axis along Z."""
    ixx = mass * (3.0 * radius * radius + length * length) / 12.0
    return np.diag([ixx, ixx, 0.5 * mass * radius * radius])


def sphere_inertia(mass: float, radius: float) -> np.ndarray:
    return np.eye(3) * (0.4 * mass * radius * radius)


def rpy_matrix(rpy: Vec3) -> np.ndarray:
    """URDF convention: R = Rz(yaw) Ry(pitch) Rx(roll)."""
    r, p, y = rpy
    cr, sr, cp, sp, cy, sy = np.cos(r), np.sin(r), np.cos(p), np.sin(p), np.cos(y), np.sin(y)
    rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    return rz @ ry @ rx


def shape_volume(s: Shape) -> float:
    if s.kind == "box":
        return float(np.prod(s.size))
    if s.kind == "cylinder":
        return float(np.pi * s.size[0] ** 2 * s.size[1])
    return float(4.0 / 3.0 * np.pi * s.size[0] ** 3)


def shape_inertia(s: Shape, mass: float) -> np.ndarray:
    """Inertia of a solid shape about its own centre, expressed in the link frame."""
    if s.kind == "box":
        local = box_inertia(mass, s.size)
    elif s.kind == "cylinder":
        local = cylinder_inertia(mass, s.size[0], s.size[1])
    else:
        local = sphere_inertia(mass, s.size[0])
    r = rpy_matrix(s.rpy)
    return r @ local @ r.T


def solid(mass: float, s: Shape) -> Inertial:
    """Inertial of one solid shape of the given mass."""
    return Inertial(mass, s.xyz, shape_inertia(s, mass))


def compound(shapes: list[Shape], density: float) -> Inertial:
    """Inertial of a rigid union of non-overlapping solid shapes of one ``density`` [kg/m^3]."""
    masses = [density * shape_volume(s) for s in shapes]
    m = float(sum(masses))
    com = sum(mi * np.array(s.xyz) for mi, s in zip(masses, shapes)) / m
    inertia = np.zeros((3, 3))
    for mi, s in zip(masses, shapes):
        d = np.array(s.xyz) - com
        inertia += shape_inertia(s, mi) + mi * (np.dot(d, d) * np.eye(3) - np.outer(d, d))
    return Inertial(m, (float(com[0]), float(com[1]), float(com[2])), inertia)


# ----------------------------------------------------------------------------- text


def num(x: float) -> str:
    """A number as URDF text: 15 significant digits (so 0.6 * 0.0535 prints as 0.0321 and pi / 2
    is off by < 1e-15), no negative zero, values below 1e-15 as 0."""
    x = float(x)
    if abs(x) < 1e-15:
        return "0"
    return format(x, ".15g")


def _vec(v) -> str:
    return " ".join(num(c) for c in v)


def _geometry(s: Shape) -> str:
    if s.kind == "box":
        return f'<box size="{_vec(s.size)}"/>'
    if s.kind == "cylinder":
        return f'<cylinder radius="{num(s.size[0])}" length="{num(s.size[1])}"/>'
    if s.kind == "sphere":
        return f'<sphere radius="{num(s.size[0])}"/>'
    raise ValueError(f"unknown shape kind {s.kind!r}")


def _origin(xyz: Vec3, rpy: Vec3) -> str:
    return f'<origin xyz="{_vec(xyz)}" rpy="{_vec(rpy)}"/>'


def _link(link: Link) -> list[str]:
    i = link.inertial
    t = i.inertia
    out = [f'  <link name="{link.name}">', "    <inertial>"]
    out.append(f"      {_origin(i.com, ZERO)}")
    out.append(f'      <mass value="{num(i.mass)}"/>')
    out.append(
        f'      <inertia ixx="{num(t[0, 0])}" ixy="{num(t[0, 1])}" ixz="{num(t[0, 2])}"'
        f' iyy="{num(t[1, 1])}" iyz="{num(t[1, 2])}" izz="{num(t[2, 2])}"/>'
    )
    out.append("    </inertial>")
    if link.lateral_friction is not None or link.friction_anchor:
        out.append("    <contact>")
        if link.lateral_friction is not None:
            out.append(f'      <lateral_friction value="{num(link.lateral_friction)}"/>')
        if link.friction_anchor:
            out.append("      <friction_anchor/>")
        out.append("    </contact>")
    for s in link.visuals:
        out += [
            "    <visual>",
            f"      {_origin(s.xyz, s.rpy)}",
            f"      <geometry>{_geometry(s)}</geometry>",
            f'      <material name="{s.material or link.material}"/>',
            "    </visual>",
        ]
    for s in link.collisions:
        out += [
            "    <collision>",
            f"      {_origin(s.xyz, s.rpy)}",
            f"      <geometry>{_geometry(s)}</geometry>",
            "    </collision>",
        ]
    out.append("  </link>")
    return out


def _joint(j: Joint) -> list[str]:
    out = [f'  <joint name="{j.name}" type="{j.kind}">']
    out.append(f'    <parent link="{j.parent}"/>')
    out.append(f'    <child link="{j.child}"/>')
    out.append(f"    {_origin(j.xyz, j.rpy)}")
    if j.kind == "revolute":
        out.append(f'    <axis xyz="{_vec(j.axis)}"/>')
        out.append(
            f'    <limit lower="{num(j.lower)}" upper="{num(j.upper)}"'
            f' effort="{num(j.effort)}" velocity="{num(j.velocity)}"/>'
        )
        out.append(f'    <dynamics damping="{num(j.damping)}" friction="0"/>')
    out.append("  </joint>")
    return out


def to_urdf(robot: Robot) -> str:
    """URDF text of ``robot``: materials first, then links and joints in the given order."""
    lines = ['<?xml version="1.0"?>']
    if robot.comment:
        body = robot.comment.replace("--", "- -").strip("\n")
        lines.append("<!--")
        lines += [("  " + ln).rstrip() for ln in body.splitlines()]
        lines.append("-->")
    lines.append(f'<robot name="{robot.name}">')
    seen: dict[str, tuple] = {}
    named = [(ln.material, ln.rgba) for ln in robot.links]
    named += [(s.material, s.rgba) for ln in robot.links for s in ln.visuals if s.material]
    for name, rgba in named:
        if name in seen:
            if seen[name] != rgba:
                raise ValueError(f"material {name!r} used with two colours")
            continue
        seen[name] = rgba
        lines.append(f'  <material name="{name}"><color rgba="{_vec(rgba)}"/></material>')
    for link in robot.links:
        lines += _link(link)
    for j in robot.joints:
        lines += _joint(j)
    lines.append("</robot>")
    return "\n".join(lines) + "\n"


def rpy_from_matrix(r: np.ndarray) -> Vec3:
    """Inverse of :func:`rpy_matrix` (pitch within [-pi/2, pi/2])."""
    pitch = float(np.arcsin(-np.clip(r[2, 0], -1.0, 1.0)))
    if abs(r[2, 0]) < 1.0 - 1e-12:
        roll = float(np.arctan2(r[2, 1], r[2, 2]))
        yaw = float(np.arctan2(r[1, 0], r[0, 0]))
    else:
        roll = 0.0
        yaw = float(np.arctan2(-r[0, 1], r[1, 1]))
    return (roll, pitch, yaw)
