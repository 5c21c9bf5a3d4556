"""Nesting cups of graded sizes as PyBullet-friendly URDF compounds (paper, sections 1 and 6).

Cup ``k`` (0 = smallest, up to :data:`N_CUP_SIZES` - 1) is one rigid link made of a floor disc
and :data:`N_WALLS` flat wall boxes tilted outwards by :data:`TAPER` (wider at the rim). Mesh
cups, concave trimeshes and convex-hull decompositions do not nest in PyBullet; a compound of
boxes does. A scene with N cups uses cups 0..N-1.

Cup frame: origin at the centre of the underside of the floor (the plane the cup stands on),
+Z along the axis towards the opening. All sizes [m], masses [kg].

Sizes step so that cup k stands on the floor of any larger cup, entirely below its rim, with a
radial clearance of at least :data:`MIN_CLEARANCE` between the polygonal walls (PyBullet keeps
bodies ~1 mm apart: its contact margin). Since every cup has the same taper, the gap between
two nested cups is the same at every height. The outer rim diameters run 5.2 cm .. 12.9 cm and
the heights 4.0 .. 7.9 cm: a child's hand of 0.6 scale (palm ~5 cm wide) spans the small ones.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .urdf_writer import Link, Robot, Shape, compound, to_urdf

N_CUP_SIZES = 8
N_WALLS = 24  # wall boxes per cup (>= 16)
TAPER = math.radians(5.0)  # [rad] wall angle from the vertical
WALL_THICKNESS = 0.002  # [m]
FLOOR_THICKNESS = 0.002  # [m]
RIM_RADIUS_0 = 0.026  # [m] outer rim radius of cup 0
RIM_RADIUS_STEP = 0.0055  # [m] per size
HEIGHT_0 = 0.040  # [m] height of cup 0
HEIGHT_STEP = 0.0055  # [m] per size
MASS_SMALLEST = 0.020  # [kg] cup 0; masses grow linearly with the size index
MASS_LARGEST = 0.060  # [kg] cup N_CUP_SIZES - 1
MIN_CLEARANCE = 0.002  # [m] radial gap the design guarantees between nested walls

#: Saturated, mutually distinct colours, none near skin hue (no beige, pink or orange).
CUP_COLOURS = (
    ("red", (0.85, 0.05, 0.05, 1.0)),
    ("yellow", (0.95, 0.85, 0.05, 1.0)),
    ("green", (0.05, 0.65, 0.15, 1.0)),
    ("blue", (0.08, 0.22, 0.90, 1.0)),
    ("purple", (0.50, 0.08, 0.80, 1.0)),
    ("cyan", (0.00, 0.75, 0.80, 1.0)),
    ("lime", (0.55, 0.90, 0.00, 1.0)),
    ("magenta", (0.80, 0.00, 0.75, 1.0)),
)


@dataclass(frozen=True)
class CupSpec:
    """Dimensions of cup ``index``; radii are apothems of the wall polygon (flat-face distance)."""

    index: int
    name: str  # "cup<k>", also the URDF robot and link name
    colour: str
    rgba: tuple[float, float, float, float]
    rim_radius: float  # [m] outer radius at the rim
    base_radius: float  # [m] outer radius at the bottom
    height: float  # [m] bottom to rim
    wall_thickness: float  # [m]
    floor_thickness: float  # [m]
    taper: float  # [rad]
    n_walls: int
    mass: float  # [kg]

    @property
    def inner_rim_radius(self) -> float:
        return self.rim_radius - self.wall_thickness / math.cos(self.taper)

    @property
    def inner_floor_radius(self) -> float:
        """Inner wall radius at the top of the floor [m]."""
        return self.outer_radius_at(self.floor_thickness) - self.wall_thickness / math.cos(self.taper)

    @property
    def depth(self) -> float:
        """Inner depth, floor top to rim [m]."""
        return self.height - self.floor_thickness

    def outer_radius_at(self, z: float) -> float:
        """Outer wall apothem at height ``z`` above the bottom [m]."""
        return self.base_radius + z * math.tan(self.taper)

    @property
    def wall_width(self) -> float:
        """Tangential width of each wall box [m]: the polygon side at the outer rim."""
        return 2.0 * self.rim_radius * math.tan(math.pi / self.n_walls)


def _check_index(k: int) -> None:
    if not (0 <= int(k) < N_CUP_SIZES):
        raise ValueError(f"cup index {k} outside 0..{N_CUP_SIZES - 1}")


def _shapes(rim: float, base: float, h: float) -> list[Shape]:
    """Floor cylinder then the wall boxes of a cup with these outer radii and height."""
    t, f, a, n = WALL_THICKNESS, FLOOR_THICKNESS, TAPER, N_WALLS
    shapes = [Shape("cylinder", (base - t / 2.0, f), (0.0, 0.0, f / 2.0))]
    zm = h / 2.0
    r_face = base + zm * math.tan(a)
    r_c = r_face - 0.5 * t * math.cos(a)  # box centre, moved inwards along the face normal
    z_c = zm + 0.5 * t * math.sin(a)
    size = (t, 2.0 * rim * math.tan(math.pi / n), h / math.cos(a))
    for i in range(n):
        phi = 2.0 * math.pi * i / n
        shapes.append(Shape("box", size, (r_c * math.cos(phi), r_c * math.sin(phi), z_c), (0.0, a, phi)))
    return shapes


def cup_spec(k: int) -> CupSpec:
    """Dimensions, colour and mass of cup ``k`` (0 = smallest)."""
    _check_index(k)
    rim = RIM_RADIUS_0 + RIM_RADIUS_STEP * k
    h = HEIGHT_0 + HEIGHT_STEP * k
    base = rim - h * math.tan(TAPER)
    mass = MASS_SMALLEST + (MASS_LARGEST - MASS_SMALLEST) * k / (N_CUP_SIZES - 1)
    colour, rgba = CUP_COLOURS[k]
    return CupSpec(k, f"cup{k}", colour, rgba, rim, base, h, WALL_THICKNESS, FLOOR_THICKNESS,
                   TAPER, N_WALLS, mass)


def nesting_clearance(inner: int, outer: int) -> float:
    """Smallest radial gap [m] between cup ``inner`` standing on the floor of cup ``outer`` and
    the walls of ``outer``, counting the corners of the wall boxes (negative: they collide)."""
    a, b = cup_spec(inner), cup_spec(outer)
    # the inner cup's widest outer point at local height z: a box corner, beyond the apothem
    half_w = a.wall_width / 2.0
    worst = math.inf
    for z in np.linspace(0.0, a.height, 9):
        r_corner = math.hypot(a.outer_radius_at(z), half_w)
        r_wall = b.outer_radius_at(z + b.floor_thickness) - b.wall_thickness / math.cos(b.taper)
        worst = min(worst, r_wall - r_corner)
    return worst


def cup_robot(k: int) -> Robot:
    s = cup_spec(k)
    shapes = _shapes(s.rim_radius, s.base_radius, s.height)
    unit = compound(shapes, 1.0)  # uniform material, density chosen to give the cup's mass
    link = Link(s.name, compound(shapes, s.mass / unit.mass), shapes, shapes, s.rgba, s.colour)
    comment = (
        f"Generated by tools/generate_urdf.py (seriate.robots.cups); do not edit by hand.\n"
        f"Nesting cup {k} of {N_CUP_SIZES} (0 = smallest), {s.colour}: outer rim radius "
        f"{s.rim_radius:.4f} m, outer base radius {s.base_radius:.4f} m,\nheight {s.height:.4f} m, "
        f"wall {s.wall_thickness:.4f} m, floor {s.floor_thickness:.4f} m, taper "
        f"{math.degrees(s.taper):.1f} deg, {s.n_walls} wall boxes, mass {s.mass * 1000:.1f} g.\n"
        f"Frame: origin at the centre of the floor's underside, +Z towards the opening.\n"
        f"Load in PyBullet with flags=URDF_USE_INERTIA_FROM_FILE."
    )
    return Robot(s.name, [link], [], comment)


def cup_urdf(k: int) -> str:
    """URDF text of cup ``k``."""
    return to_urdf(cup_robot(k))
