"""Nesting cups of graded sizes as PyBullet-friendly URDF compounds (paper, sections 1 and 6).

Cup ``k`` (0 = smallest, up to :data:`N_CUP_SIZES` - 1) is one rigid link made of a floor and
:data:`N_WALLS` flat wall boxes tilted outwards by :data:`TAPER` (wider at the rim). Mesh cups,
concave trimeshes and convex-hull decompositions do not nest in PyBullet; a compound of boxes
does. A scene with N cups uses cups 0..N-1.

The floor is one thin square box (:data:`N_FLOOR_BOXES`) whose corners reach halfway into the
walls (shapes of one link may overlap). Every pair of shapes is then box-box, which Bullet
solves in closed form; a floor cylinder is a GJK pair against every wall box and floor near it,
and made a carried nest of five cups cost ~3 times as much per physics step
(benchmarks/README.md, sim_bench). A smaller cup inside stands with its ring of wall bottoms on
the square's four corners (arcs of 10 .. 40 deg around its diagonals,
narrower for larger cups).

Cup frame: origin at the centre of the bottom edge of the walls (the plane the cup stands on),
+Z along the axis towards the opening. All sizes [m], masses [kg]. A cup stands on the ring of
its wall bottoms; the floor is raised :data:`FLOOR_LIFT` above it. Tried in the demonstration
(120 Hz) and rejected: a floor flush with the walls (a cup inside then stands floor on floor,
and thin box on thin box tunnels when a loaded nest is lifted: inner cups sank through the
floors), and two or three crossed squares under a raised floor (the wall ring crosses more box
edges; nested cups walked up their container's wall or fell over). Every cup's URDF sets
PyBullet's friction anchor, which stops resting cups from creeping (without it a stack of five
drifts ~0.3 mm/s).

Sizes: cup k stands on the floor of any larger cup, entirely below its rim, with a radial
clearance of at least :data:`MIN_CLEARANCE` between the polygonal walls (PyBullet keeps bodies
~1 mm apart: its contact margin). Since every cup has the same taper, the gap between two nested
cups is the same at every height. A larger cup upright on a smaller one stands on its rim. A
larger cup upside down over a smaller one either covers it (rim on the ground) or, when the
smaller cup is tall, rests on the smaller one's rim with its inner walls: see
:func:`inverted_rest_height`. Outer rim diameters run 5.2 .. 12.9 cm and heights 4.0 .. 8.2 cm:
a child's hand at 0.6 scale (palm ~5 cm wide) spans the small ones.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import ConfigError
from .urdf_writer import Link, Robot, Shape, compound, to_urdf

N_CUP_SIZES = 8
N_WALLS = 24  # wall boxes per cup (>= 16)
N_FLOOR_BOXES = 1  # square floor boxes, each turned by 90 / N_FLOOR_BOXES deg from the last
TAPER = math.radians(3.0)  # [rad] wall angle from the vertical
WALL_THICKNESS = 0.0023  # [m]
FLOOR_THICKNESS = 0.0015  # [m]
FLOOR_LIFT = 0.001  # [m] floor underside above the wall bottoms: a cup stands on its wall ring
RIM_RADIUS_0 = 0.026  # [m] outer rim radius of cup 0
RIM_RADIUS_STEP = 0.0055  # [m] per size
HEIGHT_0 = 0.040  # [m] height of cup 0
HEIGHT_STEP = 0.006  # [m] per size
MASS_SMALLEST = 0.020  # [kg] cup 0; masses grow linearly with the size index
MASS_LARGEST = 0.060  # [kg] cup N_CUP_SIZES - 1
LATERAL_FRICTION = 0.5  # Coulomb coefficient of the plastic (PyBullet's default value)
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
    floor_lift: float  # [m] floor underside above the wall bottoms
    taper: float  # [rad]
    n_walls: int
    mass: float  # [kg]

    @property
    def inner_rim_radius(self) -> float:
        return self.rim_radius - self.wall_thickness / math.cos(self.taper)

    @property
    def floor_top(self) -> float:
        """Height of the floor's upper face above the cup's bottom [m]."""
        return self.floor_lift + self.floor_thickness

    @property
    def inner_floor_radius(self) -> float:
        """Inner wall radius at the top of the floor [m]."""
        return self.inner_radius_at(self.floor_top)

    @property
    def depth(self) -> float:
        """Inner depth, floor top to rim [m]."""
        return self.height - self.floor_top

    def inner_radius_at(self, z: float) -> float:
        """Inner wall apothem at height ``z`` above the bottom [m]."""
        return self.outer_radius_at(z) - self.wall_thickness / math.cos(self.taper)

    def outer_radius_at(self, z: float) -> float:
        """Outer wall apothem at height ``z`` above the bottom [m]."""
        return self.base_radius + z * math.tan(self.taper)

    @property
    def wall_width(self) -> float:
        """Tangential width of each wall box [m]: the polygon side at the outer rim."""
        return 2.0 * self.rim_radius * math.tan(math.pi / self.n_walls)


def _check_index(k: int) -> None:
    if not (0 <= int(k) < N_CUP_SIZES):
        raise ConfigError(f"cup index {k} outside the sizes made: 0..{N_CUP_SIZES - 1}")


def _shapes(rim: float, base: float, h: float) -> list[Shape]:
    """Floor boxes then the wall boxes of a cup with these outer radii and height."""
    t, f, a, n = WALL_THICKNESS, FLOOR_THICKNESS, TAPER, N_WALLS
    # square floor boxes with their corners halfway into the walls, at wall face centres (the
    # corners point at 45 + 90 / N_FLOOR_BOXES * i deg, multiples of 360 / N_WALLS = 15 deg)
    side = 2.0 * (base - t / 2.0) / math.sqrt(2.0)
    turn = 0.5 * math.pi / N_FLOOR_BOXES
    shapes = [Shape("box", (side, side, f), (0.0, 0.0, FLOOR_LIFT + f / 2.0), (0.0, 0.0, turn * i))
              for i in range(N_FLOOR_BOXES)]
    zm = h / 2.0
    r_face = base + zm * math.tan(a)
    r_c = r_face - 0.5 * t * math.cos(a)  # box centre, moved inwards along the face normal
    z_c = zm + 0.5 * t * math.sin(a)
    size = (t, 2.0 * rim * math.tan(math.pi / n), h / math.cos(a))
    for i in range(n):
        phi = 2.0 * math.pi * i / n
        centre = (r_c * math.cos(phi), r_c * math.sin(phi), z_c)
        shapes.append(Shape("box", size, centre, (0.0, a, phi)))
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
                   FLOOR_LIFT, TAPER, N_WALLS, mass)


def _corner_radius(spec: CupSpec, z: float) -> float:
    """Distance [m] from the axis of the outermost point of the wall boxes at height ``z``."""
    return math.hypot(spec.outer_radius_at(z), spec.wall_width / 2.0)


def nesting_clearance(inner: int, outer: int) -> float:
    """Smallest radial gap [m] between cup ``inner`` standing on the floor of cup ``outer`` and
    the walls of ``outer``, counting the corners of the wall boxes (negative: they collide)."""
    a, b = cup_spec(inner), cup_spec(outer)
    return min(b.inner_radius_at(z + b.floor_top) - _corner_radius(a, z)
               for z in np.linspace(0.0, a.height, 9))


def inverted_rest_height(small: int, large: int, relative_yaw: float = 0.0) -> float:
    """Height [m] of the rim of cup ``large``, upside down and centred over upright cup
    ``small``, above the bottom of ``small`` (contact margins aside): 0 when it covers the small
    cup and stands on the ground, > 0 when its inner walls rest on the small cup's rim.

    ``relative_yaw`` [rad] is the turn of ``small`` about its axis relative to ``large``: the
    walls are polygons, and the small rim's corners reach furthest when they point at the
    middle of the large cup's faces (yaw pi / n_walls), least when they point at its corners
    (yaw 0, the cups aligned)."""
    a, b = cup_spec(small), cup_spec(large)
    if b.depth <= a.height:
        raise ConfigError(f"cup {large} is not deeper than cup {small} is tall: give a larger cup")
    sector = 2.0 * math.pi / a.n_walls
    # angle from a face normal of the large cup to the nearest rim corner of the small one
    d = abs((relative_yaw + math.pi / a.n_walls) % sector)
    d = min(d, sector - d)
    support = a.rim_radius * math.cos(d) / math.cos(math.pi / a.n_walls)
    y = a.height - (b.inner_rim_radius - support) / math.tan(b.taper)
    return max(0.0, y)


def cup_robot(k: int) -> Robot:
    s = cup_spec(k)
    shapes = _shapes(s.rim_radius, s.base_radius, s.height)
    unit = compound(shapes, 1.0)  # uniform material, density chosen to give the cup's mass
    link = Link(s.name, compound(shapes, s.mass / unit.mass), shapes, shapes, s.rgba, s.colour,
                lateral_friction=LATERAL_FRICTION, friction_anchor=True)
    comment = (
        f"Generated by tools/generate_urdf.py (seriate.robots.cups); do not edit by hand.\n"
        f"Nesting cup {k} of {N_CUP_SIZES} (0 = smallest), {s.colour}: outer rim radius "
        f"{s.rim_radius:.4f} m, outer base radius {s.base_radius:.4f} m,\nheight {s.height:.4f} m, "
        f"wall {s.wall_thickness:.4f} m, floor {s.floor_thickness:.4f} m "
        f"({s.floor_lift:.4f} m up), taper "
        f"{math.degrees(s.taper):.1f} deg, {s.n_walls} wall boxes, mass {s.mass * 1000:.1f} g,\n"
        f"floor: {N_FLOOR_BOXES} square box(es), corners in the walls.\n"
        f"Frame: origin at the centre of the walls' bottom edge, +Z towards the opening.\n"
        f"Load in PyBullet with flags=URDF_USE_INERTIA_FROM_FILE."
    )
    return Robot(s.name, [link], [], comment)


def cup_urdf(k: int) -> str:
    """URDF text of cup ``k``."""
    return to_urdf(cup_robot(k))
