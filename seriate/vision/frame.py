"""``FeatureFrame``: what the child perceives in one frame, the interface between vision and model.

The external units of the paper (section 5.1.1, eq. 1) for every object the child knows of: six
features of three components each, every component normalised to [0, 1]; an object that is not
visible at this frame has all its units at zero (eq. 1). The contexts of eq. 2 go with them.

Producers: the eye cameras (``seriate.vision.camera``), or the ground-truth source
(``seriate.vision.ground_truth``, clearly labelled, for tests and sweeps), or a recorded stream.
Consumers: the model (``seriate.model``), which never touches the simulator.

The object set is fixed for a stream: ``object_ids`` lists every known object in a fixed order
(cups first, then hands), whether visible now or not.

Components (docs/vision.md has the definitions and the normalisation constants of
``CameraConfig``): colour = mean (R, G, B); location = centre (X, Y, Z) over the workspace box;
motion = (|vx|, |vy|, |vz|) / max_speed (0 speed -> 0); size = world-axis extents / max_size;
shape = (aspect ez / (ez + max(ex, ey)), silhouette compactness, 0.5 + 0.5 taper_gain taper);
rotation = (0.5 + 0.5 e cos 2 theta, 0.5 + 0.5 e sin 2 theta, e), theta the silhouette's
principal axis in the image and e its elongation.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

# Feature order of the last-but-one axis of ``units`` (eq. 1: six features x three components).
FEATURES = ("colour", "location", "motion", "size", "shape", "rotation")
COLOUR, LOCATION, MOTION, SIZE, SHAPE, ROTATION = range(6)
KINDS = ("cup", "hand")


@dataclass(frozen=True)
class FeatureFrame:
    """One frame of external units. Shapes use n = number of known objects.

    t: simulated time [s].
    object_ids: stable names, e.g. ``"cup0"`` (smallest) .. ``"cup4"``, ``"caretaker.right_hand"``.
    kinds: ``"cup"`` or ``"hand"`` per object.
    visible: (n,) bool; False when hidden inside a cup, occluded or out of view.
    units: (n, 6, 3) float in [0, 1], features in ``FEATURES`` order; rows of invisible objects
        are zero (eq. 1).
    colour_context: (n, 3) in [0, 1]: mean colour of N = 6 contact points on the object's outline
        (eq. 2); zero when not visible.
    motion_context: (n, 3) in [0, 1]: mean motion units of all objects in view (eq. 2).
    skin: (n,) bool: the object's colour is recognised as skin (hands).
    positions: (n, 3) [m] world-frame centres decoded from the location units; NaN if invisible.
    gaze_origin, gaze_direction: (3,) the caretaker's gaze ray as the child sees it (world frame,
        unit direction), from the caretaker's head and eye poses; NaN when the head is not seen.
    source: ``"camera"``, ``"ground_truth"`` or ``"replay:<source>"``.
    """

    t: float
    object_ids: tuple[str, ...]
    kinds: tuple[str, ...]
    visible: np.ndarray
    units: np.ndarray
    colour_context: np.ndarray
    motion_context: np.ndarray
    skin: np.ndarray
    positions: np.ndarray
    gaze_origin: np.ndarray = field(default_factory=lambda: np.full(3, np.nan))
    gaze_direction: np.ndarray = field(default_factory=lambda: np.full(3, np.nan))
    source: str = "camera"

    @property
    def n(self) -> int:
        return len(self.object_ids)

    def index(self, object_id: str) -> int:
        return self.object_ids.index(object_id)
