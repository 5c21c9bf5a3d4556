"""What the child perceives depends on the physics state only, not on who else read the world.

PyBullet keeps the links' world transforms a sub-step behind the joints until someone asks for
forward kinematics; rendering, AABBs and ray tests read them. A demonstration's log (which asks,
for the hands' poses) once changed the frames the child saw (a caretaker hand ~2 mm off at the
first frame, seed 3: 31 against 30 cell assemblies learned)."""

import numpy as np
import pytest

from seriate.config import load_config
from seriate.episode import Timings, demonstrate
from seriate.vision.stream import load_stream


@pytest.mark.parametrize("source", ["ground_truth", "camera"])
def test_the_demonstration_log_does_not_change_the_frames(tmp_path, source):
    streams = []
    for keep in (False, True):
        cfg = load_config(None, {"world.n_cups": 2, "world.seed": 3, "camera.source": source,
                                 "speech.enabled": False})
        path = tmp_path / f"{keep}.npz"
        demonstrate(cfg, 3, Timings(), record_stream=str(path), watch=True, keep_log=keep)
        streams.append(load_stream(path))
    a, b = streams
    assert len(a) == len(b) > 100
    for x, y in zip(a, b):
        assert np.array_equal(x.units, y.units) and np.array_equal(x.visible, y.visible), x.t
        assert np.array_equal(x.positions, y.positions, equal_nan=True), x.t
