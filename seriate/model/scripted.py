"""A scripted FeatureFrame stream of a caretaker nesting cups (source ``"scripted"``).

Not the simulator: a kinematic script that produces the external units (eq. 1) and contexts
(eq. 2) directly, encoded as the vision stage encodes them (colour RGB, location over the
workspace box, motion |v| per axis over max_speed, size over max_size, shape, rotation =
0.5 + 0.5 elongation * principal axis). It exists to test and benchmark the model without the
physics, and to give the retrieval stage recorded streams. Each step of a demonstration moves
one cup into another: the right hand reaches towards the acting cup, shapes (turns its principal
axis), grasps it, carries it over the recipient, lowers it in (the acting cup, and whatever it
holds, then disappears), opens, and returns to rest; the caretaker looks at the acting cup until
it is nested, then at the recipient. Timing, layout and sensor noise vary with the seed.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .errors import ModelError

WORKSPACE_MIN = np.array([-0.6, -0.6, 0.5])  # [m]
WORKSPACE_MAX = np.array([0.6, 0.6, 1.3])  # [m]
MAX_SPEED = 0.5  # [m/s] -> motion unit 1
MAX_SIZE = 0.3  # [m] -> size unit 1
TABLE_Z = 0.75  # [m]
CUP_COLOURS = np.array([[0.8, 0.2, 0.2], [0.2, 0.6, 0.25], [0.2, 0.3, 0.75], [0.8, 0.7, 0.1], [0.6, 0.2, 0.7]])
SKIN = np.array([0.85, 0.65, 0.5])
TABLE = np.array([0.45, 0.4, 0.35])
BACKDROP = np.array([0.3, 0.3, 0.35])
HEAD = np.array([0.0, 0.8, 1.2])  # [m] caretaker's eyes
HAND_OPEN_AXIS = np.array([0.0, 0.0, 1.0])
HAND_SHAPED_AXIS = np.array([-1.0, 0.0, 0.0])
HAND_ELONGATION = 0.6
CUP_ELONGATION = 0.1


@dataclass(frozen=True)
class Step:
    """One demonstrated step, with the times it happened [s]."""

    acting: str
    recipient: str
    t_shape: float
    t_grasp: float
    t_carry: float
    t_nest: float


def _minjerk(s: np.ndarray) -> np.ndarray:
    s = np.clip(s, 0.0, 1.0)
    return s**3 * (10 - 15 * s + 6 * s**2)


class ScriptedDemonstration:
    """Right-hand nesting of ``order[0]`` into ``order[1]``, then ``order[1]`` into ``order[2]``..."""

    def __init__(self, n_cups: int = 3, seed: int = 0, fps: float = 30.0, noise: float = 0.004,
                 order: tuple[int, ...] | None = None, frame_type=None):
        """``noise``: standard deviation of the units' sensor noise; ``order``: cup indices, the
        first nested into the second, that into the third...; ``frame_type``: the class of the
        frames (default :class:`seriate.vision.frame.FeatureFrame`)."""
        if not 2 <= n_cups <= len(CUP_COLOURS):
            raise ModelError(f"n_cups = {n_cups}: the scripted demonstration has 2 to {len(CUP_COLOURS)} cups")
        if not fps > 0:
            raise ModelError(f"fps = {fps}: expected a positive frame rate [Hz]")
        if frame_type is None:
            from ..vision.frame import FeatureFrame as frame_type
        self.frame_type = frame_type
        self.rng = np.random.default_rng(seed)
        self.n_cups, self.fps, self.noise = n_cups, fps, noise
        self.order = tuple(order) if order is not None else tuple(range(n_cups))
        cups = [f"cup{k}" for k in range(n_cups)]
        self.object_ids = tuple(cups + ["caretaker.left_hand", "caretaker.right_hand"])
        self.kinds = tuple(["cup"] * n_cups + ["hand", "hand"])
        rng = self.rng
        slots = rng.permutation(n_cups)
        x = (np.arange(n_cups) - (n_cups - 1) / 2) * 0.16
        self.cup_pos = np.stack([x[slots] + rng.uniform(-0.015, 0.015, n_cups),
                                 0.3 + rng.uniform(-0.02, 0.02, n_cups),
                                 np.full(n_cups, TABLE_Z)], axis=1)
        self.cup_size = np.array([[0.06, 0.06, 0.06]]) * (1.0 + 0.22 * np.arange(n_cups))[:, None]
        self.cup_pos[:, 2] += self.cup_size[:, 2] / 2
        self.rest = {"caretaker.right_hand": np.array([0.3, 0.55, 0.9]),
                     "caretaker.left_hand": np.array([-0.3, 0.55, 0.9])}
        self._build()

    # -- the script --------------------------------------------------------------------------------
    def _build(self) -> None:
        rng, dt = self.rng, 1.0 / self.fps
        n = len(self.object_ids)
        nc = self.n_cups
        right = self.object_ids.index("caretaker.right_hand")
        frames_pos, frames_axis, frames_vis, gaze_at = [], [], [], []
        pos = np.vstack([self.cup_pos, self.rest["caretaker.left_hand"], self.rest["caretaker.right_hand"]])
        axis = np.tile(np.array([0.0, 0.0, 1.0]), (n, 1))
        vis = np.ones(n, bool)
        inside = np.full(nc, -1)  # cup k is in cup inside[k]
        t = 0.0
        self.steps: list[Step] = []

        def dur(s):
            return s * rng.uniform(0.85, 1.15)

        def emit(k_frames, hand_path=None, carried=(), axis_path=None, look=-1):
            nonlocal t
            for k in range(k_frames):
                s = (k + 1) / k_frames
                if hand_path is not None:
                    a, b = hand_path
                    new = a + (b - a) * _minjerk(np.array(s))
                    delta = new - pos[right]
                    pos[right] = new
                    for c in carried:
                        pos[c] = pos[c] + delta
                if axis_path is not None:
                    a, b = axis_path
                    v = a + (b - a) * _minjerk(np.array(s))
                    axis[right] = v / np.linalg.norm(v)
                frames_pos.append(pos.copy())
                frames_axis.append(axis.copy())
                frames_vis.append(vis.copy())
                gaze_at.append(look)
                t += dt

        def frames(seconds):
            return max(1, int(round(dur(seconds) * self.fps)))

        emit(frames(1.0), look=self.order[0])
        for a, b in zip(self.order[:-1], self.order[1:]):
            carried = [a] + [k for k in range(nc) if self._contains(inside, a, k)]
            pre = pos[a] + np.array([0.0, 0.14, 0.07])
            grasp = pos[a] + np.array([0.0, 0.045, 0.03])
            emit(frames(1.2), (pos[right].copy(), pre), look=a)
            emit(frames(0.3), look=a)
            t_shape = t
            emit(frames(0.4), axis_path=(HAND_OPEN_AXIS, HAND_SHAPED_AXIS), look=a)
            emit(frames(0.3), look=a)
            t_grasp = t
            emit(frames(0.6), (pos[right].copy(), grasp), look=a)
            emit(frames(0.4), look=a)
            t_carry = t
            lift = pos[right] + np.array([0.0, 0.0, 0.14])
            emit(frames(0.5), (pos[right].copy(), lift), carried=carried, look=a)
            over = self.cup_pos[b] + np.array([0.0, 0.0, 0.12]) + (pos[right] - pos[a])
            emit(frames(1.2), (pos[right].copy(), over), carried=carried, look=a)
            down = self.cup_pos[b] + np.array([0.0, 0.0, 0.01]) + (pos[right] - pos[a])
            emit(frames(0.6), (pos[right].copy(), down), carried=carried, look=a)
            for c in carried:
                vis[c] = False
            inside[a] = b
            t_nest = t
            emit(frames(0.4), look=b)
            emit(frames(0.4), axis_path=(HAND_SHAPED_AXIS, HAND_OPEN_AXIS), look=b)
            away = pos[right] + np.array([0.0, 0.15, 0.08])
            emit(frames(0.5), (pos[right].copy(), away), look=b)
            emit(frames(1.0), (pos[right].copy(), self.rest["caretaker.right_hand"]), look=b)
            emit(frames(0.6), look=b)
            self.steps.append(Step(self.object_ids[a], self.object_ids[b], t_shape, t_grasp, t_carry, t_nest))
        self._pos = np.array(frames_pos)
        self._axis = np.array(frames_axis)
        self._vis = np.array(frames_vis)
        self._gaze = np.array(gaze_at)

    @staticmethod
    def _contains(inside: np.ndarray, outer: int, k: int) -> bool:
        seen = set()
        while inside[k] >= 0 and k not in seen:
            seen.add(k)
            k = inside[k]
            if k == outer:
                return True
        return False

    # -- the stream -------------------------------------------------------------------------------
    @property
    def duration(self) -> float:
        return len(self._pos) / self.fps

    def expected_order(self) -> list[str]:
        """The demonstrated steps as :meth:`LearnedStructure.demonstrated_order` names them."""
        h = "caretaker.right_hand"
        contents: dict[str, list[str]] = {c: [] for c in self.object_ids[: self.n_cups]}

        def names(objs):
            return ", ".join(sorted(objs, key=self.object_ids.index))

        out = []
        for s in self.steps:
            held = [s.acting] + contents[s.acting]
            out += [f"shape({h})", f"grasp({names(held + [h])})", f"carry({names(held + [h])})",
                    f"nest({names(held + [s.recipient] + contents[s.recipient] + [h])})"]
            contents[s.recipient] += held
        return out

    def __iter__(self):
        rng, dt = self.rng, 1.0 / self.fps
        n = len(self.object_ids)
        nc = self.n_cups
        colour = np.vstack([CUP_COLOURS[:nc], SKIN, SKIN])
        context = np.vstack([np.tile(TABLE, (nc, 1)), BACKDROP, BACKDROP])
        size = np.vstack([self.cup_size, [0.09, 0.05, 0.1], [0.09, 0.05, 0.1]]) / MAX_SIZE
        shape = np.vstack([np.tile([0.5, CUP_ELONGATION, 0.62], (nc, 1)), [0.55, 0.4, 0.5], [0.55, 0.4, 0.5]])
        elong = np.array([CUP_ELONGATION] * nc + [HAND_ELONGATION] * 2)
        skin = np.array([False] * nc + [True, True])
        prev = self._pos[0]
        for k in range(len(self._pos)):
            pos, vis = self._pos[k], self._vis[k]
            vel = (pos - prev) / dt if k else np.zeros_like(pos)
            prev = pos
            u = np.empty((n, 6, 3))
            u[:, 0] = colour
            u[:, 1] = (pos - WORKSPACE_MIN) / (WORKSPACE_MAX - WORKSPACE_MIN)
            u[:, 2] = np.abs(vel) / MAX_SPEED
            u[:, 3] = size
            u[:, 4] = shape
            u[:, 5] = 0.5 + 0.5 * elong[:, None] * self._axis[k]
            u = u + rng.normal(0.0, self.noise, u.shape)
            u = np.clip(u, 0.0, 1.0)
            u[~vis] = 0.0  # eq. 1
            cctx = np.where(vis[:, None], np.clip(context + rng.normal(0, self.noise, context.shape), 0, 1), 0.0)
            mctx = np.tile(u[vis, 2].mean(axis=0), (n, 1)) if vis.any() else np.zeros((n, 3))
            g = self._gaze[k]
            if g >= 0:
                target = pos[g] + rng.normal(0, 0.01, 3)
                gd = (target - HEAD) / np.linalg.norm(target - HEAD)
            else:
                gd = np.full(3, np.nan)
            yield self.frame_type(
                t=k * dt, object_ids=self.object_ids, kinds=self.kinds, visible=vis.copy(), units=u,
                colour_context=cctx, motion_context=np.where(vis[:, None], mctx, 0.0), skin=skin.copy(),
                positions=np.where(vis[:, None], pos, np.nan), gaze_origin=HEAD.copy(),
                gaze_direction=gd, source="scripted",
            )


def scene_frame(t: float, objects: list[dict], gaze_at: int | None = None, frame_type=None,
                rng: np.random.Generator | None = None, noise: float = 0.0):
    """One frame of a hand-made scene. Each object is a dict with ``id``, ``kind`` ("cup" or
    "hand"), ``position`` [m] and optionally ``velocity`` [m/s], ``colour`` (RGB), ``context``
    (RGB around it), ``size`` (extents [m]), ``axis`` (principal axis), ``visible``. ``gaze_at``:
    index of the object the caretaker looks at."""
    if frame_type is None:
        from ..vision.frame import FeatureFrame as frame_type
    n = len(objects)
    u = np.zeros((n, 6, 3))
    cctx = np.zeros((n, 3))
    pos = np.full((n, 3), np.nan)
    vis = np.array([o.get("visible", True) for o in objects])
    for k, o in enumerate(objects):
        hand = o["kind"] == "hand"
        p = np.asarray(o["position"], float)
        u[k, 0] = o.get("colour", SKIN if hand else CUP_COLOURS[k % len(CUP_COLOURS)])
        u[k, 1] = (p - WORKSPACE_MIN) / (WORKSPACE_MAX - WORKSPACE_MIN)
        u[k, 2] = np.abs(np.asarray(o.get("velocity", (0.0, 0.0, 0.0)), float)) / MAX_SPEED
        u[k, 3] = np.asarray(o.get("size", (0.09, 0.05, 0.1) if hand else (0.06, 0.06, 0.06)), float) / MAX_SIZE
        u[k, 4] = (0.55, 0.4, 0.5) if hand else (0.5, CUP_ELONGATION, 0.62)
        elong = HAND_ELONGATION if hand else CUP_ELONGATION
        u[k, 5] = 0.5 + 0.5 * elong * np.asarray(o.get("axis", (0.0, 0.0, 1.0)), float)
        cctx[k] = o.get("context", BACKDROP if hand else TABLE)
        pos[k] = p
    if rng is not None and noise > 0:
        u = u + rng.normal(0.0, noise, u.shape)
    u = np.clip(u, 0.0, 1.0)
    u[~vis] = 0.0
    cctx[~vis] = 0.0
    mctx = np.where(vis[:, None], u[vis, 2].mean(axis=0) if vis.any() else 0.0, 0.0)
    if gaze_at is not None:
        gd = (pos[gaze_at] - HEAD) / np.linalg.norm(pos[gaze_at] - HEAD)
    else:
        gd = np.full(3, np.nan)
    return frame_type(
        t=t, object_ids=tuple(o["id"] for o in objects), kinds=tuple(o["kind"] for o in objects),
        visible=vis, units=u, colour_context=cctx, motion_context=mctx,
        skin=np.array([o["kind"] == "hand" for o in objects]), positions=np.where(vis[:, None], pos, np.nan),
        gaze_origin=HEAD.copy(), gaze_direction=gd, source="scripted",
    )
