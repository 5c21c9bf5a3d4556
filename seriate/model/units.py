"""Transfer functions of the model's units, shared by every layer.

``F`` is the logistic sigmoid of eq. 3, used by every unit that reads the world (contrast,
saliency, feature, object-recognition units). Units with a memory term ``tau * V(t - 1)``
(inhibitory units, eq. 7, and cell assemblies, eq. 14) use the bipolar sigmoid ``F_mem``
(``2 F(2x) - 1 = tanh x``): it is zero at rest, so an unstimulated unit decays towards 0 at the
rate tau. With the logistic F the memory could never fall below F(0) = 1/2 and, as its slope is
at most 1/4, it would forget within two or three ticks whatever tau is, so inhibition of return
could not outlast the focus and CA activities could not encode the lag between events (5.4).
"""

from __future__ import annotations

import numpy as np

# Layout of FeatureFrame.units: the vision interface's (seriate.vision.frame imports numpy alone;
# the vision package imports its PyBullet-dependent modules lazily).
from ..vision.frame import COLOUR, FEATURES, LOCATION, MOTION, ROTATION, SHAPE, SIZE


def F(x: np.ndarray | float) -> np.ndarray:
    """Logistic sigmoid 1 / (1 + e^-x) (eq. 3), computed without overflow."""
    x = np.asarray(x, dtype=float)
    return 0.5 * (1.0 + np.tanh(0.5 * x))


def F_mem(x: np.ndarray | float) -> np.ndarray:
    """Bipolar sigmoid 2 F(2x) - 1 = tanh x of the memory units (eqs. 7 and 14)."""
    return np.tanh(np.asarray(x, dtype=float))


def H_threshold(x: np.ndarray, y: float) -> np.ndarray:
    """The Heaviside of eq. 15: x where x > y, else 0."""
    x = np.asarray(x, dtype=float)
    return np.where(x > y, x, 0.0)


class Clock:
    """The model's own update step, independent of the camera's frame rate.

    The paper's units are discrete in time (``tau V(t - 1)``: eqs. 7, 14, 16), so a decay per
    tick means a different child at 15, 30 or 60 frames/s. Each layer therefore updates on its
    own clock of ``tick`` seconds: a frame ``dt`` after the last one advances the layer by the
    whole ticks of simulated time it covers (two at 15 Hz for a 1/30 s tick, one every other frame
    at 60 Hz), the remainder carried to the next frame. The first frame is one tick.
    """

    def __init__(self, tick: float):
        self.tick = float(tick)
        self.t: float | None = None
        self.debt = 0.0

    def steps(self, t: float) -> int:
        if self.t is None or not np.isfinite(self.t):
            self.t = float(t)
            return 1
        self.debt += max(0.0, float(t) - self.t) / self.tick
        self.t = float(t)
        n = int(np.floor(self.debt + 1e-6))
        self.debt = max(0.0, self.debt - n)
        return n
