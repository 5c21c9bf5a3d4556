"""Feature channels from the eyes' images: pure numpy, vectorised over the segmentation labels.

``FeatureExtractor.measure`` turns the eyes' colour images, depth buffers and segmentation
masks into per-object measurements (colour, 3D centre, extents, taper, silhouette moments,
contact points of eq. 2), combining the eyes that see each object; ``encode_units`` maps a
measurement to the external units of eq. 1 (six features x three components in [0, 1]);
``is_skin`` is the skin classifier. The choices are documented in docs/vision.md. No Python
loop runs over objects or pixels: every per-object statistic is one
``np.add/maximum/minimum.reduceat`` over the pixels sorted by label.

Labels: 0..n-1 are the watched objects, then extra groups: the first ``n_measured`` labels are
measured (the objects), the next ``n_counted`` only counted per eye (the caretaker's head, which
only needs a pixel count: a quarter of the measured pixels were its own), the others only mark
pixels for the embedding test (the robots' other links); ``n_labels`` = "anything else" (table,
background, bodies not watched).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .errors import VisionError

N_CONTACTS = 6  # eq. 2: N = 6 contact points on the object's outline
_CONTACT_ANGLES = np.deg2rad(np.arange(N_CONTACTS) * 60.0)  # image directions, y up [rad]
_CONTACT_DIRS = np.stack([np.cos(_CONTACT_ANGLES), np.sin(_CONTACT_ANGLES)], axis=1)  # (6, 2)
_PREV, _NEXT = np.array([5, 0, 1, 2, 3, 4]), np.array([1, 2, 3, 4, 5, 0])  # neighbouring contact directions
_HEX_SIDE = 2.0 / np.sqrt(3.0)  # a hexagon's side over the support values of its two ends
_CONTACT_MARGIN = 1.5  # [px] beyond the outline's support line: always outside the silhouette


class SegLut:
    """Maps TinyRenderer segmentation values (body + ((link + 1) << 24)) to labels, vectorised."""

    LINKS = 128  # columns per body: link + 1 < 128 (the mask's top byte, sign bit excluded)

    def __init__(self, groups: list[list[tuple[int, int]]], n_objects: int, n_measured: int | None = None,
                 n_counted: int = 0):
        """``groups[i]`` lists the (body, link) pairs of label i; the first ``n_objects`` are
        objects, the first ``n_measured`` (default: all) are measured per pixel, the next
        ``n_counted`` only counted per eye."""
        self.n_objects = n_objects
        self.n_labels = len(groups)
        self.n_measured = self.n_labels if n_measured is None else n_measured
        self.n_counted = n_counted
        if self.n_measured + n_counted > self.n_labels:
            raise VisionError(f"{self.n_measured} measured and {n_counted} counted labels but only "
                              f"{self.n_labels} label groups")
        pairs = [(b, lk, i) for i, g in enumerate(groups) for (b, lk) in g]
        if any(lk + 1 >= self.LINKS for _, lk, _ in pairs):
            raise VisionError(f"watched link indices must be below {self.LINKS - 1} (a robot with more links?)")
        n_body = max([b for b, _, _ in pairs], default=0) + 1
        # row = body, column = link + 1; one extra entry at the end: "other" (background too)
        # int8 labels when they fit (a smaller table and output: the lookup runs over every pixel)
        dtype = np.int8 if self.n_labels < np.iinfo(np.int8).max else np.int16
        self.flat = np.full(n_body * self.LINKS + 1, self.n_labels, dtype=dtype)
        for b, lk, i in pairs:
            self.flat[b * self.LINKS + lk + 1] = i

    def __call__(self, seg: np.ndarray) -> np.ndarray:
        seg = seg.reshape(-1)
        key = ((seg & 0xFFFFFF) << 7) + (seg >> 24)  # body * 128 + link + 1, fits in int32
        return np.take(self.flat, key, mode="clip")  # background and unknown bodies -> "other"


@dataclass(frozen=True)
class Rays:
    """Per pixel (H*W rows) ``table`` = (1, ax, ay, col, yup): the camera-frame point is
    depth * (forward + ax right + ay up); (col, yup) the pixel's column and minus its row.
    ``pixel`` (H*W, 11), contiguous, is what ``FeatureExtractor.measure`` gathers per object
    pixel in one ``take``: (1, ax, ay), the pixel's projections on the first three contact
    directions, then (col, yup, col^2, col yup, yup^2) for the image moments: per-pixel
    constants computed once instead of every frame."""

    width: int
    height: int
    table: np.ndarray  # (H*W, 5)
    pixel: np.ndarray  # (H*W, 5) float
    moments: np.ndarray  # (H*W, 5) int32

    @classmethod
    def make(cls, width: int, height: int, fov_deg: float) -> "Rays":
        ty = np.tan(np.deg2rad(fov_deg) / 2.0)
        tx = ty * width / height
        cols, rows = np.meshgrid(np.arange(width), np.arange(height))
        # TinyRenderer samples pixel (col, row) at NDC (2 col / W - 1, 1 - 2 (row + 1) / H)
        # (measured: unprojected planes then match to micrometres; pixel centres do not).
        ax = ((2.0 * cols / width) - 1.0) * tx
        ay = (1.0 - 2.0 * (rows + 1.0) / height) * ty
        table = np.column_stack([np.ones(ax.size), ax.ravel(), ay.ravel(), cols.ravel(), -rows.ravel()])
        table = table.astype(float)
        cy = table[:, 3:5]
        pixel = np.empty((table.shape[0], 5))  # (ax, ay, the three contact projections)
        pixel[:, 0:2] = table[:, 1:3]
        np.matmul(cy, _CONTACT_DIRS[:3].T, out=pixel[:, 2:5])
        moments = np.empty((table.shape[0], 5), dtype=np.int32)  # integers: exact in int32, half the bytes
        moments[:, 0:2] = cy
        np.multiply(cy, cy[:, 0:1], out=moments[:, 2:4], casting="unsafe")  # col^2, col yup
        np.multiply(cy[:, 1], cy[:, 1], out=moments[:, 4], casting="unsafe")  # yup^2
        return cls(width, height, table, pixel, moments)


def linear_depth(d: np.ndarray, near: float, far: float) -> np.ndarray:
    """OpenGL depth-buffer values in [0, 1] to distances along the optical axis [m]."""
    return far * near / (far - (far - near) * d)


@dataclass
class EyeMeasurement:
    """Per-label measurements fused over the eyes. Arrays have L = number of labels rows."""

    count: np.ndarray  # (L,) pixels, summed over the eyes that see the label
    colour: np.ndarray  # (L, 3) mean RGB in [0, 1]
    centre: np.ndarray  # (L, 3) world centre [m]
    extent: np.ndarray  # (L, 3) world-axis extents of the visible surface [m]
    orient: np.ndarray  # (L, 2) image principal axis as elongation * (cos 2 theta, sin 2 theta)
    elongation: np.ndarray  # (L,) 1 - lambda2 / lambda1 of the silhouette's second moments
    compactness: np.ndarray  # (L,) silhouette area over the area of its support hexagon
    taper: np.ndarray  # (L,) (w_top - w_bottom) / (w_top + w_bottom), in [-1, 1]
    contact_colour: np.ndarray  # (L, 3) mean colour at the N = 6 contact points (eq. 2)
    contact_label: np.ndarray  # (E, L, 6) label under each contact point per eye, -1 off the image
    eye_count: np.ndarray  # (E, L) pixels per eye
    counted: np.ndarray  # (E, K) pixels per eye of the K labels only counted (SegLut.n_counted)
    visible: np.ndarray  # (L,) bool: enough pixels and not embedded, in at least one eye


def silhouette_shape(area, mu20, mu11, mu02, h) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Orientation, elongation and compactness of silhouettes from their second central moments
    (mu20, mu11, mu02 [px^2], image y up) and support values h (L, 6) [px] along the contact
    directions (0, 60, .., 300 deg) measured from the centroid.

    orient = elongation * (cos 2 theta, sin 2 theta), theta the principal axis angle (doubled, so
    that theta and theta + 180 deg agree); elongation = 1 - lambda2 / lambda1; compactness =
    area / area of the hexagon of the six support lines (a disc: pi / (2 sqrt 3) = 0.91).
    """
    a = mu20 - mu02
    b = 2.0 * mu11
    rad = np.sqrt(a * a + b * b)
    inv = 2.0 / (mu20 + mu02 + rad + 1e-300)  # 1 / lambda1; all-zero moments give orient 0
    orient = np.empty(a.shape + (2,))
    np.multiply(a, inv, out=orient[..., 0])
    np.multiply(b, inv, out=orient[..., 1])
    elongation = np.minimum(rad * inv, 1.0)
    edge = h.take(_PREV, axis=1)
    edge += h.take(_NEXT, axis=1)
    edge -= h
    edge *= _HEX_SIDE  # hexagon sides
    np.maximum(edge, 0.0, out=edge)
    edge *= h
    hexagon = 0.5 * np.add.reduce(edge, axis=1)
    compact = np.minimum(area / (hexagon + 1e-300), 1.0)
    return orient, elongation, compact


class FeatureExtractor:
    """Measures every label in the eyes' images, in one pass over all eyes' pixels.

    Built once per camera set (the per-call constants are precomputed); ``measure(images)``
    takes the eyes' ``camera.EyeImage`` (rgb (H, W, 4) uint8, depth, seg, eye, forward, up).
    ``radius`` (n,) [m], NaN = estimate from the image; ``container`` (n,) bool: objects others
    can be embedded in (cups). Per eye a label is seen when it has at least ``min_pixels``
    pixels and is not embedded; the estimates of the eyes that see it are combined
    (pixel-weighted).
    """

    def __init__(self, lut: SegLut, rays: Rays, near: float, far: float, radius: np.ndarray,
                 container: np.ndarray, min_pixels: int, n_eyes: int):
        self.lut, self.rays, self.near, self.far, self.min_pixels = lut, rays, near, far, min_pixels
        E, L = n_eyes, lut.n_measured  # per-pixel measurements for labels < L only
        self.E, self.L, self.other = E, L, lut.n_labels
        self.counted = range(L, L + lut.n_counted)
        self.P = rays.width * rays.height
        r = np.full(L, np.nan)
        r[: radius.size] = radius
        self.r = np.tile(r, E)
        self.r_known = np.isfinite(self.r)
        self.cont = np.zeros(self.other + 1, dtype=bool)
        self.cont[: container.size] = container
        self.own = np.tile(np.arange(L), E)[:, None]
        self.eye_px = np.repeat(np.arange(E), L)[:, None] * self.P  # first pixel of each eye's image
        self.g_offset = np.repeat(np.arange(E, dtype=np.int16) * L, self.P)  # per pixel: eye * L
        self._pose_key: bytes | None = None  # the eyes' poses of the last frame and their maps
        self._pose_maps = None

    @staticmethod
    def _poses(images):
        """Origin (mean eye) [m], horizontal axes d, l and per eye the (3, 5) map from a
        camera-frame point to (p - origin, s, t) with its offset (plain floats: 3-vectors)."""
        E = len(images)
        eyes = [im.eye.tolist() for im in images]
        origin = [sum(e[i] for e in eyes) / E for i in range(3)]
        fx, fy = sum(im.forward[0] for im in images), sum(im.forward[1] for im in images)
        if math.hypot(fx, fy) < 1e-3 * E:  # looking straight down or up: the image's up direction
            fx, fy = sum(im.up[0] for im in images), sum(im.up[1] for im in images)
        nrm = math.hypot(fx, fy)
        d = (fx / nrm, fy / nrm, 0.0)
        lh = (-d[1], d[0], 0.0)  # z x d
        maps, offs = [], []
        for im, e in zip(images, eyes):
            f, u = im.forward.tolist(), im.up.tolist()
            rt = [f[1] * u[2] - f[2] * u[1], f[2] * u[0] - f[0] * u[2], f[0] * u[1] - f[1] * u[0]]
            rows = [f, rt, u]  # camera depth, right, up axes in the world
            maps.append([r + [r[0] * d[0] + r[1] * d[1], r[0] * lh[0] + r[1] * lh[1]] for r in rows])
            o = [e[i] - origin[i] for i in range(3)]
            offs.append(o + [o[0] * d[0] + o[1] * d[1], o[0] * lh[0] + o[1] * lh[1]])
        return np.array(origin), np.array(d), np.array(lh), np.array(maps), np.array(offs)

    def measure(self, images) -> EyeMeasurement:
        E, L, other, P = self.E, self.L, self.other, self.P
        EL = E * L
        W, H = self.rays.width, self.rays.height
        seg = np.concatenate([im.seg.reshape(-1) for im in images]) if E > 1 else images[0].seg.reshape(-1)
        lab_all = self.lut(seg)  # (E*P,) labels of each eye's pixels
        idx = np.flatnonzero(lab_all < L)
        g = lab_all.take(idx) + self.g_offset.take(idx)  # label per (eye, object), int16: radix sort
        order = np.argsort(g, kind="stable")
        idx, g = idx.take(order), g.take(order).astype(np.intp)
        pix = idx % P if E > 1 else idx
        count = np.bincount(g, minlength=EL)
        cum = np.cumsum(count)
        present = np.flatnonzero(count)
        starts = (cum - count)[present]

        key = b"".join(v.tobytes() for im in images for v in (im.eye, im.forward, im.up))
        if key != self._pose_key:  # eyes that did not move keep their maps (a watching child sits still)
            self._pose_key, self._pose_maps = key, self._poses(images)
        origin, d_h, l_h, m5, off5 = self._pose_maps
        depth = np.concatenate([im.depth.reshape(-1) for im in images]) if E > 1 else images[0].depth.reshape(-1)
        rgb = np.concatenate([im.rgb.reshape(-1, 4) for im in images]) if E > 1 else images[0].rgb.reshape(-1, 4)
        bounds = [0] + [int(cum[(k + 1) * L - 1]) for k in range(E)]  # pixels are sorted eye by eye
        z = linear_depth(depth.take(idx).astype(float), self.near, self.far)
        px = self.rays.pixel.take(pix, axis=0)  # (m, 5) per-pixel constants (Rays.pixel)
        m = idx.size
        cam = np.empty((m, 3))  # (depth, right, up) in the camera frame [m]
        cam[:, 0] = z
        np.multiply(px[:, 0:2], z[:, None], out=cam[:, 1:3])
        ext = np.empty((m, 9))  # p - origin (3), s, t, contact projections (3), depth
        for k in range(E):  # (at most two eyes)
            a, b = bounds[k], bounds[k + 1]
            tmp = cam[a:b] @ m5[k]
            tmp += off5[k]
            ext[a:b, 0:5] = tmp
        ext[:, 5:8] = px[:, 2:5]  # projections on the contact directions
        ext[:, 8] = z
        sm = np.empty((m, 8))  # colour, pixel (col, yup) and its products: image moments
        sm[:, 0:3] = np.take(rgb, idx, axis=0)[:, :3]
        sm[:, 3:8] = self.rays.moments.take(pix, axis=0)
        hi = np.zeros((EL, 9))
        lo = np.zeros((EL, 9))
        mean = np.zeros((EL, 8))
        if present.size:
            hi[present] = np.maximum.reduceat(ext, starts, axis=0)
            lo[present] = np.minimum.reduceat(ext, starts, axis=0)
            mean[present] = np.add.reduceat(sm, starts, axis=0) / count[present, None]

        # Location: centre from the near side of the visible surface plus the radius (docs/vision.md).
        r = np.where(self.r_known, self.r, 0.5 * (hi[:, 3] - lo[:, 3]))  # unknown: half depth extent
        t_c = 0.5 * (lo[:, 4] + hi[:, 4])
        z_c = 0.5 * (lo[:, 2] + hi[:, 2])
        out = np.empty((EL, 17))  # the per-eye estimates the eyes' fusion averages
        out[:, 0:3] = mean[:, 0:3] * (1.0 / 255.0)  # colour
        out[:, 3:6] = origin + (lo[:, 3] + r)[:, None] * d_h + t_c[:, None] * l_h  # centre (d, l horizontal)
        out[:, 5] = origin[2] + z_c
        out[:, 6:9] = hi[:, :3] - lo[:, :3]  # world-axis extents

        # Taper: lateral extent of the top half against the bottom half (second pass).
        key = 2 * g + (ext[:, 2] > z_c.take(g))
        t_hi = np.full(2 * EL, -np.inf)
        t_lo = np.full(2 * EL, np.inf)
        np.maximum.at(t_hi, key, ext[:, 4])
        np.minimum.at(t_lo, key, ext[:, 4])
        wid = np.maximum(t_hi - t_lo, 0.0).reshape(EL, 2)  # empty halves: -inf -> 0
        den = wid[:, 0] + wid[:, 1]
        out[:, 9] = np.where(den > 0, (wid[:, 1] - wid[:, 0]) / np.where(den > 0, den, 1.0), 0.0)

        # Silhouette moments (a pixel's own variance: 1/12 px^2 per axis) and contact points
        # (eq. 2): just outside the silhouette's support line in 6 directions.
        c2 = mean[:, 3:5]  # (EL, 2) centroid (col, yup)
        rel_support = np.concatenate([hi[:, 5:8], -lo[:, 5:8]], axis=1) - c2 @ _CONTACT_DIRS.T  # (EL, 6)
        mu20 = mean[:, 5] - c2[:, 0] ** 2 + 1.0 / 12.0
        mu11 = mean[:, 6] - c2[:, 0] * c2[:, 1]
        mu02 = mean[:, 7] - c2[:, 1] ** 2 + 1.0 / 12.0
        out[:, 10:12], out[:, 12], out[:, 13] = silhouette_shape(count, mu20, mu11, mu02, rel_support + 0.5)
        along = rel_support + _CONTACT_MARGIN
        pc = np.rint(c2[:, 0:1] + along * _CONTACT_DIRS[:, 0]).astype(np.intp)
        pr = np.rint(-(c2[:, 1:2] + along * _CONTACT_DIRS[:, 1])).astype(np.intp)
        inside = (pc >= 0) & (pc < W) & (pr >= 0) & (pr < H) & (count > 0)[:, None]
        flat = np.where(inside, self.eye_px + pr * W + pc, 0)
        contact_label = np.where(inside, lab_all.take(flat), -1).astype(np.int16, copy=False)
        n_in = inside.sum(axis=1)
        csum = (np.take(rgb, flat, axis=0)[..., :3] * inside[..., None]).sum(axis=1)
        out[:, 14:17] = np.where(n_in[:, None] > 0, csum / (255.0 * np.maximum(n_in, 1))[:, None], out[:, 0:3])

        # Per eye visibility (eq. 1): enough pixels and not embedded. Embedded: at least 3 contact
        # points on containers (cups) other than itself, none on the scene ("other": table,
        # background), and a container nearer to the eye there than the object's nearest pixel (its
        # front wall is in front: a cup merely standing before a larger one is not embedded).
        on_cont = inside & self.cont.take(np.where(inside, contact_label, other)) & (contact_label != self.own)
        on_scene = inside & (contact_label == other)
        nearer = on_cont & (linear_depth(depth.take(flat).astype(float), self.near, self.far) < lo[:, 8:9])
        embedded = (on_cont.sum(axis=1) >= 3) & ~on_scene.any(axis=1) & nearer.any(axis=1)
        seen = (count >= self.min_pixels) & ~embedded

        # Fuse the eyes that see each label, weighted by their pixel counts.
        wts = np.where(seen, count, 0).astype(float).reshape(E, L)
        tot = wts.sum(axis=0)
        wn = wts / np.where(tot > 0, tot, 1.0)
        fused = (out.reshape(E, L, -1) * wn[..., None]).sum(axis=0) if E > 1 else out * wn[0, :, None]
        return EyeMeasurement(
            count=tot.astype(int),
            colour=fused[:, 0:3],
            centre=fused[:, 3:6],
            extent=fused[:, 6:9],
            taper=fused[:, 9],
            orient=fused[:, 10:12],
            elongation=fused[:, 12],
            compactness=fused[:, 13],
            contact_colour=fused[:, 14:17],
            contact_label=contact_label.reshape(E, L, N_CONTACTS),
            eye_count=count.reshape(E, L),
            counted=np.array([[np.count_nonzero(lab_all[k * P:(k + 1) * P] == c) for c in self.counted]
                              for k in range(E)], dtype=int).reshape(E, len(self.counted)),
            visible=tot > 0,
        )


def encode_units(
    colour: np.ndarray,
    centre: np.ndarray,
    velocity: np.ndarray,
    extent: np.ndarray,
    orient: np.ndarray,
    elongation: np.ndarray,
    compactness: np.ndarray,
    taper: np.ndarray,
    visible: np.ndarray,
    cfg,
) -> np.ndarray:
    """External units of eq. 1, (n, 6, 3) in [0, 1]; rows of invisible objects are zero.

    colour: mean RGB; location: centre over cfg's workspace box; motion: |v| per world axis over
    cfg.max_speed (0 speed -> 0); size: world-axis extents over cfg.max_size; shape: (aspect
    ez / (ez + max(ex, ey)), silhouette compactness, 0.5 + 0.5 taper_gain taper); rotation:
    (0.5 + 0.5 elongation cos 2 theta, 0.5 + 0.5 elongation sin 2 theta, elongation).
    """
    lo = np.asarray(cfg.workspace_min, dtype=float)
    hi = np.asarray(cfg.workspace_max, dtype=float)
    n = colour.shape[0]
    u = np.empty((n, 6, 3))
    u[:, 0] = colour
    u[:, 1] = (centre - lo) / (hi - lo)
    u[:, 2] = np.abs(velocity) * (1.0 / cfg.max_speed)
    u[:, 3] = extent * (1.0 / cfg.max_size)
    ez, eh = extent[:, 2], np.maximum(extent[:, 0], extent[:, 1])
    tot = ez + eh
    u[:, 4, 0] = np.where(tot > 0, ez / np.where(tot > 0, tot, 1.0), 0.5)
    u[:, 4, 1] = compactness
    u[:, 4, 2] = 0.5 + 0.5 * cfg.taper_gain * taper
    u[:, 5, 0:2] = 0.5 + 0.5 * orient
    u[:, 5, 2] = elongation
    np.maximum(u, 0.0, out=u)  # clip to [0, 1] (NaN stays NaN, as with np.clip)
    np.minimum(u, 1.0, out=u)
    finite = np.logical_and.reduce(np.isfinite(u.reshape(n, 18)), axis=1)
    u[~(visible & finite)] = 0.0  # eq. 1 (and no NaN ever leaves)
    return u


def is_skin(colour: np.ndarray, cfg) -> np.ndarray:
    """Skin classifier on the colour feature (n, 3): HSV hue in [0, skin_hue_max] deg, saturation
    in [skin_sat_min, skin_sat_max], value >= skin_val_min. Hue and saturation do not change when
    shading scales the colour, so lit (camera) and true (ground-truth) colours classify alike."""
    mx = np.maximum.reduce(colour, axis=1)
    mn = np.minimum.reduce(colour, axis=1)
    c = mx - mn
    r, g, b = colour[:, 0], colour[:, 1], colour[:, 2]
    red_max = (r >= g) & (r >= b) & (c > 0)  # then mx = r > 0: the divisions below are safe there
    sat = c / np.where(mx > 0, mx, 1.0)  # rows that are not red_max do not count
    hue = 60.0 * (g - b) / np.where(c > 0, c, 1.0)  # [deg], red sector
    return (
        red_max
        & (hue >= 0.0)
        & (hue <= cfg.skin_hue_max)
        & (sat >= cfg.skin_sat_min)
        & (sat <= cfg.skin_sat_max)
        & (mx >= cfg.skin_val_min)
    )
