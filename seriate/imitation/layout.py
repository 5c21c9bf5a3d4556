"""Where the cups stand when the child imitates: in its own reach, on its side of the table.

The caretaker demonstrates on its half of the table, beyond the child's reach; for the
imitation the cups are handed to the child. By default they keep the demonstration's initial
arrangement as each actor sees it (the array turned by 180 degrees about the table's vertical
axis, so the caretaker's right-hand cup is at the child's right hand), scaled into the child's
cups area and pushed apart where scaling brought two rims closer than ``cup_gap``. With
``rescramble`` they are handed back in a new scrambled array (a random layout in the child's
area from another seed), as in Greenfield's protocol.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from ..errors import LayoutError
from ..world.config import WorldConfig
from ..world.layout import check_layout, cups_area, random_layout, rim_radii
from .config import ImitationConfig

RESCRAMBLE_SEED = 7919  # added to the episode's seed for the rescrambled array
_PUSH_ITERATIONS = 200


def child_area_config(world: WorldConfig, icfg: ImitationConfig) -> WorldConfig:
    """A WorldConfig whose cups area is the child's (``ImitationConfig.workspace_*``)."""
    return dataclasses.replace(world, layout_near=world.caretaker_distance + icfg.workspace_near,
                               layout_depth=icfg.workspace_depth, layout_width=icfg.workspace_width)


def _push_apart(xy: np.ndarray, r: np.ndarray, gap: float, box) -> np.ndarray:
    x0, x1, y0, y1 = box
    xy = xy.copy()
    for _ in range(_PUSH_ITERATIONS):
        moved = False
        for i in range(len(xy)):
            for j in range(i + 1, len(xy)):
                d = xy[j] - xy[i]
                dist = float(np.linalg.norm(d))
                need = r[i] + r[j] + gap
                if dist < need:
                    u = d / dist if dist > 1e-9 else np.array([0.0, 1.0])
                    push = 0.5 * (need - dist) + 1e-4
                    xy[i] -= u * push
                    xy[j] += u * push
                    moved = True
        xy[:, 0] = np.clip(xy[:, 0], x0 + r, x1 - r)
        xy[:, 1] = np.clip(xy[:, 1], y0 + r, y1 - r)
        if not moved:
            break
    return xy


def child_layout(world: WorldConfig, icfg: ImitationConfig, demo_xy: np.ndarray | None, rescramble: bool = False,
                 seed: int = 0) -> np.ndarray:
    """(n_cups, 2) cup centres [m] in the child's area (LayoutError if they cannot fit)."""
    area_cfg = child_area_config(world, icfg)
    if rescramble or demo_xy is None:
        return random_layout(area_cfg, seed + RESCRAMBLE_SEED)
    sx0, sx1, sy0, sy1 = cups_area(world)
    cx0, cx1, cy0, cy1 = cups_area(area_cfg)
    src_c = np.array([(sx0 + sx1) / 2, (sy0 + sy1) / 2])
    dst_c = np.array([(cx0 + cx1) / 2, (cy0 + cy1) / 2])
    scale = min(1.0, (cx1 - cx0) / max(sx1 - sx0, 1e-9), (cy1 - cy0) / max(sy1 - sy0, 1e-9))
    xy = dst_c - scale * (np.asarray(demo_xy, float) - src_c)  # turned by 180 degrees
    r = rim_radii(world.n_cups)
    xy = _push_apart(xy, r, world.cup_gap, (cx0, cx1, cy0, cy1))
    try:
        check_layout(area_cfg, xy)
    except LayoutError:
        return random_layout(area_cfg, seed)
    return xy
