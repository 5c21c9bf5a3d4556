"""What an episode's recording holds, gathered while the episode runs; pure numpy (no Rerun, no
PyBullet), so that everything logged is assembled and tested without the viewer extra.

A :class:`Tape` keeps, per phase ("watching", "imitating"), one :class:`Sample` per frame the
child's camera delivered: the simulated time, the world pose of every visual part of the scene
(:class:`Part`: the table, each link of both humanoids, each cup), the palms, which hands hold a
cup, the caretaker's gaze target, the child's eye pose and, at ``image_fps``, the image of each
eye the child rendered (``Phase.eyes``: both with ``camera.eyes = "both"``, else the one) with its
per-pixel object labels; and the attention state the child computed from that frame (its
saliency after inhibition V^SA, eq. 9; inhibition V^I, eq. 7; the focus, eq. 6).

The pure helpers turn those into what the viewer shows: :func:`image_marks` (each object's
pixel centre and saliency, the attended object's outline), :func:`gaze_point` (where the child's
optical axis meets the table), :func:`structure_graph` (cell assemblies and precedence links as
nodes and edges laid out by step, as Figure 4).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

PHASES = ("watching", "imitating")
IMAGE_FPS = 10.0  # [frames/s] of simulated time: eye images kept for the recording


@dataclass(frozen=True)
class Shape:
    """One visual shape of a part, in the part's frame: a box (``size`` = full extents [m]) or a
    sphere (``size`` = (r, r, r) radius [m])."""

    kind: str  # "box" or "sphere"
    size: tuple[float, float, float]
    position: tuple[float, float, float]  # [m] in the part's frame
    quaternion: tuple[float, float, float, float]  # xyzw
    rgba: tuple[float, float, float, float]


@dataclass(frozen=True)
class Part:
    """A rigid piece of the scene drawn in the viewer: ``path`` like "caretaker/left_forearm"."""

    path: str
    shapes: tuple[Shape, ...]


@dataclass
class Sample:
    t: float  # [s] simulated time of the phase's world
    poses: np.ndarray  # (n_parts, 7) [m] position, quaternion xyzw of each part's frame
    palms: np.ndarray  # (4, 3) [m] caretaker left, right, child left, right
    held: tuple[str, ...]  # hands holding a cup, e.g. ("caretaker.right",)
    gaze_target: np.ndarray  # (3,) [m] where the caretaker looks (NaN: nowhere in particular)
    eye: np.ndarray  # (3,) [m] the child's eye
    forward: np.ndarray  # (3,) its optical axis
    focus: int  # the attended object (eq. 6 winner), -1 none
    V_SA: np.ndarray  # (n_objects,) saliency after inhibition (eq. 9)
    V_I: np.ndarray  # (n_objects,) inhibition (eq. 7)
    positions: np.ndarray  # (n_objects, 3) [m] where the child perceives each object (NaN: unseen)
    images: tuple[np.ndarray, ...] = ()  # (H, W, 3) uint8 per eye of ``Phase.eyes`` (none: no image due)
    labels: tuple[np.ndarray, ...] = ()  # (H, W) int16 per eye: object index per pixel, >= n_objects: other

    @property
    def image(self) -> np.ndarray | None:
        """The first eye's image, or None."""
        return self.images[0] if self.images else None


@dataclass
class Phase:
    name: str
    parts: list[Part]
    object_ids: tuple[str, ...] = ()
    samples: list[Sample] = field(default_factory=list)
    table_z: float = float("nan")  # [m] table top
    eyes: tuple[str, ...] = ()  # the eyes whose images the samples hold, e.g. ("left", "right")

    def times(self) -> np.ndarray:
        return np.array([s.t for s in self.samples], float)


@dataclass
class Tape:
    """The recording's data of one episode, phase by phase."""

    image_fps: float = IMAGE_FPS
    phases: dict[str, Phase] = field(default_factory=dict)
    capture_time: float = 0.0  # [s] wall time spent gathering while the episode ran (for the benchmark)
    write_time: float = 0.0  # [s] wall time spent writing the recording
    import_time: float = 0.0  # [s] wall time importing rerun-sdk (once per process)

    def begin(self, name: str, parts: list[Part], table_z: float) -> Phase:
        if name not in PHASES:
            raise ValueError(f"unknown phase {name!r}")
        self.phases[name] = Phase(name, list(parts), table_z=float(table_z))
        return self.phases[name]

    def wants_image(self, phase: str, t: float) -> bool:
        """Is an eye image due at ``t`` [s] (``image_fps`` of simulated time)?"""
        ph = self.phases[phase]
        last = next((s.t for s in reversed(ph.samples) if s.image is not None), None)
        return last is None or t - last >= 1.0 / self.image_fps - 1e-9


def image_marks(labels: np.ndarray, object_ids: tuple[str, ...], saliency: np.ndarray,
                focus: int) -> dict:
    """What the eye image is marked with: for each object in view, its pixel centre (x = column,
    y = row) and saliency (eq. 9); the attended object's (``focus``) outline pixels and bounding box.

    Returns {"centres": (k, 2), "names": [k], "saliency": (k,), "outline": (m, 2),
    "box": (x0, y0, x1, y1) or None}."""
    from ..imitation.figures import outline

    lab = np.asarray(labels)
    n = len(object_ids)
    flat = lab.reshape(-1).astype(np.int64)
    inside = (flat >= 0) & (flat < n)
    rows, cols = np.divmod(np.flatnonzero(inside), lab.shape[1])
    k = flat[inside]
    count = np.bincount(k, minlength=n)[:n]
    cx = np.bincount(k, weights=cols, minlength=n)[:n]
    cy = np.bincount(k, weights=rows, minlength=n)[:n]
    seen = np.flatnonzero(count > 0)
    centres = [(cx[i] / count[i], cy[i] / count[i]) for i in seen]
    names = [object_ids[i] for i in seen]
    sal = [float(saliency[i]) if i < len(saliency) else 0.0 for i in seen]
    edge_pts, box = np.zeros((0, 2)), None
    if 0 <= focus < n and count[focus] > 0:
        mask = lab == focus
        r, c = np.nonzero(outline(mask))
        edge_pts = np.stack([c, r], axis=1).astype(float)
        r, c = np.nonzero(mask)
        box = (float(c.min()), float(r.min()), float(c.max() + 1), float(r.max() + 1))
    return {"centres": np.array(centres, float).reshape(-1, 2), "names": names, "saliency": np.array(sal),
            "outline": edge_pts, "box": box}


def gaze_point(eye: np.ndarray, forward: np.ndarray, table_z: float, reach: float = 2.0) -> np.ndarray:
    """Where the optical axis from ``eye`` along ``forward`` meets the table top (z = ``table_z``),
    or the point ``reach`` metres along it when it does not point down at the table."""
    eye, forward = np.asarray(eye, float), np.asarray(forward, float)
    if forward[2] < -1e-6 and np.isfinite(table_z):
        s = (table_z - eye[2]) / forward[2]
        if 0 < s < reach:
            return eye + s * forward
    return eye + reach * forward


def structure_graph(structure, min_weight: float = 0.1) -> dict:
    """The learned structure as a graph laid out as Figure 4 (one column per demonstrated step):
    nodes "CA<i>" with their labels, positions (x = step, y = order within it), and whether each
    is visible or a target state; directed edges j -> i for precedence weights w_ji of at least
    ``min_weight`` times the strongest, with their weights normalised to it."""
    from ..model.figures import TARGET_KINDS, ca_label, step_columns

    m = len(structure)
    pos = np.zeros((m, 2))
    for c, members in enumerate(step_columns(structure)):
        for r, i in enumerate(members):
            pos[i] = (200.0 * c, 60.0 * r)
    W = np.clip(np.asarray(structure.W_P, float), 0.0, None)
    top = W.max() if W.size and W.max() > 0 else 1.0
    js, is_ = np.nonzero(W >= min_weight * top) if m else (np.zeros(0, int), np.zeros(0, int))
    return {
        "ids": [f"CA{i}" for i in range(m)],
        "labels": [f"CA{i} " + ca_label(structure, i).replace("\n", " ") for i in range(m)],
        "positions": pos,
        "visible": np.asarray(structure.visible, bool).copy(),
        "target": np.array([k in TARGET_KINDS for k in structure.kinds], bool),
        "edges": [(f"CA{j}", f"CA{i}") for j, i in zip(js, is_)],
        "weights": np.array([W[j, i] / top for j, i in zip(js, is_)]),
    }
