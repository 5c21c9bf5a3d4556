"""seriate instruct (issue 16): the child hears a sentence in a new layout and attends the cup it
names, through the linguistic cue V^T_word of eqs. 4-5; bad input is one line, exit 2."""

from __future__ import annotations

import json
import os

import numpy as np
import pytest

from seriate.cli import main
from seriate.commands.instruct import instruct, instruction_config
from seriate.speech.grammar import size_word
from seriate.speech.instruction import check_sentence, named_cup, sentence_words, table_of
from seriate.words.config import WordsConfig
from seriate.words.learner import WordLearner

CUPS = [f"cup{k}" for k in range(5)]
COLOURS = ["red", "yellow", "green", "blue", "purple"]
HANDS = ["caretaker.left_hand", "caretaker.right_hand", "child.left_hand", "child.right_hand"]


def _cup_units():
    """(5, 45) the feature-value units of the five cups as the child sees them (ground truth)."""
    from seriate.speech.instruction import static_frames
    from seriate.words.learner import value_units
    from seriate.words.perception import word_units_of

    frames, _ = static_frames(instruction_config(seed=7), 7, 0.5)
    f = frames[-1]
    return value_units(word_units_of(f.units)[[f.object_ids.index(c) for c in CUPS]])


CUP_UNITS = None


def taught_child(strength=0.3):
    """A child whose colour words are bound to their cups (OR associations, as a grown child's
    are), "small" / "big" weakly to the small / big cups, and the frame words spread over every
    object, hands included (they set nothing apart); each word heard 1 s while the child attended
    the cups it is bound to (all five for the frame words), so that its selectivity is learned
    statistics too (the colour words' high, the frame words' 0)."""
    global CUP_UNITS
    if CUP_UNITS is None:
        CUP_UNITS = _cup_units()
    words = ["look", "at", "the", "cup", "small", "big"] + COLOURS
    L = WordLearner(WordsConfig(), tuple(CUPS + HANDS), 1, tuple(words))
    L._m[0] = 1.0
    L._m0[0] = 5.0
    L._B0[0] = CUP_UNITS.sum(axis=0)
    for k, c in enumerate(COLOURS):
        L.A[0, L.words.index(c), k] = strength
        L._B[0, L.words.index(c)] = CUP_UNITS[k]
    L.A[0, L.words.index("small"), :2] = strength / 3
    L._B[0, L.words.index("small")] = CUP_UNITS[:2].mean(axis=0)
    L.A[0, L.words.index("big"), 3:5] = strength / 3
    L._B[0, L.words.index("big")] = CUP_UNITS[3:5].mean(axis=0)
    for w in ("look", "at", "the", "cup"):
        L.A[0, L.words.index(w)] = 0.1
        L._B[0, L.words.index(w)] = CUP_UNITS.mean(axis=0)
    return L


@pytest.fixture
def child_file(tmp_path):
    path = tmp_path / "child.json"
    taught_child().save(path)
    return path


def test_sentence_checks_and_the_named_cup():
    table = table_of(5)
    assert sentence_words("Look at the SMALL red cup!") == ("look", "at", "the", "small", "red", "cup")
    assert named_cup(sentence_words("look at the small red cup"), table) == "cup0"
    assert named_cup(sentence_words("look at the big blue cup"), table) == "cup3"
    assert named_cup(sentence_words("look at the cup"), table) is None
    assert check_sentence(("look", "at", "the", "wug"), ["look", "the"], table) == ["look", "the"]
    assert [size_word(c, table) for c in table] == ["small", "small", None, "big", "big"]


def test_instruct_attends_the_named_cup_and_writes_figure_3(child_file, tmp_path, capsys):
    out = tmp_path / "run"
    assert main(["instruct", "--child", str(child_file), "look at the small red cup", "--seed", "7",
                 "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert "the child attended cup0 (red)" in text and "names cup0: attended" in text
    res = json.loads((out / "instruct.json").read_text())
    assert res["choice"] == res["target"] == "cup0" and res["correct"] is True
    assert res["first"] >= res["heard"][0]  # after the words began
    assert (out / "fig3_attention.png").stat().st_size > 10_000


def test_words_not_silence_move_the_focus():
    """The same child, the same table: each sentence takes the focus to its cup; the same frames
    without words leave the cups to the hands (skin, constraint 1)."""
    cfg = instruction_config(seed=11)
    L = taught_child()
    for sentence, cup in [("look at the big blue cup", "cup3"), ("look at the small yellow cup", "cup1"),
                          ("look at the big purple cup", "cup4")]:
        att, _table, target = instruct(cfg, _copy(L), sentence, 11)
        assert target == cup and att.choice == cup, sentence
        k = att.object_ids.index(cup)
        heard = (att.trace["t"] >= att.heard[0][0]) & (att.trace["t"] <= att.heard[0][1])
        assert att.trace["V_T_word"][heard, k].max() == pytest.approx(1.0)
    before = att.trace["t"] < att.heard[0][0]  # before the sentence: no word cue, hands win
    hands = [att.object_ids.index(h) for h in HANDS if h in att.object_ids]
    assert not att.trace["V_T_word"][before].any()
    assert att.trace["V_SA_O"][before][:, hands].sum() > 0.8 * before.sum()


def exit_code(argv) -> int:
    try:
        return main(argv)
    except SystemExit as exc:
        return exc.code


def _copy(L):
    import copy

    return copy.deepcopy(L)


@pytest.mark.parametrize("sentence,message", [
    ("", "the sentence is empty"),
    ("  !? ", "the sentence is empty"),
    ("fetch me a wug", "knows none of the words"),
    ("look at the cyan cup", "no cyan cup on the table"),
    ("look at the big red cup", "no big red cup on the table (the red cup is small)"),
])
def test_bad_input_is_one_line_exit_2_and_nothing_runs(child_file, tmp_path, capsys, sentence, message):
    out = tmp_path / "run"
    assert exit_code(["instruct", "--child", str(child_file), sentence, "--out", str(out)]) == 2
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1 and message in lines[0]
    assert not out.exists()


def test_missing_child_file_is_one_line_exit_2(tmp_path, capsys):
    assert exit_code(["instruct", "--child", str(tmp_path / "none.json"), "look at the red cup"]) == 2
    assert "no such child file" in capsys.readouterr().err


# -- issue 16's acceptance (10 narrated 5-cup demonstrations, 50 new layouts, ~6 min): SERIATE_ACCEPTANCE=1
TRAIN_SEEDS = range(100, 110)  # the demonstrations (strategies in turn: seriation, pairing, pot, subassembly)
TEST_SEEDS = range(1000, 1050)  # layouts never tuned on


@pytest.mark.skipif(not os.environ.get("SERIATE_ACCEPTANCE"),
                    reason="10 narrated demonstrations and 200 instructions (~6 min): set SERIATE_ACCEPTANCE=1")
def test_acceptance_look_at_the_named_cup_after_ten_narrated_demonstrations(tmp_path):
    import copy

    from seriate.config import load_config
    from seriate.episode import Timings, demonstrate
    from seriate.speech.instruction import attend, static_frames
    from seriate.commands.instruct import SECONDS

    words = None
    strategies = ("seriation", "pairing", "pot", "subassembly")
    for k, seed in enumerate(TRAIN_SEEDS):
        cfg = load_config(None, {"world.n_cups": 5, "demo.strategy": strategies[k % 4], "world.seed": seed,
                                 "camera.source": "ground_truth"})
        words = demonstrate(cfg, seed, Timings(), watch=True, listen=True, words=words).lexicon
    words.save(tmp_path / "child.json")  # as seriate demo --child saves it and seriate instruct loads it
    words = WordLearner.load(tmp_path / "child.json", WordsConfig())  # (word units at rest)
    hits = []
    for seed in TEST_SEEDS:
        cfg = instruction_config(seed=seed)
        frames, table = static_frames(cfg, seed, SECONDS)
        for c in table:
            if size_word(c, table):
                sentence = ("look", "at", "the", size_word(c, table), c.colour, "cup")
                att = attend(frames, copy.deepcopy(words), sentence, cfg.model, WordsConfig(), cfg.speech.known)
                hits.append(att.choice == c.name)
    assert np.mean(hits) >= 0.9, f"{np.mean(hits):.2f} of {len(hits)}"
