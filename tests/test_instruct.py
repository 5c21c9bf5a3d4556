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


def refused_before_acting(monkeypatch, capsys, tmp_path, argv, message, looks=None) -> None:
    """`seriate instruct --child ARGV... --cups 3 --out DIR` is refused: exit 2, one line holding
    ``message``, the arm never acts (episode.imitate fails the test) and nothing is written;
    ``looks``: whether the child looked first (its eyes were needed), when not None."""
    import seriate.episode
    import seriate.speech.instruction as instruction

    def no_imitation(*a, **k):
        raise AssertionError("the child acted")
    monkeypatch.setattr(seriate.episode, "imitate", no_imitation)
    looked = []
    real = instruction.reach_frames
    monkeypatch.setattr(instruction, "reach_frames", lambda *a, **k: looked.append(1) or real(*a, **k))
    out = tmp_path / "run"
    assert exit_code(["instruct", "--child", *argv, "--cups", "3", "--out", str(out)]) == 2
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1 and message in lines[0], lines
    assert not out.exists()
    if looks is not None:
        assert bool(looked) == looks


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


def test_the_configurations_words_section_reaches_the_loaded_child(child_file, tmp_path, capsys, monkeypatch):
    """`seriate instruct --config FILE`: the child is loaded with the file's [words] parameters
    (it was loaded with the defaults whatever the file said)."""
    from seriate.errors import SeriateError
    from seriate.words import learner as learner_module

    seen = []

    def load(path, cfg):
        seen.append(cfg)
        raise SeriateError("stopped after loading")

    monkeypatch.setattr(learner_module.WordLearner, "load", staticmethod(load))
    toml = tmp_path / "c.toml"
    toml.write_text("[words]\neta = 0.07\n")
    assert exit_code(["instruct", "--child", str(child_file), "look at the red cup", "--config", str(toml)]) == 2
    assert "stopped after loading" in capsys.readouterr().err
    assert len(seen) == 1 and seen[0].eta == 0.07


# -- issue 16's acceptance (10 narrated 5-cup demonstrations, 50 new layouts, ~6 min): SERIATE_ACCEPTANCE=1
TRAIN_SEEDS = range(100, 110)  # the demonstrations (strategies in turn: seriation, pairing, pot, subassembly)
# the look test's layouts, never tuned on (tuning: demonstrations 900-909, layouts 900-909). Used so
# far: 1000-1049 (sessions 4-5: 0.49, 0.75, 0.75, 0.89); SERIATE_LOOK_LAYOUTS="A-B" sets them and
# SERIATE_LOOK_TRAIN the child's demonstrations (a fresh child: 1400-1409 with layouts 1450-1499)
LOOK_LAYOUTS = range(1300, 1350)


@pytest.mark.skipif(not os.environ.get("SERIATE_ACCEPTANCE"),
                    reason="10 narrated demonstrations and 200 instructions (~6 min): set SERIATE_ACCEPTANCE=1")
def test_acceptance_look_at_the_named_cup_after_ten_narrated_demonstrations(tmp_path):
    import copy

    from seriate.analysis.narration import train_child
    from seriate.speech.instruction import attend, static_frames
    from seriate.commands.instruct import SECONDS

    train, layouts = seeds_from_env("SERIATE_LOOK_TRAIN", TRAIN_SEEDS), seeds_from_env("SERIATE_LOOK_LAYOUTS", LOOK_LAYOUTS)
    words = train_child(train, 5, "ground_truth")  # the strategies in turn, the child carried across
    words.save(tmp_path / "child.json")  # as seriate demo --child saves it and seriate instruct loads it
    words = WordLearner.load(tmp_path / "child.json", WordsConfig())  # (word units at rest)
    hits, per = [], {}
    for seed in layouts:
        cfg = instruction_config(seed=seed)
        frames, table = static_frames(cfg, seed, SECONDS)
        for c in table:
            if size_word(c, table):
                sentence = ("look", "at", "the", size_word(c, table), c.colour, "cup")
                att = attend(frames, copy.deepcopy(words), sentence, cfg.model, WordsConfig(), cfg.speech.known)
                hits.append(att.choice == c.name)
                per.setdefault(" ".join(sentence), []).append(hits[-1])
    print(f"train {train[0]}-{train[-1]}, layouts {layouts[0]}-{layouts[-1]}:",
          {k: f"{sum(v)}/{len(v)}" for k, v in per.items()}, f"all {sum(hits)}/{len(hits)}")
    assert np.mean(hits) >= 0.9, f"{np.mean(hits):.2f} of {len(hits)}"


# -- "put the <cup> in the <cup>": the goal formed from the words, given to MCS, acted by the arm
def taught_put_child(strength=0.3, unlearned=()):
    """taught_child with the put sentence's frame words ("put", "in", heard with everything: they
    set no cup apart), without the words ``unlearned`` (never heard)."""
    L = taught_child(strength)
    L.add_words(["put", "in"])
    for w in ("put", "in"):
        L.A[0, L.words.index(w)] = 0.1
        L._m[0, L.words.index(w)] = 1.0
        L._B[0, L.words.index(w)] = CUP_UNITS.mean(axis=0)
    return without_words(L, unlearned)


def without_words(L, unlearned=()):
    """The hand-built child ``L`` as if it had never heard the words ``unlearned``."""
    if not unlearned:
        return L
    keep = [w for w in L.words if w not in unlearned]
    M = WordLearner(L.cfg, tuple(L.object_ids), 1, tuple(keep))
    rows = [L.words.index(w) for w in keep]
    M.A[0], M._m[0], M._B[0] = L.A[0][rows], L.m[0][rows], L.B[0][rows]
    M._m0[0], M._B0[0] = L.m0[0], L.B0[0]
    return M


_V_E = None


def cup_V_E():
    """(5, 3, 3) the colour, size and shape units of the five cups (ground truth, seed 7)."""
    global _V_E
    if _V_E is None:
        from seriate.speech.instruction import static_frames
        from seriate.words.perception import word_units_of

        frames, _ = static_frames(instruction_config(seed=7), 7, 0.5)
        f = frames[-1]
        _V_E = word_units_of(f.units)[[f.object_ids.index(c) for c in CUPS]]
    return _V_E


def test_put_sentence_form_and_checks_before_anything_runs():
    from seriate.speech.goal import check_put, is_put, put_phrases
    from seriate.speech.instruction import InstructionError

    table = table_of(5)
    known = taught_put_child().words
    words = sentence_words("Put the small red cup in the big blue cup.")
    assert is_put(words) and not is_put(sentence_words("look at the red cup"))
    assert put_phrases(words) == (("the", "small", "red", "cup"), ("the", "big", "blue", "cup"))
    assert check_put(words, known, table) == (((put_phrases(words)[0],),), put_phrases(words)[1])
    for sentence, message in [("put the red cup", "say where to put it"),
                              ("put the yellow cup with the red cup in it in the blue cup",
                               "a relative clause"),
                              ("put the red cup in", "name the cup to put it in"),
                              ("put the red cup in the small red cup", "are the same cup"),
                              ("put the cyan cup in the blue cup", "no cyan cup on the table")]:
        with pytest.raises(InstructionError, match=message.replace("(", r"\(").replace(")", r"\)")):
            check_put(sentence_words(sentence), known, table)
    with pytest.raises(InstructionError, match='never heard "put"'):
        check_put(words, [w for w in known if w != "put"], table)


def test_the_goal_comes_from_the_learned_bindings():
    """Each phrase binds the cup its words respond on most: the colour words' (the frame words
    pull nothing); a child whose "red" is bound to the yellow cup's features puts the yellow cup;
    a child that never learned "red" cannot tell which cup "the red cup" is."""
    from seriate.speech.goal import form_goal
    from seriate.speech.instruction import InstructionError

    from seriate.speech.config import SpeechConfig

    V_E, known = cup_V_E(), SpeechConfig().known
    goal, a, b = form_goal(taught_put_child(), ("the", "small", "red", "cup"), ("the", "big", "blue", "cup"),
                           CUPS, V_E, known)
    assert (goal.unit, goal.recipient) == (("cup0",), ("cup3",)) and goal.describe() == "cup0 into cup3"
    assert a.words["red"]["margin"] > known and abs(a.words["the"]["response"]) < 1e-9
    assert a.margin >= known and b.runner_up == "cup4"  # "big" pulls to both big cups, "blue" to cup3
    swapped = taught_put_child()
    r, y = swapped.words.index("red"), swapped.words.index("yellow")
    swapped.A[0, [r, y]] = swapped.A[0, [y, r]]
    swapped._B[0, [r, y]] = swapped.B[0, [y, r]]
    goal, _a, _b = form_goal(swapped, ("the", "red", "cup"), ("the", "green", "cup"), CUPS, V_E, known)
    assert goal.describe() == "cup1 into cup2"
    with pytest.raises(InstructionError, match='cannot tell which cup "the red cup" is'):
        form_goal(taught_put_child(unlearned=("red",)), ("the", "red", "cup"), ("the", "green", "cup"), CUPS, V_E,
                  known)
    with pytest.raises(InstructionError, match="bind the same cup"):  # (the CLI's grammar check refuses it first)
        form_goal(swapped, ("the", "red", "cup"), ("the", "small", "red", "cup"), CUPS, V_E, known)


@pytest.fixture
def put_child_file(tmp_path):
    path = tmp_path / "put_child.json"
    taught_put_child().save(path)
    return path


@pytest.mark.parametrize("sentence,message,looks", [
    ("", "the sentence is empty", False),
    ("fetch me a wug", "knows none of the words", False),
    ("put the wug in the blick", 'cannot tell which cup "the wug" is', True),
    ("put the cyan cup in the red cup", "no cyan cup on the table", False),
    ("put the big red cup in the green cup", "no big red cup on the table", False),
    ("put the red cup in the red cup", "are the same cup", False),
    ("put the red cup in the cup", 'cannot tell which cup "the cup" is', True),
])
def test_put_bad_input_is_one_line_exit_2_and_nothing_moves(put_child_file, tmp_path, capsys, monkeypatch,
                                                              sentence, message, looks):
    """Bad input: one line, exit 2, the arm never acts and nothing is written; what the table can
    check is refused before any scene is built, what needs the child's eyes after it has looked."""
    refused_before_acting(monkeypatch, capsys, tmp_path, [str(put_child_file), sentence], message, looks)


def test_put_the_named_cup_in_the_named_cup_with_the_arm(put_child_file, tmp_path, capsys):
    """End to end, 3 cups, ground truth: the goal from the words, MCS and the arm build the named
    pair, judged from the world state; deterministic (the same run twice)."""
    from seriate.commands.instruct import instruct_put

    out = tmp_path / "run"
    sentence = "put the small red cup in the big green cup"
    assert main(["instruct", "--child", str(put_child_file), sentence, "--cups", "3", "--seed", "1",
                 "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert "the goal it formed: cup0 (red) in cup2 (green)" in text and "world shows the pair" in text
    res = json.loads((out / "instruct.json").read_text())
    assert res["goal"] == {"moved": "cup0", "recipient": "cup2", "described": "cup0 into cup2"}
    assert res["built"] is True and res["goal_named"] is True
    final = res["final_state"]
    cups = final["cups"]  # the world says so
    assert cups["cup0"]["parent"] == "cup2" and cups["cup0"]["relation"] == "inside" and cups["cup1"]["parent"] is None
    assert [c["words"] for c in res["commands"]] == ["shape the hand", "grasp cup0", "carry cup0 to cup2"]
    assert (out / "fig3_attention.png").exists() and (out / "fig5_timeline.png").exists()
    again = instruct_put(instruction_config(seed=1, cups=3), WordLearner.load(put_child_file, WordsConfig()),
                         sentence, 1)
    assert again.built and [round(c.t, 3) for c, _ok, _p in again.episode.commands] == [c["t"] for c in res["commands"]]
    assert json.loads(json.dumps(again.episode.final.to_dict())) == final


# -- issue 16's put acceptance (the same 10 narrated 5-cup demonstrations, 20 new layouts): SERIATE_ACCEPTANCE=1
# layouts never tuned on (tuning: child of demonstrations 900-909, layouts 900-909). Used so far:
# 1100-1119 (run 1, 12 of 20, before the phrase bound the cup it names), 1200-1219 (run 2, 20 of 20),
# 1600-1619 (session 6, after the word learner's changes); SERIATE_PUT_LAYOUTS="A-B" sets them
def seeds_from_env(name: str, default: range) -> list[int]:
    """Seeds from the environment variable ``name`` ("1600-1619", or "1600,1603,1610"), else ``default``."""
    text = os.environ.get(name, "").strip()
    if not text:
        return list(default)
    out = []
    for part in text.split(","):
        a, _, b = part.partition("-")
        out += list(range(int(a), int(b or a) + 1))
    return out


PUT_LAYOUTS = seeds_from_env("SERIATE_PUT_LAYOUTS", range(1600, 1620))
PAIR_SEED = 16  # the seeded order of the ten (smaller, bigger) pairs of five cups, each named twice
_CHILD: dict = {}


def acceptance_child(folder):
    """The acceptance child (10 narrated 5-cup demonstrations, TRAIN_SEEDS, ground truth, the
    strategies in turn, the child carried across), trained once per process and saved as
    seriate demo --child saves it; its file path."""
    import shutil
    from pathlib import Path

    from seriate.analysis.narration import train_child

    if "path" not in _CHILD:
        import tempfile

        words = train_child(TRAIN_SEEDS, 5, "ground_truth")
        _CHILD["path"] = Path(tempfile.mkdtemp(prefix="seriate-child-")) / "child.json"
        words.save(_CHILD["path"])
    path = Path(folder) / "child.json"
    shutil.copy(_CHILD["path"], path)
    return path


def put_pairs(n_layouts: int, n_cups: int = 5, seed: int = PAIR_SEED) -> list[tuple[int, int]]:
    """The pairs named, fairly: every (smaller, bigger) pair of cups (every size and colour as
    moved cup and as recipient) in a seeded order, repeated to fill ``n_layouts``."""
    pairs = [(a, b) for a in range(n_cups) for b in range(n_cups) if a < b]
    order = [pairs[i] for i in np.random.default_rng(seed).permutation(len(pairs))]
    return (order * (n_layouts // len(pairs) + 1))[:n_layouts]


def put_sentence_for(a, b, table) -> str:
    """"put the red cup in the blue cup": the caretaker's put sentence (its cups by colour)."""
    return f"put the {a.colour} cup in the {b.colour} cup"


@pytest.mark.skipif(not os.environ.get("SERIATE_ACCEPTANCE"),
                    reason="10 narrated demonstrations and 20 put instructions with the arm: set SERIATE_ACCEPTANCE=1")
def test_acceptance_put_the_named_cup_in_the_named_cup_after_ten_narrated_demonstrations(tmp_path):
    from seriate.commands.instruct import instruct_put
    from seriate.speech.instruction import InstructionError

    child = acceptance_child(tmp_path)
    table = table_of(5)
    built, bound = [], []
    for seed, (a, b) in zip(PUT_LAYOUTS, put_pairs(len(PUT_LAYOUTS))):
        sentence = put_sentence_for(table[a], table[b], table)
        try:
            r = instruct_put(instruction_config(seed=seed), WordLearner.load(child, WordsConfig()), sentence, seed)
        except InstructionError as exc:  # the child could not bind a phrase: it did nothing
            print(seed, sentence, "refused:", exc)
            built.append(False)
            bound.append(False)
            continue
        built.append(bool(r.built))
        bound.append(bool(r.goal_named))
        print(seed, sentence, "goal", r.goal.describe(), "bound" if r.goal_named else "NOT bound",
              "built" if r.built else "NOT built", r.episode.actions_text(), r.episode.error)
    print(f"put acceptance, layouts {PUT_LAYOUTS[0]}-{PUT_LAYOUTS[-1]}: built {sum(built)} of {len(built)}, "
          f"goal bound to the named cups {sum(bound)}")
    assert np.mean(built) >= 0.8, f"built {sum(built)} of {len(built)} (goal bound to the named cups {sum(bound)})"
