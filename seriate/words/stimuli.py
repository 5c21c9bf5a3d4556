"""Novel objects for the word-learning experiments (new shapes and colours, not cups), and the
child's FeatureFrames of a display of them on the table.

An experiment shows a *display*: some of a subject's novel objects standing in a row on the
table in front of the child, static for the display's duration. Two sources of its frames, as
for the cup task:

- ``ground_truth``: the objects' true properties encoded by the vision package's own
  ``encode_units`` (eq. 1) with the colour context of eq. 2 the table's colour (the objects
  stand 14 cm or more apart, so the six contact points around each lie on the table), labelled
  ``source = "ground_truth"``; numpy alone;
- ``camera``: the objects built as PyBullet bodies on a table and seen through an eye camera by
  ``seriate.vision``'s ``CameraSource`` (PyBullet is imported only here, lazily).

A static display renders the same image at every tick, so its frame is measured once and its
time stamp advanced (the eye does not move during a display).

The object set of a stream is fixed (FeatureFrame): every novel object of the subject is a slot
of every frame, visible only while on the table. Novel objects are of kind ``"cup"`` in the
FeatureFrame's vocabulary ("cup" or "hand"): an object, not a hand.
"""

from __future__ import annotations

import colorsys
import dataclasses
from dataclasses import dataclass

import numpy as np

from ..vision.frame import FeatureFrame

TABLE_Z = 0.75  # [m] table top (the vision probe scene's)
TABLE_RGB = (0.55, 0.40, 0.25)  # the probe scene's table colour
ROW_Y = 0.05  # [m] the row of displayed objects, in front of the child
ROW_HALF_WIDTH = 0.24  # [m]
EYE_POS = (0.0, -0.55, TABLE_Z + 0.35)  # [m] the child's eye, looking at the row

# shape name: (extent factors x, y, z of the scale; silhouette compactness, elongation, image
# principal-axis angle [deg], taper (top vs bottom width, -1..1))
SHAPES: dict[str, tuple[tuple[float, float, float], float, float, float, float]] = {
    "block": ((1.0, 1.0, 1.0), 0.86, 0.05, 0.0, 0.0),
    "slab": ((1.7, 1.0, 0.45), 0.84, 0.70, 0.0, 0.0),
    "tower": ((0.55, 0.55, 1.9), 0.84, 0.75, 90.0, 0.0),
    "ball": ((1.0, 1.0, 1.0), 0.91, 0.02, 0.0, 0.0),
    "cone": ((1.0, 1.0, 1.3), 0.62, 0.30, 90.0, -0.45),
    "capsule": ((0.6, 0.6, 1.7), 0.88, 0.65, 90.0, 0.0),
    "tee": ((1.4, 0.5, 1.2), 0.55, 0.25, 0.0, 0.25),
}


@dataclass(frozen=True)
class NovelObject:
    """One novel object: its name, shape, true colour and size."""

    name: str
    shape: str
    rgb: tuple[float, float, float]
    scale: float  # [m] the shape's unit size

    @property
    def extent(self) -> np.ndarray:
        """World-axis extents [m] standing on the table."""
        return np.asarray(SHAPES[self.shape][0]) * self.scale


def novel_objects(n: int, rng: np.random.Generator, shapes: tuple[str, ...] | None = None) -> list[NovelObject]:
    """``n`` novel objects with distinct colours (hues spread over the wheel from a random start,
    saturated: never skin, never the table) and shapes dealt evenly in random order."""
    shapes = tuple(shapes or SHAPES)
    start = rng.uniform(0.0, 1.0)
    hues = (start + np.arange(n) / n + rng.uniform(-0.15, 0.15, n) / max(n, 1)) % 1.0
    deal = [shapes[k % len(shapes)] for k in range(n)]
    order = rng.permutation(n)
    out = []
    for k in range(n):
        sat, val = rng.uniform(0.75, 1.0), rng.uniform(0.7, 1.0)
        rgb = tuple(float(v) for v in colorsys.hsv_to_rgb(float(hues[k]), sat, val))
        out.append(NovelObject(f"obj{k}", deal[order[k]], rgb, float(rng.uniform(0.04, 0.065))))
    return out


def row_positions(m: int) -> np.ndarray:
    """(m, 2) [m] x, y of m display places, evenly across the row."""
    xs = np.linspace(-ROW_HALF_WIDTH, ROW_HALF_WIDTH, m) if m > 1 else np.zeros(1)
    return np.stack([xs, np.full(m, ROW_Y)], axis=1)


def ground_truth_display(objects: list[NovelObject], shown: list[int], t: float, camera_cfg=None) -> FeatureFrame:
    """The ground-truth FeatureFrame of ``shown`` (indices into ``objects``) standing in a row."""
    from ..vision.config import CameraConfig
    from ..vision.features import encode_units, is_skin

    cfg = camera_cfg or CameraConfig()
    n = len(objects)
    vis = np.zeros(n, bool)
    colour, centre, extent = np.zeros((n, 3)), np.zeros((n, 3)), np.zeros((n, 3))
    orient, elong = np.zeros((n, 2)), np.zeros(n)
    compact, taper = np.zeros(n), np.zeros(n)
    for (x, y), i in zip(row_positions(len(shown)), shown):
        o = objects[i]
        _f, c, e, ang, tp = SHAPES[o.shape]
        vis[i] = True
        colour[i], extent[i] = o.rgb, o.extent
        centre[i] = (x, y, TABLE_Z + extent[i, 2] / 2)
        th = np.radians(ang)
        orient[i] = e * np.cos(2 * th), e * np.sin(2 * th)
        elong[i], compact[i], taper[i] = e, c, tp
    units = encode_units(colour, centre, np.zeros((n, 3)), extent, orient, elong, compact, taper, vis, cfg)  # eq. 1
    on = vis[:, None].astype(float)
    return FeatureFrame(
        t=float(t), object_ids=tuple(o.name for o in objects), kinds=("cup",) * n, visible=vis,
        units=units, colour_context=np.asarray(TABLE_RGB) * on, motion_context=np.zeros((n, 3)),
        skin=is_skin(colour, cfg) & vis, positions=np.where(vis[:, None], centre, np.nan),
        source="ground_truth",
    )


def at_time(frame: FeatureFrame, t: float) -> FeatureFrame:
    """The same static display's frame at time ``t`` [s]."""
    return dataclasses.replace(frame, t=float(t))


class CameraDisplays:
    """The novel objects as PyBullet bodies on a table, seen by one eye camera (``seriate.vision``).

    ``display(shown, t)`` moves the shown objects to their places in the row (the others under the
    table, out of view) and returns the eye's FeatureFrame of that display.
    """

    def __init__(self, objects: list[NovelObject], camera_cfg=None):
        import pybullet as p

        from ..vision.config import CameraConfig
        from ..vision.eyes import CameraSource
        from ..vision.objects import ObjectRef
        from ..vision.probe_scene import box_body, eye_body
        from ..vision.watch import LinkRef, Watch

        self._p = p
        cfg = dataclasses.replace(camera_cfg or CameraConfig(), source="camera", eyes="left")
        self.client = c = p.connect(p.DIRECT)
        box_body(c, (0.0, 0.0, TABLE_Z - 0.02), (0.6, 0.5, 0.02), (*TABLE_RGB, 1.0))
        self.objects = objects
        self.bodies = [_body(p, c, o) for o in objects]
        refs = tuple(ObjectRef(o.name, "cup", b, -1, rgba=(*o.rgb, 1.0)) for o, b in zip(objects, self.bodies))
        eye = LinkRef("child.left_eye", eye_body(c, EYE_POS, (0.0, ROW_Y, TABLE_Z + 0.03)), -1)
        self.watch = Watch(client=c, objects=refs, child_eyes=(eye,))
        self.source = CameraSource(self.watch, cfg, 1.0 / cfg.fps)
        self._hide_all()

    def _hide_all(self) -> None:
        for k, b in enumerate(self.bodies):
            self._p.resetBasePositionAndOrientation(b, [0.1 * k, 3.0, 0.1], [0, 0, 0, 1], physicsClientId=self.client)

    def display(self, shown: list[int], t: float) -> FeatureFrame:
        self._hide_all()
        for (x, y), i in zip(row_positions(len(shown)), shown):
            z = TABLE_Z + self.objects[i].extent[2] / 2
            self._p.resetBasePositionAndOrientation(self.bodies[i], [x, y, z], [0, 0, 0, 1], physicsClientId=self.client)
        self.source._prev_t = None  # a new display: no motion from the previous one
        self.source._prev_centre[:] = np.nan
        return self.source.capture(t)

    def close(self) -> None:
        self._p.disconnect(self.client)


def _body(p, c: int, o: NovelObject) -> int:
    """A static PyBullet body of the object's shape, centred at its origin."""
    ex, ey, ez = o.extent / 2
    rgba = [*o.rgb, 1.0]
    if o.shape in ("block", "slab", "tower"):
        kinds, sizes, poses = [p.GEOM_BOX], [dict(halfExtents=[ex, ey, ez])], [[0, 0, 0]]
    elif o.shape == "ball":
        kinds, sizes, poses = [p.GEOM_SPHERE], [dict(radius=ex)], [[0, 0, 0]]
    elif o.shape == "capsule":
        kinds, sizes, poses = [p.GEOM_CAPSULE], [dict(radius=ex, length=2 * ez - 2 * ex)], [[0, 0, 0]]
    elif o.shape == "cone":  # four stacked discs narrowing upwards
        kinds, sizes, poses = [], [], []
        for k in range(4):
            kinds.append(p.GEOM_CYLINDER)
            sizes.append(dict(radius=ex * (1.0 - 0.22 * k), length=ez / 2))
            poses.append([0, 0, -ez + ez / 4 + k * ez / 2])
    else:  # tee: a bar on a post
        kinds = [p.GEOM_BOX, p.GEOM_BOX]
        sizes = [dict(halfExtents=[ex, ey, ez * 0.25]), dict(halfExtents=[ex * 0.3, ey, ez * 0.75])]
        poses = [[0, 0, ez * 0.75], [0, 0, -ez * 0.25]]
    half = [s.get("halfExtents", [0, 0, 0]) for s in sizes]
    radii = [s.get("radius", 0.0) for s in sizes]
    lengths = [s.get("length", 0.0) for s in sizes]
    vis = p.createVisualShapeArray(
        shapeTypes=kinds, halfExtents=half, radii=radii, lengths=lengths, visualFramePositions=poses,
        rgbaColors=[rgba] * len(kinds), physicsClientId=c,
    )
    col = p.createCollisionShape(p.GEOM_BOX, halfExtents=[ex, ey, ez], physicsClientId=c)
    return p.createMultiBody(0.0, col, vis, basePosition=[0, 3.0, 0.1], physicsClientId=c)
