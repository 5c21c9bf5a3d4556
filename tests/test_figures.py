"""Figures one can read: Figure 4 laid out by demonstrated step, Figure 3 saying what it shows,
Figure 5 without overlapping command labels, the camera animation with time and outline."""

import numpy as np
import pytest

from seriate.imitation.figures import annotate_image, camera_animation, label_levels, outline
from seriate.model.figures import (TARGET_KINDS, attention_figure, ca_label, member_label, object_name,
                                   step_columns, structure_figure)
from seriate.model.structure import LearnedStructure

pytest.importorskip("matplotlib")


@pytest.fixture(scope="module")
def scripted():
    from seriate.model import ModelConfig, observe
    from seriate.model.scripted import ScriptedDemonstration

    return observe(ScriptedDemonstration(4, seed=0), ModelConfig())


def _structure(kinds, visible):
    m = len(kinds)
    ids = ("cup0", "cup1", "caretaker.right_hand")
    members = np.zeros((m, 3), bool)
    members[:, 0] = True
    return LearnedStructure(ids, list(kinds), np.array(visible), members, np.arange(m, dtype=float),
                            np.zeros((m, 3)), np.zeros((m, m)), np.zeros(m))


def test_member_labels_are_short():
    assert member_label(["cup0", "cup1", "cup2", "cup3", "caretaker.right_hand"]) == "R c0-3"
    assert member_label(["cup0", "cup2", "cup3"]) == "c0,2-3"
    assert member_label(["child.left_hand", "cup5"]) == "child L c5"
    assert member_label([]) == ""


def test_steps_end_with_their_target_state():
    kinds = ["visible", "visible", "shape", "grasp", "carry", "contact", "reach", "nest", "release", "reach",
             "shape", "grasp", "carry", "nest", "release"]
    s = _structure(kinds, [True, True] + [False] * (len(kinds) - 2))
    cols = step_columns(s)
    assert cols == [[0, 1], [2, 3, 4, 5, 6, 7], [8, 9, 10, 11, 12, 13], [14]]
    assert sorted(i for c in cols for i in c) == list(range(len(kinds)))


def test_steps_of_a_learned_demonstration(scripted):
    cols = step_columns(scripted)
    assert sorted(i for c in cols for i in c) == list(range(len(scripted)))  # every CA once
    assert all(scripted.visible[i] for i in cols[0])
    steps = [c for c in cols[1:] if scripted.kinds[c[-1]] in TARGET_KINDS]
    assert len(steps) >= 3  # a 4-cup seriation: three combining steps, each ending in its target state
    for c in cols[1:]:
        assert list(c) == sorted(c)  # in order of construction within a step
    for i in range(len(scripted)):
        assert all(len(line) <= 14 for line in ca_label(scripted, i).splitlines())


def test_structure_figure_stays_legible_as_it_grows(tmp_path, scripted):
    from PIL import Image

    path = structure_figure(scripted, tmp_path / "fig4.png")
    w, h = Image.open(path).size
    cols = step_columns(scripted)
    # each step column about 145 px wide and each CA 42 px high: not one 3450 px strip
    assert w <= 145 * len(cols) + 60 and h <= 150 + 42 * max(len(c) for c in cols) + 20


def test_attention_figure_says_what_it_shows(tmp_path, scripted):
    path = attention_figure(scripted, tmp_path / "fig3.png")
    assert path.stat().st_size > 10000
    assert object_name(scripted, scripted.object_ids.index("caretaker.right_hand")) == "caretaker's right hand"


def test_command_labels_do_not_overlap():
    times = [0.0, 0.2, 0.5, 3.0, 3.1, 9.0]
    lengths = [14, 10, 17, 14, 10, 17]
    rows = label_levels(times, lengths, span=10.0, width_chars=100)
    per_char = 10.0 / 100
    for a in range(len(times)):
        for b in range(a):
            if rows[a] == rows[b]:
                assert times[a] >= times[b] + lengths[b] * per_char
    assert rows[0] == 0 and rows[3] == 0 and rows[-1] == 0  # a label with room stays in the first row


def test_outline_and_annotated_frames(tmp_path):
    mask = np.zeros((6, 8), bool)
    mask[1:5, 2:7] = True
    edge = outline(mask)
    assert edge[1, 2] and edge[4, 6] and not edge[2, 4] and not edge[0, 0]
    assert edge.sum() == 2 * 5 + 2 * 2
    image = np.full((6, 8, 4), 40, np.uint8)
    big = annotate_image(image, None, mask, scale=3)
    assert big.shape == (18, 24, 3)
    assert tuple(big[3, 6]) == (255, 255, 255) and tuple(big[2, 6]) == (0, 0, 0) and tuple(big[8, 12]) == (40, 40, 40)
    stamped = annotate_image(np.zeros((96, 128, 3), np.uint8), 12.34)
    assert stamped[:12, :60].any() and not stamped[60:, :].any()  # the time written in the corner only
    frame = np.full((40, 60, 3), 90, np.uint8)
    big_mask = np.zeros((40, 60), bool)
    big_mask[20:30, 30:50] = True
    gif = camera_animation([frame, frame], tmp_path / "a.gif", times=[0.0, 0.1], masks=[big_mask, None])
    from PIL import Image

    im = Image.open(gif)
    assert im.n_frames == 2 and im.size == (180, 120)
