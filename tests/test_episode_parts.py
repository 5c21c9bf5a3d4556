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
        # turned by 180 degrees: the caretaker's right-most cup (least Y) is the child's right-most
        # (most Y), and so on along the whole row (not a fresh random layout)
        assert np.argmin(demo[:, 1]) == np.argmax(xy[:, 1])
        assert list(np.argsort(-demo[:, 1])) == list(np.argsort(xy[:, 1])), (demo, xy)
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


def test_a_cup_seen_as_a_sliver_stays_in_its_container():
    """Perceived nesting: cup0 put into cup1 by the child and then seen only as a sliver above
    cup1's rim (the centre of what shows lies off the cup's) stays inside; seen whole beside
    it, it is out."""
    from seriate.model.config import ModelConfig
    from seriate.model.scripted import MAX_SIZE, WORKSPACE_MAX, WORKSPACE_MIN, scene_frame
    from seriate.model.weights import SaliencyWeights
    from seriate.imitation.perception import Perception, SignatureMemory

    def frame(t, p0, size0=(0.05, 0.05, 0.04), visible0=True):
        return scene_frame(t, [
            {"id": "cup0", "kind": "cup", "position": p0, "size": size0, "visible": visible0},
            {"id": "cup1", "kind": "cup", "position": (0.2, 0.1, 0.745), "size": (0.06, 0.06, 0.046)},
        ])

    apart = (0.2, -0.1, 0.74)
    memory = SignatureMemory(("cup0", "cup1"), ("cup", "cup"))
    for k in range(10):
        memory.add(frame(k / 30, apart))
    per = Perception(memory, ModelConfig(), SaliencyWeights(1.0, 1.0, 1.0), MAX_SIZE, WORKSPACE_MIN, WORKSPACE_MAX)
    hands = {"left": np.array([0.3, -0.2, 0.9]), "right": np.array([0.3, 0.2, 0.9])}
    free = {"left": None, "right": None}

    def seen(t, *a, **kw):
        per.update(frame(t, *a, **kw))
        return per.percept(t, hands, free, {"left": False, "right": False}).parent["cup0"]

    for k in range(5):
        assert seen(k / 30, apart) is None  # two cups apart
    per.placed("cup0", "cup1")
    assert seen(0.2, (0.2, 0.1, 0.75)) == "cup1"  # in it, seen whole
    # a sliver: a thin arc 28 mm off cup1's centre (no overlap of the centres any more)
    assert seen(0.25, (0.2, 0.128, 0.765), (0.012, 0.05, 0.01)) == "cup1"
    assert seen(0.3, (0.2, 0.128, 0.765), (0.012, 0.05, 0.01)) == "cup1"
    # seen whole beside cup1: it has come out
    assert seen(0.35, (0.2, -0.02, 0.74)) is None
