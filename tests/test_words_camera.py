"""The novel objects through the child's eye camera (PyBullet TinyRenderer, seriate.vision)."""

from __future__ import annotations

import numpy as np

from seriate.words.stimuli import CameraDisplays, ground_truth_display, novel_objects


def test_the_camera_sees_the_displayed_novel_objects_as_the_ground_truth_describes_them():
    objects = novel_objects(8, np.random.default_rng(4))
    cam = CameraDisplays(objects)
    try:
        for shown in ([0, 3, 5, 7], [1, 2]):
            f, g = cam.display(shown, 0.0), ground_truth_display(objects, shown, 0.0)
            assert f.source == "camera" and g.source == "ground_truth"
            assert list(np.flatnonzero(f.visible)) == sorted(shown)  # only the displayed ones
            for i in shown:
                np.testing.assert_allclose(f.units[i, 0], g.units[i, 0], atol=0.08)  # colour (lit ~0.9x)
                # size: width and height (the camera sees only the front of the depth extent)
                np.testing.assert_allclose(f.units[i, 3, [0, 2]], g.units[i, 3, [0, 2]], atol=0.06)
                np.testing.assert_allclose(f.positions[i], g.positions[i], atol=0.02)  # [m]
                assert not f.skin[i]
    finally:
        cam.close()
