"""Parts of the episode without physics: the cups handed to the child, matching by features,
the perceived nesting forest, the Figure 5 timeline."""

import numpy as np
import pytest

from seriate.config import load_config
from seriate.imitation.config import ImitationConfig
from seriate.imitation.figures import timeline_figure
from seriate.imitation.layout import child_area_config, child_layout
from seriate.imitation.perception import match
from seriate.world.layout import check_layout, cups_area, random_layout


@pytest.mark.parametrize("n", [3, 5])
def test_child_layout_keeps_the_array_in_reach(n):
    cfg = load_config(None, {"world.n_cups": n})
    icfg = ImitationConfig()
    for seed in range(5):
        demo = random_layout(cfg.world, seed)
        xy = child_layout(cfg.world, icfg, demo, seed=seed)
        area = child_area_config(cfg.world, icfg)
        check_layout(area, xy)
        x0, x1, y0, y1 = cups_area(area)
        assert np.all((xy[:, 0] > x0) & (xy[:, 0] < x1) & (xy[:, 1] > y0) & (xy[:, 1] < y1))
        # turned by 180 degrees: the caretaker's right-most cup (least Y) is the child's right-most (most Y)
        assert np.argmin(demo[:, 1]) == np.argmax(xy[:, 1]) or n > 3
        again = child_layout(cfg.world, icfg, demo, rescramble=True, seed=seed)
        check_layout(area, again)
        assert not np.allclose(again, xy)


def test_match_by_features_not_position():
    learned = {"cup0": np.array([0.9, 0.1, 0.1, 0.2]), "cup1": np.array([0.1, 0.9, 0.1, 0.3]),
               "cup2": np.array([0.1, 0.1, 0.9, 0.4])}
    seen = {"a": np.array([0.12, 0.11, 0.88, 0.41]), "b": np.array([0.88, 0.12, 0.1, 0.2]),
            "c": np.array([0.1, 0.91, 0.12, 0.29])}
    assert match(learned, seen) == {"cup0": "b", "cup1": "c", "cup2": "a"}
    assert match({}, seen) == {}


def test_timeline_figure(tmp_path):
    from seriate.model.retrieval import Goal

    log = [{"t": 0.1 * k, "V": np.full((2, 4), min(1.0, 0.05 * k)), "command": "shape the hand" if k == 3 else ""}
           for k in range(30)]
    goals = [Goal(0, ((), (), (), (1,)), (1, 1, 1, 1), ("cup0",), ("cup1",), 0.1, 1.0),
             Goal(1, ((), (), (), (2,)), (1, 1, 1, 1), ("cup1", "cup0"), ("cup2",), 0.2, 2.0)]
    path = timeline_figure(log, goals, tmp_path / "fig5.png")
    assert path.stat().st_size > 5000
    from seriate.errors import SeriateError

    with pytest.raises(SeriateError, match="nothing to draw"):
        timeline_figure([], goals, tmp_path / "x.png")
