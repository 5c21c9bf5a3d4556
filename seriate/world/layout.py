"""Initial layouts of the cups on the table: the standard scrambled array and seeded random ones.

A layout is an (n_cups, 2) array of cup centres [m] (world X, Y) on the table top, cup k at row
k. Every cup's rim lies inside the cups' area (``WorldConfig.layout_*``, on the caretaker's half
of the table) and two rims are at least ``cup_gap`` apart, so no layout starts with two cups
interpenetrating or off the table. A layout that cannot fit raises :class:`LayoutError`.
"""

from __future__ import annotations

import numpy as np

from ..errors import LayoutError
from ..robots import cup_spec
from .config import WorldConfig

#: Standard scrambled arrays (Greenfield et al., 1972, presented the cups in a fixed scrambled
#: order): position along the row (caretaker's right to left) -> cup index.
STANDARD_ORDER = {
    2: (1, 0),
    3: (1, 2, 0),
    4: (2, 0, 3, 1),
    5: (1, 3, 0, 4, 2),
    6: (3, 0, 4, 1, 5, 2),
    7: (3, 6, 1, 4, 0, 5, 2),
    8: (5, 1, 6, 2, 7, 3, 0, 4),
}
_TRIES_PER_CUP = 400
_RESTARTS = 60


def cups_area(cfg: WorldConfig) -> tuple[float, float, float, float]:
    """(x_min, x_max, y_min, y_max) [m] of the cups' area in the world."""
    x0 = -cfg.caretaker_distance + cfg.layout_near
    return x0, x0 + cfg.layout_depth, -cfg.layout_width / 2, cfg.layout_width / 2


def rim_radii(n: int) -> np.ndarray:
    return np.array([cup_spec(k).rim_radius for k in range(n)])


def _table_bounds(cfg: WorldConfig) -> tuple[float, float, float, float]:
    return -cfg.table_length / 2, cfg.table_length / 2, -cfg.table_width / 2, cfg.table_width / 2


def check_layout(cfg: WorldConfig, xy: np.ndarray) -> None:
    """Raise LayoutError if a cup is off the table or two cups interpenetrate."""
    xy = np.asarray(xy, dtype=float)
    if xy.shape != (cfg.n_cups, 2) or not np.all(np.isfinite(xy)):
        raise LayoutError(f"a layout is {cfg.n_cups} finite (x, y) centres, got shape {xy.shape}")
    r = rim_radii(cfg.n_cups)
    tx0, tx1, ty0, ty1 = _table_bounds(cfg)
    for k, ((x, y), rk) in enumerate(zip(xy, r)):
        if x - rk < tx0 or x + rk > tx1 or y - rk < ty0 or y + rk > ty1:
            raise LayoutError(f"cup{k} at ({x:.3f}, {y:.3f}) m is (partly) off the table")
    for i in range(len(r)):
        for j in range(i + 1, len(r)):
            if np.hypot(*(xy[i] - xy[j])) < r[i] + r[j]:
                raise LayoutError(f"cup{i} and cup{j} would interpenetrate at their start positions")


def _area_on_table(cfg: WorldConfig) -> tuple[float, float, float, float]:
    x0, x1, y0, y1 = cups_area(cfg)
    tx0, tx1, ty0, ty1 = _table_bounds(cfg)
    return max(x0, tx0), min(x1, tx1), max(y0, ty0), min(y1, ty1)


def _no_fit(cfg: WorldConfig, what: str) -> LayoutError:
    x0, x1, y0, y1 = _area_on_table(cfg)
    return LayoutError(
        f"{what}: {cfg.n_cups} cups (rims up to {2 * rim_radii(cfg.n_cups).max():.3f} m wide, "
        f"{cfg.cup_gap} m apart) do not fit in the cups' area of {max(0.0, x1 - x0):.3f} x "
        f"{max(0.0, y1 - y0):.3f} m on the table; enlarge world.layout_depth / world.layout_width "
        "(and the table) or use fewer cups"
    )


def standard_layout(cfg: WorldConfig) -> np.ndarray:
    """The standard scrambled array: one row across the area, or two rows if one is too wide.

    Row positions run from the caretaker's right (-Y) to its left (+Y); with two rows the first
    half of the order is the near row.
    """
    n, order = cfg.n_cups, STANDARD_ORDER[cfg.n_cups]
    r = rim_radii(n)
    x0, x1, y0, y1 = _area_on_table(cfg)
    for rows in (1, 2):
        per_row = -(-n // rows)
        chunks = [order[i * per_row:(i + 1) * per_row] for i in range(rows)]
        depth = [max(r[k] for k in chunk) for chunk in chunks]  # half-depth of each row
        if rows == 1:
            xs = [(x0 + x1) / 2]
            fits_x = x1 - x0 >= 2 * depth[0]
        else:
            xs = [x0 + depth[0], x1 - depth[1]]
            fits_x = xs[1] - xs[0] >= depth[0] + depth[1] + cfg.cup_gap
        widths = [sum(2 * r[k] for k in chunk) + cfg.cup_gap * (len(chunk) - 1) for chunk in chunks]
        if not fits_x or max(widths) > y1 - y0:
            continue
        xy = np.zeros((n, 2))
        for chunk, x, total in zip(chunks, xs, widths):
            y = (y0 + y1) / 2 - total / 2
            for k in chunk:
                xy[k] = (x, y + r[k])
                y += 2 * r[k] + cfg.cup_gap
        check_layout(cfg, xy)
        return xy
    raise _no_fit(cfg, "standard layout")


def random_layout(cfg: WorldConfig, seed: int | None = None) -> np.ndarray:
    """Cup centres drawn uniformly in the area from ``seed`` (default ``cfg.seed``), largest first."""
    rng = np.random.default_rng(cfg.seed if seed is None else seed)
    n = cfg.n_cups
    r = rim_radii(n)
    x0, x1, y0, y1 = _area_on_table(cfg)
    if x1 - x0 < 2 * r.max() or y1 - y0 < 2 * r.max():
        raise _no_fit(cfg, "random layout")
    for _ in range(_RESTARTS):
        xy = np.zeros((n, 2))
        placed: list[int] = []
        for k in range(n - 1, -1, -1):
            for _ in range(_TRIES_PER_CUP):
                c = rng.uniform((x0 + r[k], y0 + r[k]), (x1 - r[k], y1 - r[k]))
                if all(np.hypot(*(c - xy[j])) >= r[k] + r[j] + cfg.cup_gap for j in placed):
                    xy[k] = c
                    placed.append(k)
                    break
            else:
                break
        if len(placed) == n:
            check_layout(cfg, xy)
            return xy
    raise _no_fit(cfg, "random layout")


def perturb_layout(cfg: WorldConfig, xy: np.ndarray, radius: float, seed: int) -> np.ndarray:
    """``xy`` with every cup centre moved by a seeded random offset of at most ``radius`` [m]
    (uniform over the disc). For robustness checks: an outcome that flips under a sub-millimetre
    shift sits on a knife edge, where another CPU's last bits of floating point flip it too.
    Raises LayoutError if the shifted layout leaves the table or makes two cups interpenetrate."""
    if not (np.isfinite(radius) and radius >= 0.0):
        raise LayoutError(f"a perturbation radius is a finite distance >= 0 m, got {radius!r}")
    rng = np.random.default_rng(seed)
    n = len(xy)
    angle, r = rng.uniform(0.0, 2.0 * np.pi, n), radius * np.sqrt(rng.uniform(0.0, 1.0, n))
    out = np.asarray(xy, dtype=float) + np.c_[r * np.cos(angle), r * np.sin(angle)]
    check_layout(cfg, out)
    return out


def make_layout(cfg: WorldConfig) -> np.ndarray:
    """The layout named by ``cfg.layout`` ("standard" or "random" from ``cfg.seed``)."""
    return standard_layout(cfg) if cfg.layout == "standard" else random_layout(cfg)
