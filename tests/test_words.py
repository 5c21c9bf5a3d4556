"""The word learner (seriate/words): bindings from attended co-occurrence, the attention gate,
the cohort perception against the model's own, the child file, and the command's bad input."""

from __future__ import annotations

import json
import subprocess
import sys
import textwrap

import numpy as np
import pytest

from seriate.cli import main
from seriate.model import ModelConfig
from seriate.model.attention import Attention
from seriate.model.recognition import ObjectRecognition
from seriate.words.child import Utterance, listen_and_watch
from seriate.words.config import WordsConfig
from seriate.words.learner import WordLearner
from seriate.words.perception import CohortPerception, saliency_weights
from seriate.words.stimuli import NovelObject, at_time, ground_truth_display, novel_objects

RED, BLUE = (0.9, 0.1, 0.1), (0.1, 0.2, 0.9)
OTHERS = ((0.1, 0.8, 0.2), (0.9, 0.8, 0.1), (0.6, 0.1, 0.8), (0.1, 0.8, 0.8), (0.95, 0.5, 0.05))
SHAPES = ("block", "slab", "tower", "ball", "cone", "tee")


def _stream(objects, displays, seconds=2.0, fps=30.0, gaze_at=None):
    """Frames of consecutive static displays (lists of object indices), each ``seconds`` long."""
    t = 0.0
    for shown in displays:
        frame = ground_truth_display(objects, shown, t)
        if gaze_at is not None:
            origin = np.array([0.0, 0.6, 1.2])
            d = frame.positions[gaze_at] - origin
            frame = type(frame)(**{**frame.__dict__, "gaze_origin": origin, "gaze_direction": d / np.linalg.norm(d)})
        for _ in range(int(round(seconds * fps))):
            yield at_time(frame, t)
            t += 1.0 / fps


def test_a_word_heard_with_one_colour_binds_to_that_colour():
    rng = np.random.default_rng(3)
    displays, utterances = [], []
    reds = [NovelObject(f"red{k}", SHAPES[k], RED, float(rng.uniform(0.04, 0.065))) for k in range(6)]
    others = [NovelObject(f"oth{k}", SHAPES[(k + 2) % 6], OTHERS[k % 5], float(rng.uniform(0.04, 0.065)))
              for k in range(6)]
    objects = reds + others
    for k in range(16):  # two objects a display; "red" is heard when one is red, whatever its shape and size
        pair = [k % 6, 6 + (k + 1) % 6] if k % 2 else [6 + k % 6, 6 + (k + 3) % 6]
        displays.append(pair if k % 4 < 2 else pair[::-1])
        utterances.append(Utterance(3.0 * k + 0.5, ("look", "red") if k % 2 else ("look",)))
    child = listen_and_watch(_stream(objects, displays, seconds=3.0), utterances)
    lex = {e["word"]: e for e in child.lexicon()}
    red = lex["red"]["features"]
    assert red["colour"]["selectivity"] > 1.5 * max(red["shape"]["selectivity"], red["size"]["selectivity"]), red
    assert red["colour"]["value"][0] > 0.6 and max(red["colour"]["value"][1:]) < 0.3, red  # bound to red (0.76, 0.12, 0.10)
    # a new red object (never seen) evokes more of "red" than a new blue one of the same shape
    novel = [NovelObject("new_red", "capsule", RED, 0.05), NovelObject("new_blue", "capsule", BLUE, 0.05)]
    V_E = ground_truth_display(novel, [0, 1], 0.0).units[:, (0, 3, 4), :]
    R = child.response(V_E[None], np.array([-1, -1]), words=[child.words.index("red")])
    assert R[0, 0] > 1.3 * R[0, 1] > 0  # 1.7 times (same shape and size: only the colour differs)


@pytest.mark.parametrize("gazed", [0, 1])
def test_a_word_is_not_bound_to_the_object_the_child_does_not_attend(gazed):
    objects = novel_objects(2, np.random.default_rng(5))
    trace: list = []
    child = listen_and_watch(_stream(objects, [[0, 1]], seconds=0.4, gaze_at=gazed),
                             [Utterance(0.0, ("dax",))], trace=trace)
    attended, other = objects[gazed].name, objects[1 - gazed].name
    assert set(trace) == {attended}  # joint attention: the child follows the gaze all along
    w = child.words.index("dax")
    A = dict(zip(child.object_ids, child.A[0, w]))
    assert A[attended] > 0.01
    assert A[other] == 0.0


def test_a_known_word_leaves_the_other_object_to_the_new_word():
    """Bootstrapping: "ball" known for obj0; "ball wug" heard over obj0 and obj1 binds "wug" to obj1."""
    objects = novel_objects(2, np.random.default_rng(8))
    cfg = WordsConfig()
    known = listen_and_watch(_stream(objects, [[0]] * 30), [Utterance(2.0 * k + 0.3, ("ball",)) for k in range(30)])
    naive = WordLearner(cfg, tuple(o.name for o in objects))
    utter = [Utterance(2.0 * k + 0.3, ("ball", "wug")) for k in range(3)]
    both_known = listen_and_watch(_stream(objects, [[0, 1]] * 3), utter, learner=known)
    both_naive = listen_and_watch(_stream(objects, [[0, 1]] * 3), utter, learner=naive)

    def share(child):
        A = child.A[0, child.words.index("wug")]
        return A[child.object_ids.index(objects[1].name)] / A.sum()

    assert share(both_known) > share(both_naive) + 0.05  # 0.79 against 0.56 (0.63 against 0.55 without the alignment)


def test_a_word_heard_while_a_named_object_is_attended_binds_less_to_it():
    """The alignment (words.alignment): "ball" names obj0, "wug" was heard 4 times with obj1 alone;
    then "ball wug" is heard 6 times over obj0 alone (as "red" is heard in a relative clause while
    the cup that hides it is attended). Eq. 11 alone gives "wug" more on obj0 than on its own obj1
    (its error is far from 0); with each word's credit shared by what it already names, "ball"
    takes obj0's and "wug" stays bound to obj1, its colour selectivity higher."""
    objects = novel_objects(2, np.random.default_rng(8))
    out = {}
    for aligned in (False, True):
        cfg = WordsConfig(alignment=aligned)
        L = listen_and_watch(_stream(objects, [[0]] * 20), [Utterance(2.0 * k + 0.3, ("ball",)) for k in range(20)],
                             words_cfg=cfg)
        L = listen_and_watch(_stream(objects, [[1]] * 4), [Utterance(2.0 * k + 0.3, ("wug",)) for k in range(4)], L)
        L = listen_and_watch(_stream(objects, [[0]] * 6), [Utterance(2.0 * k + 0.3, ("ball", "wug")) for k in range(6)], L)
        w = L.words.index("wug")
        A = dict(zip(L.object_ids, L.A[0, w]))
        out[aligned] = (A[objects[1].name], A[objects[0].name], L.selectivity()[0, w, 0])
    (own0, other0, c0), (own1, other1, c1) = out[False], out[True]
    assert other0 > own0  # eq. 11 alone: 0.127 on obj0 against 0.114 on obj1
    assert own1 == pytest.approx(own0) and other1 < 0.7 * other0  # aligned: 0.075 on obj0
    assert c1 > 1.3 * c0  # colour selectivity 0.40 against 0.27


def test_the_credit_is_an_equal_share_until_a_word_names_the_object():
    from seriate.words.learner import credit

    V = np.array([0.9, 0.5, 0.2])
    np.testing.assert_allclose(credit(np.zeros((3, 4)), np.zeros(3), V, 0.05), 1.0)  # nothing learned: eq. 11
    A = np.array([[0.4, 0.0, 0.0, 0.0], [0.1, 0.1, 0.1, 0.1], [0.0, 0.3, 0.0, 0.0]])  # word 0 names object 0
    g = credit(A, A[:, 0], V, 0.05)
    assert g[0] > 1.0 > g[1] > g[2] and float(V @ g) == pytest.approx(V.sum())  # shared, not added
    np.testing.assert_allclose(credit(A, A[:, 0], V, 1e6), 1.0, atol=1e-5)  # a large prior: no competition


def test_the_cohort_perception_is_the_models_attention_and_recognition():
    cfg = ModelConfig()
    objects = [novel_objects(6, np.random.default_rng(s)) for s in (1, 2)]
    shows = [[[0, 1, 2], [3, 4, 5, 0], [1, 5]], [[2, 3], [0, 1, 4, 5], [3]]]
    n, fps = 6, 30.0
    cohort = CohortPerception(cfg, 2, n)
    model = [(Attention(cfg.attention, saliency_weights(cfg), n), ObjectRecognition(cfg.recognition, ("cup",) * n))
             for _ in range(2)]
    t = 0.0
    for d in range(3):
        frames = [ground_truth_display(objects[s], shows[s][d], t) for s in range(2)]
        cohort.set_displays(frames)
        for _ in range(45):
            V_SA_O, V_OR, _ = cohort.step(t)
            for s, (att, rec) in enumerate(model):
                a, r = att.step(at_time(frames[s], t)), rec.step(at_time(frames[s], t))
                assert cohort.focus[s] == a.focus
                np.testing.assert_allclose(cohort.V_SA[s], a.V_SA, atol=1e-12)
                np.testing.assert_allclose(cohort.V_I[s], a.V_I, atol=1e-12)
                np.testing.assert_allclose(V_OR[s], r.V_OR, atol=1e-12)
            t += 1.0 / fps


def test_the_child_file_round_trips_and_shows(tmp_path, capsys):
    objects = novel_objects(3, np.random.default_rng(2))
    child = listen_and_watch(_stream(objects, [[0, 1], [1, 2]]), [Utterance(0.3, ("the", "blicket"))])
    path = tmp_path / "child.json"
    child.save(path)
    back = WordLearner.load(path, WordsConfig())
    assert back.words == child.words and back.object_ids == child.object_ids
    np.testing.assert_allclose(back.A, child.A)
    np.testing.assert_allclose(back.selectivity(), child.selectivity())
    assert main(["words", "show", "--child", str(path)]) == 0
    out = capsys.readouterr().out
    assert "blicket" in out and objects[0].name in out
    path.write_text(json.dumps({"format": "seriate.child/1", "words": ["a"]}))
    assert main(["words", "show", "--child", str(path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "truncated or inconsistent" in err[0]


@pytest.mark.parametrize("argv, message", [
    (["--conditions", "5x5"], "unknown condition '5x5'"),
    (["--alternatives", "1"], "--alternatives 1"),
    (["--alternatives", "19"], "--alternatives 19"),
    (["--subjects", "0"], "--subjects 0"),
])
def test_yu_smith_refuses_bad_requests_in_one_line(tmp_path, capsys, argv, message):
    assert main(["words", "yu-smith", "--out", str(tmp_path / "o"), *argv]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("seriate words: error:") and message in err[0]
    assert not (tmp_path / "o").exists()


def test_the_learner_runs_without_the_simulator():
    """seriate.words (ground-truth displays, learner, Yu & Smith) imports nothing of PyBullet."""
    code = textwrap.dedent("""
        import sys
        sys.modules["pybullet"] = None  # any import of pybullet now fails
        sys.modules["pybullet_data"] = None
        from seriate.words.yu_smith import make_subject, YuSmithConfig
        from seriate.words.stimuli import ground_truth_display
        from seriate.words.child import listen_and_watch, Utterance
        sub = make_subject(0, 0, 2, 4, YuSmithConfig())
        frames = [ground_truth_display(sub.objects, sub.trials[0], k / 30) for k in range(30)]
        child = listen_and_watch(frames, [Utterance(0.1, (sub.words[0],))])
        assert child.A.sum() > 0
        assert not [m for m in sys.modules if m.startswith("seriate.world")]
        print("ok")
    """)
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "ok"


def test_yu_smith_writes_every_test_trial_and_ends_with_its_json(tmp_path, capsys):
    out = tmp_path / "ys"
    assert main(["words", "yu-smith", "--conditions", "4x4", "--subjects", "2", "--seed", "3", "--out", str(out)]) == 0
    lines = capsys.readouterr().out.strip().splitlines()
    result = json.loads(lines[-1])
    assert set(result) == {"conditions", "alternatives", "subjects"}
    assert result["alternatives"] == 4 and result["subjects"] == 2
    acc = result["conditions"]["4x4"]
    assert 0.0 <= acc["ci95"][0] <= acc["accuracy"] <= acc["ci95"][1] <= 1.0
    assert any(line.startswith("4x4") and "0.53" in line for line in lines)  # beside the human value
    rows = (out / "trials.csv").read_text().strip().splitlines()
    assert len(rows) == 1 + 2 * 18 and rows[0].startswith("condition,subject")
    correct = [int(r.split(",")[-1]) for r in rows[1:]]
    assert abs(np.mean(correct) - acc["accuracy"]) < 1e-3
    assert (out / "child-4x4.json").exists()
    assert main(["words", "show", "--child", str(out / "child-4x4.json")]) == 0


def test_a_saved_child_learns_on_over_two_episodes(tmp_path, capsys):
    from seriate.vision.stream import save_stream

    objects = novel_objects(3, np.random.default_rng(6))
    stream = tmp_path / "features.npz"
    save_stream(stream, list(_stream(objects, [[0, 1], [1, 2]], seconds=1.0)))
    child = tmp_path / "child.json"
    for k, words in enumerate((["the", "dax"], ["the", "wug"])):
        utter = tmp_path / f"u{k}.json"
        utter.write_text(json.dumps([{"t": 0.2, "words": words}]))
        assert main(["words", "learn", "--stream", str(stream), "--utterances", str(utter), "--child", str(child)]) == 0
    grown = WordLearner.load(child, WordsConfig())
    assert grown.words == ["the", "dax", "wug"]  # the second episode kept the first's words
    assert grown.A[0, grown.words.index("dax")].sum() > 0 and grown.A[0, grown.words.index("wug")].sum() > 0
    assert grown.m[0, grown.words.index("the")] > grown.m[0, grown.words.index("dax")]  # heard twice
    capsys.readouterr()
    bad = tmp_path / "bad.json"
    bad.write_text("[{\"words\": [\"a\"]}]")
    assert main(["words", "learn", "--stream", str(stream), "--utterances", str(bad), "--child", str(child)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "utterance file" in err[0]


def test_folding_the_feature_sums_lazily_is_exact():
    """The learner folds each object's co-activity into the feature-value sums only when the
    object's units change; folding at every tick gives the same sums."""
    cfg = WordsConfig()
    objects = novel_objects(4, np.random.default_rng(9))
    frames = [ground_truth_display(objects, shown, 0.0) for shown in ([0, 1], [2, 3], [1, 2])]
    ids = tuple(o.name for o in objects)
    lazy, eager = (WordLearner(cfg, ids, 1, ("a", "b")) for _ in range(2))
    rng = np.random.default_rng(1)
    t = 0.0
    for k in range(300):
        fr = frames[k // 100]
        focus = np.zeros((1, 4))
        focus[0, rng.choice(np.flatnonzero(fr.visible))] = 1.0
        V_E = fr.units[None][:, :, (0, 3, 4), :]
        for L in (lazy, eager):
            if k % 40 == 0:
                L.hear(np.array([k // 40 % 2]), t)
            L.step(t, 1 / 30, 0.99, focus, np.full((1, 4), 0.9), V_E)
        eager.fold()
        t += 1 / 30
    lazy.flush()  # its queued ticks run (without folding)
    unfolded = [L._C.sum() + L._sumV_one.sum() for L in (eager, lazy)]  # C and one child's per-object sums
    assert unfolded[0] == 0.0 and unfolded[1] > 0.0
    for name in ("m", "B", "m0", "B0"):
        np.testing.assert_allclose(getattr(lazy, name), getattr(eager, name), rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(lazy.selectivity(), eager.selectivity(), atol=1e-12)


def test_one_child_learns_as_a_child_of_a_cohort():
    cfg = WordsConfig()
    objects = novel_objects(4, np.random.default_rng(10))
    ids = tuple(o.name for o in objects)
    one, two = WordLearner(cfg, ids, 1, ("a", "b")), WordLearner(cfg, ids, 2, ("a", "b"))
    rng = np.random.default_rng(2)
    t = 0.0
    for k in range(200):
        fr = ground_truth_display(objects, [[0, 1], [2, 3]][k // 100], t)
        focus = np.zeros((1, 4))
        focus[0, rng.choice(np.flatnonzero(fr.visible))] = 1.0
        V_E, V_OR = fr.units[None][:, :, (0, 3, 4), :], rng.uniform(0.8, 0.95, (1, 4))
        if k % 30 == 0:
            one.hear(np.array([k % 2]), t)
            two.hear(np.array([k % 2, k % 2]), t)
        one.step(t, 1 / 30, 0.99, focus, V_OR, V_E)
        two.step(t, 1 / 30, 0.99, np.repeat(focus, 2, 0), np.repeat(V_OR, 2, 0), np.repeat(V_E, 2, 0))
        t += 1 / 30
    for name in ("A", "m", "B", "m0", "B0"):
        np.testing.assert_allclose(getattr(one, name)[0], getattr(two, name)[1], rtol=1e-12, atol=1e-15)



def test_one_childs_queued_ticks_are_its_ticks_run_one_by_one():
    """One child's step queues its ticks and runs them in batches: read after every tick (each
    read runs the queue) or only at the end, the learner is the same bit for bit, through words
    heard, displays changing mid-batch, ticks without focus or learning and new objects."""
    cfg = WordsConfig()
    objects = novel_objects(5, np.random.default_rng(11))
    ids = tuple(o.name for o in objects[:4])
    every, end = (WordLearner(cfg, ids, 1, ("a", "b", "c")) for _ in range(2))
    rng = np.random.default_rng(3)
    t = 0.0
    for k in range(400):
        shown = [[0, 1], [2, 3], [1, 2, 3], [0, 1]][k // 100]
        fr = ground_truth_display(objects[:4], shown, t)
        focus = np.zeros((1, 4))
        if k % 7:
            focus[0, rng.choice(np.flatnonzero(fr.visible))] = 1.0
        V_E, V_OR = fr.units[None][:, :, (0, 3, 4), :], rng.uniform(0.8, 0.95, (1, 4))
        for L in (every, end):
            if k % 45 == 5:
                L.hear(np.array([k % 3]), t)
            if k == 250:
                L.add_objects([objects[4].name])  # a new object unit mid-stream
            L.step(t, 1 / 30 if k % 50 else 1 / 15, 0.99, focus, V_OR, V_E, learn=k % 11 != 0)
        assert every.V.shape == (1, 3)  # runs its queue
        t += 1 / 30
    assert end._queue
    for name in ("V", "A", "m", "B", "m0", "B0"):
        np.testing.assert_array_equal(getattr(end, name), getattr(every, name))
    assert every.A.max() > 0.0

def test_a_queued_child_sees_the_attended_objects_units_change():
    """One child's step queues the attended object's external units only when they differ from
    those last queued for its column: an object unit whose colour changes while it is attended,
    mid-batch, and again after the focus was away, is folded with the units of each tick
    (B0 = sum dt a(units), exactly as tick by tick up to rounding)."""
    from seriate.words.learner import value_units

    cfg = WordsConfig()
    L = WordLearner(cfg, ("o0", "o1"), 1, ("a",))
    units = {c: np.array([c, (0.5, 0.5, 0.5), (0.3, 0.6, 0.9)]) for c in (RED, BLUE)}
    other = np.array([OTHERS[0], (0.2, 0.2, 0.2), (0.9, 0.1, 0.5)])
    dt, expected = 1 / 30, np.zeros(45)
    for k in range(700):
        colour = (RED, BLUE, RED)[min(k // 250, 2)]  # changes at 250 (mid-batch) and 500
        focus = np.zeros((1, 2))
        focus[0, 1 if 480 <= k < 520 else 0] = 1.0  # away and back across the second change
        V_E = np.stack([units[colour], other])[None]
        if k % 60 == 0:
            L.hear(np.array([0]), k * dt)
        L.step(k * dt, dt, 0.99, focus, np.full((1, 2), 0.9), V_E)
        expected += dt * value_units(V_E[0, [int(focus.argmax())]])[0]
    assert L._queue  # ticks still queued: reading B0 runs them and folds
    np.testing.assert_allclose(L.B0[0], expected, rtol=1e-12, atol=1e-15)
    assert np.isclose(L.m0[0], 700 * dt)


def test_a_weakly_bound_word_gives_no_top_down_cue():
    """V^T = H(R, theta) (eq. 15's threshold, words.recall_threshold): below theta, no cue."""
    theta = WordsConfig().recall_threshold
    L = WordLearner(WordsConfig(), ("a", "b", "c"), 1, ("dax",))
    R = np.array([[theta - 1e-3, theta + 1e-3, 1.5]])
    np.testing.assert_array_equal(L.top_down(R), [[0.0, theta + 1e-3, 1.0]])
    assert WordLearner(WordsConfig(recall_threshold=0.0), ("a",), 1).top_down(np.array([[0.01]]))[0, 0] == 0.01


def test_a_copy_of_a_child_that_has_learned_hears_and_learns_as_the_child():
    """copy.deepcopy of a learner after some ticks (its cached views of A, V and the per-object
    sums built): the copy and the original go on bit for bit alike. The views once stayed with
    the original's copies, detached: a copied child heard nothing (its word units stayed 0)."""
    import copy

    from seriate.words.child import WordClock

    def run(L, cols, n):
        clock = WordClock(L, [(0.1, "look"), (0.7, "red")])
        r = np.random.default_rng(1)
        for k in range(n):
            t = k / 30
            dt = clock.tick(t)
            V_SA = np.zeros((1, 3))
            V_SA[0, k % 3] = 1.0
            L.step(t, dt, 0.9, V_SA, r.random((1, 3)), r.random((1, 3, 3, 3)), cols)

    L = WordLearner(WordsConfig(), ("cup0", "cup1", "cup2"))
    L.add_words(["look", "at", "red"])
    cols = L.add_objects(("cup0", "cup1", "cup2"))
    L.start_episode()
    run(L, cols, 70)
    C = copy.deepcopy(L)
    for X in (L, C):
        X.start_episode()
        run(X, cols, 90)
    assert L.V.max() > 0 and np.abs(L.A).max() > 0  # it heard and learned
    assert np.array_equal(L.V, C.V) and np.array_equal(L.A, C.A)
    assert np.array_equal(L.m, C.m) and np.array_equal(L.B, C.B)
