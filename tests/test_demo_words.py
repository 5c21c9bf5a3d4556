"""Words steer the attention of seriate demo's child (issue 16): while it watches the narrated
demonstration, the words it knows, heard as their onsets pass, give the cue V^T_word of eq. 4 to
its observer, whose trace records the cue for Figure 3. Without a word heard (no child, a child
that knows no word, --no-speech) everything is as before, bit for bit. 3 cups, ground truth."""

from __future__ import annotations

import copy

import numpy as np
import pytest

from seriate.config import load_config
from seriate.episode import Timings, demonstrate
from seriate.model.observer import observe
from seriate.vision.stream import load_stream
from seriate.words.child import listen_and_watch, watch_with_words
from seriate.words.config import WordsConfig
from seriate.words.learner import WordLearner

SEED = 3  # 3-cup seriation: "look at the small red cup" (cup0), "look at the yellow cup" (cup1), ...
CUPS = ("cup0", "cup1", "cup2")
COLOURS = ("red", "yellow", "green")
_CHILD = []


def _cfg(speech=True):
    return load_config(None, {"world.n_cups": 3, "demo.strategy": "seriation", "camera.source": "ground_truth",
                              "world.seed": SEED, "speech.enabled": speech})


def knowing_child(strength=0.3) -> WordLearner:
    """A child whose colour words are bound to their cups (as a grown child's are) and whose frame
    words are spread over the cups; each word heard 1 s with the cups it is bound to, so that its
    selectivity is learned statistics (the colour words' high, the frame words' ~0), as
    tests/test_instruct.py's taught_child, for 3 cups."""
    if not _CHILD:
        from seriate.commands.instruct import instruction_config
        from seriate.speech.instruction import static_frames
        from seriate.words.learner import value_units
        from seriate.words.perception import word_units_of

        frames, _ = static_frames(instruction_config(seed=7, cups=3), 7, 0.5)
        f = frames[-1]
        U = value_units(word_units_of(f.units)[[f.object_ids.index(c) for c in CUPS]])
        words = ("look", "at", "the", "cup", "small", "big") + COLOURS
        L = WordLearner(WordsConfig(), CUPS, 1, words)
        L._m[0], L._m0[0], L._B0[0] = 1.0, 3.0, U.sum(axis=0)
        for k, c in enumerate(COLOURS):
            L.A[0, L.words.index(c), k] = strength
            L._B[0, L.words.index(c)] = U[k]
        for w in ("look", "at", "the", "cup", "small", "big"):
            L.A[0, L.words.index(w)] = 0.1
            L._B[0, L.words.index(w)] = U.mean(axis=0)
        _CHILD.append(L)
    return copy.deepcopy(_CHILD[0])


def _same(a, b) -> None:
    """Two learned structures are the same, bit for bit (CAs, precedence, the attention trace)."""
    assert a.kinds == b.kinds and np.array_equal(a.created_t, b.created_t) and np.array_equal(a.members, b.members)
    assert np.array_equal(a.W_P, b.W_P) and np.array_equal(a.V, b.V)
    assert a.demonstrated_steps() == b.demonstrated_steps()
    for k in ("t", "focus", "V_SA", "V_SA_O", "V_I", "V_T", "V_CA"):
        assert np.array_equal(a.trace[k], b.trace[k]), k
    assert "V_T_word" not in a.trace and "heard" not in a.trace


def test_without_a_word_heard_the_demonstration_is_watched_as_before(tmp_path):
    """No child, a child that knows no word: the structure is the plain observer's over the same
    frames (what seriate demo's child learned before the word cue), bit for bit; so is the lexicon
    a new child learns."""
    cfg = _cfg()
    path = tmp_path / "features.npz"
    plain = demonstrate(cfg, SEED, Timings(), record_stream=str(path), listen=True)
    frames = load_stream(path)
    _same(plain.learned.structure, observe(frames, cfg.model))
    empty = demonstrate(cfg, SEED, Timings(), listen=True, words=WordLearner(WordsConfig(), ()))
    _same(empty.learned.structure, plain.learned.structure)
    assert empty.lexicon.words == plain.lexicon.words and np.array_equal(empty.lexicon.A, plain.lexicon.A)


def test_the_configurations_words_section_reaches_the_childs_learner(tmp_path):
    """`seriate demo --config` with a [words] section: the new child's learner learns with those
    parameters (it was built with the defaults, whatever the configuration said), and so does a
    child loaded with --child."""
    from seriate.commands.demo import _load_child

    cfg = load_config(None, {"world.n_cups": 3, "demo.strategy": "seriation", "camera.source": "ground_truth",
                             "world.seed": SEED, "words.eta": 0.07})
    w = demonstrate(cfg, SEED, Timings(), listen=True)
    assert w.lexicon.cfg == cfg.words and w.lexicon.cfg.eta == 0.07
    default = demonstrate(_cfg(), SEED, Timings(), listen=True).lexicon  # the same frames, eta 0.035
    assert default.cfg.eta == WordsConfig().eta != 0.07 and default.words == w.lexicon.words
    assert not np.allclose(default.A, w.lexicon.A)
    w.lexicon.save(tmp_path / "child.json")
    assert _load_child(str(tmp_path / "child.json"), cfg.words).cfg.eta == 0.07


def test_no_speech_with_a_child_that_knows_words_is_watched_as_before(tmp_path):
    """--no-speech with a child that knows words: nothing is heard, the structure is the plain
    observer's over the same frames, bit for bit."""
    cfg = _cfg(speech=False)
    silent_path = tmp_path / "silent.npz"
    silent = demonstrate(cfg, SEED, Timings(), record_stream=str(silent_path), listen=True,
                         words=knowing_child())
    assert not silent.spoken
    _same(silent.learned.structure, observe(load_stream(silent_path), cfg.model))


def test_the_words_it_knows_steer_the_childs_attention_while_it_watches(tmp_path):
    """With a child that knows the colour words: the cue is 1 on the named cup while its look
    sentence is heard (from its colour word to the sentence's end) and below it on the other cups;
    the structure is watch_with_words' over the same frames and utterances (one shared loop), the
    attention differs from the silent child's; the lexicon learned after watching is as before
    (listen_and_watch over the frames): the cue listens with a copy of the child."""
    cfg = _cfg()
    path = tmp_path / "features.npz"
    child = knowing_child()
    before = copy.deepcopy(child)
    w = demonstrate(cfg, SEED, Timings(), record_stream=str(path), listen=True, words=child)
    s = w.learned.structure
    tr = s.trace
    assert tr["V_T_word"].shape == tr["V_SA"].shape
    d = WordsConfig().word_duration
    looks = [sp.utterance for sp in w.spoken if sp.about == "look"]
    assert len(looks) == 3
    for u in looks:
        named = next(c for c, col in zip(CUPS, COLOURS) if col in u.words)
        i = s.object_ids.index(named)
        colour_at = u.t + u.words.index(COLOURS[CUPS.index(named)]) * d
        heard = (tr["t"] >= colour_at + 0.1) & (tr["t"] <= u.t + len(u.words) * d)
        assert heard.any()
        cue = tr["V_T_word"][heard]
        assert cue[:, i].min() > 0.5 and cue[:, i].max() == pytest.approx(1.0)  # the named cup
        others = np.delete(cue, i, axis=1)
        assert (others < cue[:, [i]]).all()  # every other object less
    assert not tr["V_T_word"][tr["t"] < looks[0].t].any()  # nothing heard yet: no cue
    assert tr["heard"] and tr["heard"][0][0] == pytest.approx(looks[0].t)
    frames = load_stream(path)
    utterances = [sp.utterance for sp in w.spoken]
    shared = watch_with_words(frames, utterances, copy.deepcopy(before), cfg.model)
    assert np.array_equal(shared.W_P, s.W_P) and shared.kinds == s.kinds
    assert np.array_equal(shared.created_t, s.created_t)
    plain = observe(frames, cfg.model)
    assert not np.array_equal(plain.trace["focus"], tr["focus"])  # the words moved its focus
    # learning new associations stays after watching, over the same frames, as before
    again = listen_and_watch(frames, sorted(utterances, key=lambda u: u.t), copy.deepcopy(before), cfg.model)
    assert again.words == w.lexicon.words and np.array_equal(again.A, w.lexicon.A)
    assert np.array_equal(again.m, w.lexicon.m) and np.array_equal(again.B, w.lexicon.B)


def test_seriate_demo_figure3_draws_the_word_cue(tmp_path, monkeypatch, capsys):
    """seriate demo --child FILE with a child that knows words: it prints how long the cue pointed
    at each object, and Figure 3 of the run folder has the word cue of its panels' cups as dashed
    lines and the time words were heard shaded. Checked from the figure's artists, not its pixels."""
    pytest.importorskip("matplotlib")
    from seriate.cli import main
    from seriate.model import figures

    drawn = {}
    save = figures._save

    def keep(fig, path):
        drawn[str(path).rsplit("/", 1)[-1]] = fig
        return save(fig, path)

    monkeypatch.setattr(figures, "_save", keep)
    child = tmp_path / "child.json"
    knowing_child().save(child)
    out = tmp_path / "run"
    assert main(["demo", "--cups", "3", "--seed", str(SEED), "--source", "ground_truth", "--child", str(child),
                 "--out", str(out)]) == 0
    assert (out / "fig3_attention.png").exists()
    said = capsys.readouterr().out
    line = next(x for x in said.splitlines() if x.startswith("the words the child knows steered its attention"))
    assert all(f"{c} " in line for c in CUPS)  # seconds of cue >= 0.5 on each named cup
    fig = drawn["fig3_attention.png"]
    panels = [ax for ax in fig.axes if ax.get_title(loc="left")]
    cues = {}
    for ax in panels:
        for line in ax.get_lines():
            if line.get_label().startswith("word cue"):
                assert line.get_linestyle() == "--"
                cues[ax.get_title(loc="left").split(":")[0]] = np.asarray(line.get_ydata())
    assert set(cues) == set(CUPS)  # the three cups held the focus longest; each was named
    for cup, y in cues.items():
        assert y.max() == pytest.approx(1.0)
    shaded = [p for ax in panels for p in ax.patches if p.get_label() == "words heard"]
    assert len(shaded) == len(panels)
    assert "words heard" in [t.get_text() for leg in fig.legends for t in leg.get_texts()]
