"""seriate.analysis.narration: the read-back measure and its table (the live runs are a measurement)."""

from seriate.analysis.narration import CONDITIONS, expected_steps, lcs, main, table
from seriate.world.demonstration import DemoPlan, Move


def test_lcs_counts_the_steps_read_back_in_order():
    a = [1, 2, 3, 4, 5, 6]
    assert lcs(a, a) == 6
    assert lcs(a, [2, 1, 3, 4, 6, 5]) == 4
    assert lcs(a, []) == 0 and lcs([], a) == 0
    assert lcs(a, [6, 5, 4, 3, 2, 1]) == 1


def test_expected_steps_follow_the_cups_a_move_carries():
    plan = DemoPlan("subassembly", [Move("cup0", "cup1", "left"), Move("cup1", "cup2", "right")])
    s = expected_steps(plan)
    assert [k for k, _ in s] == ["grasp", "carry", "nest"] * 2
    assert s[3] == ("grasp", frozenset({"cup0", "cup1"}))  # the second move carries the nest
    assert s[5] == ("nest", frozenset({"cup0", "cup1", "cup2"}))


def test_table_pairs_the_conditions_by_seed():
    rows = []
    for seed, silent, words in ((1, 0.5, 1.0), (2, 1.0, 1.0), (3, 0.75, 0.5)):
        for c in CONDITIONS:
            v = {"silent": silent, "words": words}.get(c, 1.0)
            rows.append({"seed": seed, "condition": c, "read_back": v, "exact": int(v == 1.0)})
    rows.append({"seed": 4, "condition": "silent", "read_back": 0.0, "exact": 0})  # not in every condition
    lines = table(rows)
    assert lines[1].split()[:3] == ["silent", "3", "0.750"]
    assert lines[3].split()[:3] == ["words", "3", "0.833"] and lines[3].split()[-1] == "2/3"
    assert "words - silent (paired): +0.083" in lines[5] and "better on 1, worse on 1 of 3" in lines[5]
    assert "narrated - silent (the pauses, paired): +0.250" in lines[7] and "better on 2, worse on 0 of 3" in lines[7]


def test_bad_input_is_one_line_exit_2(tmp_path, capsys):
    assert main(["--seeds", "x-y", "--out", str(tmp_path / "a.csv")]) == 2
    assert main(["--cups", "9", "--out", str(tmp_path / "a.csv")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 2 and all(e.startswith("error:") for e in err)
