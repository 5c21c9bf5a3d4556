"""Joint position and velocity limits as box bounds on the step ``Delta_q`` [rad].

Both limits become one box ``lb <= Delta_q <= ub``: velocity limits bound the step by
``v_max * dt``; position limits bound it by ``gain * (q_min - q)`` and ``gain * (q_max - q)``
(pink's configuration limit, gain in (0, 1]). A joint that starts outside its range gets a box
that pushes it back inside at no more than its velocity limit. Always
``-v_max dt <= lb <= ub <= v_max dt``, and ``lb <= 0 <= ub`` for a joint inside its range.
"""

from __future__ import annotations

import numpy as np
from numpy._core.umath import clip as _clip  # the ufunc behind np.clip, without its ~1 us wrapper


def step_box(
    q: np.ndarray,
    q_min: np.ndarray,
    q_max: np.ndarray,
    v_max: np.ndarray,
    dt: float,
    gain: float,
    lb: np.ndarray,
    ub: np.ndarray,
) -> None:
    """Write into ``lb``, ``ub`` (n,) [rad] the box of steps that respects both limits.

    q, q_min, q_max: (n,) [rad] (infinite bounds allowed); v_max: (n,) [rad] / [s]; dt [s].
    """
    s = v_max * dt
    step_max = np.array([[-s, -s], [s, s]])
    box = np.empty((2, len(q)))
    step_box_into(q, np.array([q_min, q_max]), step_max, gain, box)
    lb[:], ub[:] = box


def step_box_into(q: np.ndarray, q_lim: np.ndarray, step_max: np.ndarray, gain: float, box: np.ndarray) -> None:
    """The same box, written into ``box`` (2, n) [rad] (rows lb, ub) without allocating.

    q_lim: (2, n) [rad] rows q_min, q_max; step_max: (2, 2, n) [rad], ``step_max[0]`` both rows
    -v_max * dt, ``step_max[1]`` both rows v_max * dt.
    """
    np.subtract(q_lim, q, out=box)
    np.multiply(box, gain, out=box)
    _clip(box, step_max[0], step_max[1], out=box)


def step_box_lists(q: list, q_min: list, q_max: list, s: list, gain: float) -> tuple[list, list]:
    """The same box on Python floats: (lb, ub) lists [rad] from lists of n numbers.

    q, q_min, q_max [rad] (infinite bounds allowed), s = v_max * dt [rad]. For the few joints of
    an arm this is cheaper than numpy (whose per-call cost exceeds the arithmetic here); the
    numbers are those of :func:`step_box_into` (np.clip's max-then-min on each entry).
    """
    lb, ub = [], []
    for x, a, b, m in zip(q, q_min, q_max, s):
        lo, hi = (a - x) * gain, (b - x) * gain  # pink's configuration limit
        lb.append(-m if lo < -m else (m if lo > m else lo))  # into [-v_max dt, v_max dt]
        ub.append(-m if hi < -m else (m if hi > m else hi))
    return lb, ub


def outside(q: np.ndarray, q_min: np.ndarray, q_max: np.ndarray, tol: float) -> np.ndarray:
    """Indices of the joints of ``q`` more than ``tol`` [rad] outside ``[q_min, q_max]``."""
    return np.flatnonzero((q < q_min - tol) | (q > q_max + tol))
