"""seriate instruct "put the <cup> and the <cup> in the <cup>" (issue 16, words steer imitation):
the caretaker's pot sentence read back by the grammar, one target state per named cup formed
from the child's learned bindings and given to MCS, the arm acting, judged from the world state;
bad input is one line, exit 2, and nothing moves."""

from __future__ import annotations

import json
import os

import numpy as np
import pytest

from seriate.cli import main
from seriate.commands.instruct import instruct_put, instruction_config
from seriate.speech.grammar import COLOUR, SIZE, ParseError, parse_put, put_sentence
from seriate.speech.instruction import InstructionError, sentence_words, table_of
from seriate.words.config import WordsConfig
from seriate.words.learner import WordLearner

from test_instruct import (CUPS, TRAIN_SEEDS, acceptance_child, cup_V_E, refused_before_acting,
                           seeds_from_env, taught_put_child, without_words)
import test_instruct


def taught_conj_child(unlearned=()):
    """taught_put_child that has also heard "and" with everything (it sets no cup apart)."""
    L = taught_put_child()
    L.add_words(["and"])
    k = L.words.index("and")
    L.A[0, k] = 0.1
    L._m[0, k] = 1.0
    L._B[0, k] = test_instruct.CUP_UNITS.mean(axis=0)
    return without_words(L, unlearned)


# -- the grammar reads back what the caretaker says -------------------------------------------------
def test_parse_reads_back_every_put_sentence_the_caretaker_says():
    table = table_of(5)
    t = {c.name: c for c in table}
    cases = [
        ([[t["cup0"]]], t["cup3"], COLOUR, [[("the", "red", "cup")]], ("the", "blue", "cup")),
        ([[t["cup0"]]], t["cup3"], SIZE, [[("the", "smaller", "cup")]], ("the", "bigger", "cup")),
        ([[t["cup2"]], [t["cup0"]]], t["cup3"], COLOUR, [[("the", "green", "cup")], [("the", "red", "cup")]],
         ("the", "blue", "cup")),
        ([[t["cup2"]], [t["cup1"]], [t["cup0"]]], t["cup4"], COLOUR,
         [[("the", "green", "cup")], [("the", "yellow", "cup")], [("the", "red", "cup")]], ("the", "purple", "cup")),
        ([[t["cup1"], t["cup0"]]], t["cup3"], COLOUR, [[("the", "yellow", "cup"), ("the", "red", "cup")]],
         ("the", "blue", "cup")),
        ([[t["cup2"], t["cup1"], t["cup0"]]], t["cup4"], SIZE,
         [[("the", "green", "cup"), ("the", "yellow", "cup"), ("the", "red", "cup")]], ("the", "big", "cup")),
    ]
    for units, recipient, by, want_units, want_rec in cases:
        words = put_sentence(units, recipient, table, by)
        p = parse_put(words)
        assert [list(u) for u in p.units] == want_units and p.recipient == want_rec, words
        assert p.conjunction == (len(units) > 1) and p.relative == any(len(u) > 1 for u in units)
    for bad, message in [("put the red cup", "say where to put it"),
                         ("put the red cup and in the blue cup", "name the cup to put"),
                         ("put the red cup and the green cup in", "name the cup to put it in"),
                         ("put the yellow cup with the red cup in the blue cup", "a relative clause ends"),
                         ("put the red cup in the blue cup and the green cup", "after the recipient"),
                         ("look at the red cup", "not a put sentence")]:
        with pytest.raises(ParseError, match=message):
            parse_put(sentence_words(bad))


def test_conjunction_checks_before_anything_runs():
    from seriate.speech.goal import check_put, put_phrases

    table, known = table_of(5), taught_conj_child().words
    words = sentence_words("put the red cup and the green cup in the blue cup")
    assert check_put(words, known, table) == (((("the", "red", "cup"),), (("the", "green", "cup"),)),
                                              ("the", "blue", "cup"))
    with pytest.raises(InstructionError, match="a conjunction"):
        put_phrases(words)
    for sentence, message in [
            ("put the red cup and the red cup in the blue cup", "are the same cup: a cup cannot be put in twice"),
            ("put the red cup and the blue cup in the blue cup", "are the same cup: a cup cannot go in itself"),
            ("put the red cup and the cyan cup in the blue cup", "no cyan cup on the table"),
            ("put the yellow cup with the red cup in it in the blue cup", "a relative clause"),
    ]:
        with pytest.raises(InstructionError, match=message):
            check_put(sentence_words(sentence), known, table)
    with pytest.raises(InstructionError, match='never heard "and"'):
        check_put(words, [w for w in known if w != "and"], table)
    check_put(sentence_words("put the red cup in the blue cup"), [w for w in known if w != "and"], table)


# -- the goals from the child's bindings ------------------------------------------------------------
def test_the_goals_come_from_the_learned_bindings_and_mcs_meets_them_in_either_order():
    """One target state per named cup, each inside the recipient's structure with the other named
    cups; which cups is the child's lexicon (swap "red" and "yellow" and the yellow cup is moved);
    MCS's internal simulation meets both from the bare table, in the order heard (its tie-break,
    the earliest formed first), and either one after the other is met."""
    from seriate.model.retrieval import best_plan
    from seriate.speech.config import SpeechConfig
    from seriate.speech.goal import form_goals

    V_E, known = cup_V_E(), SpeechConfig().known
    red, green, blue = ("the", "red", "cup"), ("the", "green", "cup"), ("the", "blue", "cup")
    goals, moved, into = form_goals(taught_conj_child(), (red, green), blue, CUPS, V_E, known)
    assert [(g.unit, g.recipient) for g in goals] == [(("cup0",), ("cup3", "cup2")), (("cup2",), ("cup3", "cup0"))]
    assert [b.cup for b in moved] == ["cup0", "cup2"] and into.cup == "cup3"
    assert [b.name for b in moved] == ["red", "green"] and into.name == "blue"
    table = {c: None for c in CUPS}
    plan, unmet = best_plan(goals, table)
    assert [g.top for g in plan] == ["cup0", "cup2"] and not unmet
    back, _m, _i = form_goals(taught_conj_child(), (green, red), blue, CUPS, V_E, known)
    plan, unmet = best_plan(back, table)
    assert [g.top for g in plan] == ["cup2", "cup0"] and not unmet
    for done in ({"cup0": "cup3"}, {"cup2": "cup3"}, {"cup2": "cup3", "cup0": "cup2"}):
        state = {**table, **done}
        plan, unmet = best_plan(goals, state)
        assert not unmet and len(plan) == 2 - len(done), done
    # (a recipient of the cup alone would be a target state the first act makes unmeetable: the
    # recipient's structure would no longer be the one the goal was formed with)
    import dataclasses

    alone = [dataclasses.replace(g, recipient=g.recipient[:1]) for g in goals]
    assert len(best_plan(alone, table)[1]) == 1
    swapped = taught_conj_child()
    r, y = swapped.words.index("red"), swapped.words.index("yellow")
    swapped.A[0, [r, y]] = swapped.A[0, [y, r]]
    swapped._B[0, [r, y]] = swapped.B[0, [y, r]]
    goals, _m, _i = form_goals(swapped, (red, green), blue, CUPS, V_E, known)
    assert [g.top for g in goals] == ["cup1", "cup2"]
    with pytest.raises(InstructionError, match='cannot tell which cup "the red cup" is'):
        form_goals(taught_conj_child(unlearned=("red",)), (red, green), blue, CUPS, V_E, known)
    with pytest.raises(InstructionError, match="bind the same cup for the child .cup1.: a cup cannot be put in twice"):
        form_goals(swapped, (red, ("the", "small", "red", "cup")), blue, CUPS, V_E, known)


# -- bad input through the command ------------------------------------------------------------------
@pytest.fixture
def conj_child_file(tmp_path):
    path = tmp_path / "conj_child.json"
    taught_conj_child().save(path)
    return path


@pytest.mark.parametrize("sentence,message,looks,child", [
    ("put the red cup and the red cup in the green cup", "a cup cannot be put in twice", False, "conj"),
    ("put the red cup and the green cup in the green cup", "a cup cannot go in itself", False, "conj"),
    ("put the yellow cup with the red cup in it in the green cup", "a relative clause", False, "conj"),
    ("put the red cup and the yellow cup in the green cup", 'never heard "and"', False, "put"),
    ("put the red cup and the wug in the green cup", 'cannot tell which cup "the wug" is', True, "conj"),
    ("put the red cup and the yellow cup in", "name the cup to put it in", False, "conj"),
])
def test_conjunction_bad_input_is_one_line_exit_2_and_nothing_moves(conj_child_file, tmp_path, capsys, monkeypatch,
                                                                      sentence, message, looks, child):
    path = conj_child_file
    if child == "put":
        path = tmp_path / "put_child.json"
        taught_put_child().save(path)
    refused_before_acting(monkeypatch, capsys, tmp_path, [str(path), sentence], message, looks)


# -- end to end: the arm builds the pot the sentence names, judged from the world -------------------
def test_put_two_named_cups_in_the_named_cup_with_the_arm(conj_child_file, tmp_path, capsys):
    """3 cups, ground truth, seed 1, the caretaker's pot sentence (larger first, as it says it):
    two goals from the words, MCS and the arm act twice, and the world shows both named cups in
    the green cup (the yellow directly, the red inside the yellow)."""
    out = tmp_path / "run"
    sentence = "put the yellow cup and the red cup in the green cup"
    assert main(["instruct", "--child", str(conj_child_file), sentence, "--cups", "3", "--seed", "1",
                 "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert ("the goals it formed: cup1 (yellow) in cup2 (green) that may hold cup0; "
            "cup0 (red) in cup2 (green) that may hold cup1") in text
    assert "cup1 directly inside cup2, cup0 transitively inside cup2; shows what was asked" in text
    res = json.loads((out / "instruct.json").read_text())
    assert [(g["moved"], g["recipient"]) for g in res["goals"]] == [("cup1", "cup2"), ("cup0", "cup2")]
    assert [b["cup"] for b in res["bindings"]["moved"]] == ["cup1", "cup0"] and res["goal_named"] is True
    assert [c["words"] for c in res["commands"]] == ["shape the hand", "grasp cup1", "carry cup1 to cup2",
                                                     "shape the hand", "grasp cup0", "carry cup0 to cup2"]
    cups = res["final_state"]["cups"]  # the world says so
    assert cups["cup2"]["parent"] is None
    assert (cups["cup1"]["parent"], cups["cup1"]["relation"]) == ("cup2", "inside")
    assert (cups["cup0"]["parent"], cups["cup0"]["relation"]) == ("cup1", "inside")
    assert res["inside"] == {"cup1": "directly", "cup0": "transitively"} and res["built"] is True
    assert (out / "fig3_attention.png").exists() and (out / "fig5_timeline.png").exists()


# -- the conjunction acceptance (the put acceptance's child, 20 new layouts): SERIATE_ACCEPTANCE=1
CONJ_LAYOUTS = seeds_from_env("SERIATE_CONJ_LAYOUTS", range(1620, 1640))  # never used for anything else
TRIPLE_SEED = 17


def conj_triples(n_layouts: int, n_cups: int = 5, seed: int = TRIPLE_SEED) -> list[tuple[int, int, int]]:
    """(first named, second named, recipient): every two cups into a cup bigger than both (each
    of the ten triples of five cups), once in the caretaker's order (the larger first: it fits
    the smaller in the larger) and once the other way, in a seeded order."""
    triples = [(a, b, c) for c in range(n_cups) for b in range(c) for a in range(b)]
    asked = [(b, a, c) for a, b, c in triples] + [(a, b, c) for a, b, c in triples]
    order = [asked[i] for i in np.random.default_rng(seed).permutation(len(asked))]
    return (order * (n_layouts // len(asked) + 1))[:n_layouts]


@pytest.mark.skipif(not os.environ.get("SERIATE_ACCEPTANCE"),
                    reason="10 narrated demonstrations and 20 conjunctions with the arm: set SERIATE_ACCEPTANCE=1")
def test_acceptance_put_two_named_cups_in_the_named_cup_after_ten_narrated_demonstrations(tmp_path):
    child = acceptance_child(tmp_path)
    table = table_of(5)
    built, bound = [], []
    for seed, (a, b, c) in zip(CONJ_LAYOUTS, conj_triples(len(CONJ_LAYOUTS))):
        sentence = f"put the {table[a].colour} cup and the {table[b].colour} cup in the {table[c].colour} cup"
        try:
            r = instruct_put(instruction_config(seed=seed), WordLearner.load(child, WordsConfig()), sentence, seed)
        except InstructionError as exc:
            print(seed, sentence, "refused:", exc)
            built.append(False)
            bound.append(False)
            continue
        built.append(bool(r.built))
        bound.append(bool(r.goal_named))
        print(seed, sentence, "goals", [g.top + " in " + g.into for g in r.goals],
              "bound" if r.goal_named else "NOT bound", "built" if r.built else "NOT built", r.shows(),
              r.episode.actions_text(), "|", r.episode.structure_text(), r.episode.error)
    print(f"conjunction acceptance, layouts {CONJ_LAYOUTS[0]}-{CONJ_LAYOUTS[-1]} (children of {TRAIN_SEEDS[0]}-"
          f"{TRAIN_SEEDS[-1]}): built {sum(built)} of {len(built)}, goals bound to the named cups {sum(bound)}")
    assert np.mean(built) >= 0.8, f"built {sum(built)} of {len(built)} (goals bound to the named cups {sum(bound)})"


# -- several sentences in order on one table: the relative clause's unit from the goals before it ---
def taught_rel_child():
    """taught_conj_child that has also heard "with" and "it" with everything."""
    L = taught_conj_child()
    L.add_words(["with", "it"])
    for w in ("with", "it"):
        k = L.words.index(w)
        L.A[0, k] = 0.1
        L._m[0, k] = 1.0
        L._B[0, k] = test_instruct.CUP_UNITS.mean(axis=0)
    return L


def test_a_relative_clause_binds_the_unit_the_goals_before_it_build():
    """"put the red cup in the yellow cup", then "put the cup with the red cup in it in the blue
    cup": the head is the cup the first goal puts the red cup in (the yellow one), and the second
    goal moves that unit, as a learned subassembly's does; MCS plans the first goal first (the
    unit does not exist before). What cannot be followed is refused."""
    from seriate.model.retrieval import best_plan
    from seriate.speech.config import SpeechConfig
    from seriate.speech.goal import check_put, form_sequence_goals

    V_E, known, table = cup_V_E(), SpeechConfig().known, table_of(5)
    L = taught_rel_child()

    def sentences(*ss):
        return [check_put(sentence_words(s), L.words, table, first=(k == 0)) for k, s in enumerate(ss)]
    first = "put the red cup in the yellow cup"
    goals, bound = form_sequence_goals(L, sentences(first, "put the cup with the red cup in it in the blue cup"),
                                       CUPS, V_E, known)
    assert [(g.unit, g.recipient) for g in goals] == [(("cup0",), ("cup1",)), (("cup1", "cup0"), ("cup3",))]
    (units2, into2) = bound[1]
    assert [b.cup for b in units2[0]] == ["cup1", "cup0"] and units2[0][0].holds == "cup0" and into2.cup == "cup3"
    plan, unmet = best_plan(list(reversed(goals)), {c: None for c in CUPS})
    assert [g.k for g in plan] == [0, 1] and not unmet  # the unit exists only after the first goal
    goals, _b = form_sequence_goals(L, sentences(first, "put the yellow cup with the red cup in it in the blue cup"),
                                    CUPS, V_E, known)  # its head's own name agrees
    assert goals[1].unit == ("cup1", "cup0")
    for later, message in [("put the cup with the green cup in it in the blue cup", "knows no cup with cup2 in it"),
                           ("put the green cup with the red cup in it in the blue cup",
                            "is cup2 for the child, but the cup its goals put cup0 in is cup1"),
                           ("put the red cup in the blue cup", "cup0 (\"the red cup\") is in cup1 by then")]:
        with pytest.raises(InstructionError, match=message.replace("(", r"\(").replace(")", r"\)")):
            form_sequence_goals(L, sentences(first, later), CUPS, V_E, known)
    with pytest.raises(InstructionError, match="a relative clause"):  # first: a new table has no unit
        check_put(sentence_words("put the cup with the red cup in it in the blue cup"), L.words, table)
    with pytest.raises(InstructionError, match='never heard "with"'):
        check_put(sentence_words("put the cup with the red cup in it in the blue cup"),
                  [w for w in L.words if w != "with"], table, first=False)


@pytest.fixture
def rel_child_file(tmp_path):
    path = tmp_path / "rel_child.json"
    taught_rel_child().save(path)
    return path


@pytest.mark.parametrize("argv,message", [
    (["put the cup with the red cup in it in the green cup"], "a relative clause"),
    (["put the red cup in the yellow cup", "--then", "look at the red cup"], "only put sentences"),
    (["put the red cup in the yellow cup", "--then", "put the cup with the green cup in it in the yellow cup"],
     "knows no cup with cup2 in it"),
])
def test_several_sentences_bad_input_is_one_line_exit_2_and_nothing_moves(rel_child_file, tmp_path, capsys,
                                                                            monkeypatch, argv, message):
    refused_before_acting(monkeypatch, capsys, tmp_path, [str(rel_child_file), *argv], message)


def test_put_a_cup_in_a_cup_then_that_unit_in_a_third_with_the_arm(rel_child_file, tmp_path, capsys):
    """3 cups, ground truth, seed 1: "put the red cup in the yellow cup", then "put the cup with
    the red cup in it in the green cup" on the same table: the child moves the red cup, then the
    unit it made (a subassembly), judged from the world: cup2[cup1[cup0]]."""
    out = tmp_path / "run"
    assert main(["instruct", "--child", str(rel_child_file), "put the red cup in the yellow cup", "--then",
                 "put the cup with the red cup in it in the green cup", "--cups", "3", "--seed", "1",
                 "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert "the goal it formed: cup1 (yellow, with cup0 in it) in cup2 (green)" in text
    assert "the sentence names cup1 with cup0 in it, in cup2: goal bound to them, world shows the unit in it" in text
    res = json.loads((out / "instruct.json").read_text())
    assert [s["built"] for s in res["steps"]] == [True, True] and res["built"] is True
    assert res["steps"][1]["goals"][0]["unit"] == ["cup1", "cup0"]
    assert [c["words"] for c in res["commands"]] == ["shape the hand", "grasp cup0", "carry cup0 to cup1",
                                                     "shape the hand", "grasp cup1", "carry cup1 to cup2"]
    cups = res["final_state"]["cups"]  # the world says so
    assert [(cups[c]["parent"], cups[c]["relation"]) for c in ("cup0", "cup1", "cup2")] == \
        [("cup1", "inside"), ("cup2", "inside"), (None, None)]


# -- the sequence acceptance (the same child, 10 new layouts): SERIATE_ACCEPTANCE=1
SEQ_LAYOUTS = seeds_from_env("SERIATE_SEQ_LAYOUTS", range(1640, 1650))  # never used for anything else


def seq_triples(n_layouts: int, n_cups: int = 5, seed: int = TRIPLE_SEED) -> list[tuple[int, int, int]]:
    """(a, b, c), a < b < c: "put a in b", then "put the cup with a in it in c"; every triple of
    five cups once, in a seeded order."""
    triples = [(a, b, c) for c in range(n_cups) for b in range(c) for a in range(b)]
    order = [triples[i] for i in np.random.default_rng(seed).permutation(len(triples))]
    return (order * (n_layouts // len(triples) + 1))[:n_layouts]


@pytest.mark.skipif(not os.environ.get("SERIATE_ACCEPTANCE"),
                    reason="10 narrated demonstrations and 10 two-sentence instructions with the arm: "
                           "set SERIATE_ACCEPTANCE=1")
def test_acceptance_put_a_cup_in_a_cup_then_the_unit_in_a_third_after_ten_narrated_demonstrations(tmp_path):
    from seriate.commands.instruct import instruct_puts

    child = acceptance_child(tmp_path)
    table = table_of(5)
    built, bound = [], []
    for seed, (a, b, c) in zip(SEQ_LAYOUTS, seq_triples(len(SEQ_LAYOUTS))):
        ss = [f"put the {table[a].colour} cup in the {table[b].colour} cup",
              f"put the cup with the {table[a].colour} cup in it in the {table[c].colour} cup"]
        try:
            rs = instruct_puts(instruction_config(seed=seed), WordLearner.load(child, WordsConfig()), ss, seed)
        except InstructionError as exc:
            print(seed, ss, "refused:", exc)
            built.append(False)
            bound.append(False)
            continue
        built.append(all(bool(r.built) for r in rs))
        bound.append(all(bool(r.goal_named) for r in rs))
        print(seed, ss, "goals", [g.describe() for r in rs for g in r.goals], "bound" if bound[-1] else "NOT bound",
              "built" if built[-1] else "NOT built", rs[0].episode.actions_text(), "|",
              rs[0].episode.structure_text(), rs[0].episode.error)
    print(f"sequence acceptance, layouts {SEQ_LAYOUTS[0]}-{SEQ_LAYOUTS[-1]}: built {sum(built)} of {len(built)}, "
          f"goals bound to the named cups {sum(bound)}")
    assert np.mean(built) >= 0.8, f"built {sum(built)} of {len(built)} (goals bound to the named cups {sum(bound)})"
