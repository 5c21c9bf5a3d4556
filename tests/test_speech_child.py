"""The child speaks (issue 16): its combining acts in the words it has learned, in the sentence
structure of the act's method; a word it has not learned it cannot say."""

from __future__ import annotations

import numpy as np

from seriate.analysis.acts import PAIRING, POT, SUBASSEMBLY, CombiningAct
from seriate.speech.describer import cup_names, describe_acts, transcript
from seriate.words.config import WordsConfig
from seriate.words.learner import WordLearner

CUPS = ["cup0", "cup1", "cup2", "cup3"]
COLOURS = ["red", "yellow", "green", "blue"]
STRUCTURE_WORDS = ["put", "in", "and", "with", "it", "the", "cup"]
V_E = np.zeros((4, 3, 3))  # no feature lift in these learners: the OR associations decide


def learner(words=STRUCTURE_WORDS + COLOURS, bound=COLOURS, strength=0.5):
    L = WordLearner(WordsConfig(), tuple(CUPS), 1, tuple(words))
    L._m[0] = 1.0  # [s] each word heard while the child attended something
    for w in bound:
        L.A[0, L.words.index(w), COLOURS.index(w)] = strength
    for w in ("the", "cup"):  # heard with every cup alike: they set none apart
        if w in L.words:
            L.A[0, L.words.index(w)] = 0.3
    return L


ACTS = [  # a pairing, a pot onto it, then that structure moved as a unit (a subassembly)
    CombiningAct(PAIRING, ("cup0",), "cup1", "inside", ("cup1",)),
    CombiningAct(POT, ("cup2",), "cup3", "inside", ("cup3", "cup1")),
    CombiningAct(SUBASSEMBLY, ("cup1", "cup0"), "cup3", "inside", ("cup3",)),
]


def _unheard(L, word):
    L._m[0, L.words.index(word)] = 0.0
    return L


def said(L, acts=ACTS, margin=0.02):
    return describe_acts(acts, [1.0, 2.0, 3.0], L, CUPS, V_E, margin)


def test_names_come_from_the_learned_bindings_only():
    assert cup_names(learner(), CUPS, V_E, 0.02) == dict(zip(CUPS, COLOURS))
    assert cup_names(learner(bound=["red"]), CUPS, V_E, 0.02) == {"cup0": "red"}
    assert cup_names(learner(strength=0.01), CUPS, V_E, 0.02) == {}  # below speech.known
    assert cup_names(None, CUPS, V_E, 0.02) == {}
    L = learner(bound=[])
    L.A[0, L.words.index("put"), 1] = 0.5  # "put" bound to a cup: a structure word, never a name
    assert cup_names(L, CUPS, V_E, 0.02) == {"cup1": "put"}
    assert said(L) == []
    assert said(_unheard(learner(), "and"))[1].text() == "put yellow green in blue"


def test_each_act_in_the_structure_its_method_calls_for():
    s = said(learner())
    assert [c.text() for c in s] == ["put red in yellow", "put yellow and green in blue",
                                     "put yellow with red in it in blue"]
    assert [c.structure for c in s] == ["svo", "conjunction", "relative"]
    assert all(c.follows for c in s)
    assert s[0].to_dict()["calls_for"] == "svo" and s[2].act == "cup1+cup0 into cup3"


def test_a_word_it_has_not_learned_it_cannot_say():
    only_colours = said(learner(words=COLOURS))  # it never heard "put", "in", ...: telegraphic
    assert [c.text() for c in only_colours] == ["red yellow", "yellow green blue", "yellow red blue"]
    assert [c.structure for c in only_colours] == ["two-word", "fragment", "fragment"]
    assert only_colours[0].follows and not only_colours[1].follows
    partial = said(learner(bound=["red", "blue"]))
    assert [c.text() for c in partial] == ["put red", "put in blue", "put with red in it in blue"]
    assert {c.structure for c in partial} == {"fragment"}
    assert said(learner(bound=[])) == [] and said(None) == []  # no word names a cup: it says nothing
    text = transcript([], [], 4.0)
    assert "in silence" in text and "said nothing" in text
    assert "child: put red in yellow" in transcript([], said(learner()), 4.0)


def test_a_bad_child_file_is_one_line_and_exit_2(tmp_path):
    import subprocess
    import sys

    bad = tmp_path / "child.json"
    bad.write_text("{not json")
    for child, why in ((bad, "is not a readable JSON child"), (tmp_path / "no" / "c.json", "does not exist")):
        r = subprocess.run([sys.executable, "-m", "seriate", "demo", "--cups", "2", "--child", str(child),
                            "--out", str(tmp_path / "run")], capture_output=True, text=True, timeout=120)
        assert r.returncode == 2 and why in r.stderr and len(r.stderr.strip().splitlines()) == 1, r.stderr
        assert not (tmp_path / "run").exists()  # nothing ran
