"""The caretaker speaks (issue 16): grammar, narration timed with the demonstration, noise, and
the physics untouched by speech."""

from __future__ import annotations

import json
from types import SimpleNamespace

import numpy as np
import pytest

from seriate.config import load_config
from seriate.errors import ConfigError
from seriate.speech.config import SpeechConfig
from seriate.speech.grammar import (COLOUR, SIZE, CupView, DISTRACTOR_COLOURS, look_sentence, put_sentence,
                                    size_word)
from seriate.speech.narrator import Narrator, utterances_json

TABLE = [CupView("cup0", "red", 0), CupView("cup1", "yellow", 1), CupView("cup2", "green", 2),
         CupView("cup3", "blue", 3)]
R, Y, G, B = TABLE


def words(s: str) -> tuple[str, ...]:
    return tuple(s.split())


def test_size_words_are_relative_to_the_table():
    assert [size_word(c, TABLE) for c in TABLE] == ["small", "small", "big", "big"]
    three = TABLE[1:]  # without the red cup, yellow is the smallest and green the median
    assert [size_word(c, three) for c in three] == ["small", None, "big"]


def test_the_sentence_forms():
    assert look_sentence(R, TABLE) == words("look at the small red cup")
    assert look_sentence(G, TABLE[1:]) == words("look at the green cup")  # the median: no size word
    assert put_sentence([[R]], B, TABLE) == words("put the red cup in the blue cup")
    assert put_sentence([[R]], B, TABLE, SIZE) == words("put the smaller cup in the bigger cup")
    assert put_sentence([[R], [G]], B, TABLE) == words("put the red cup and the green cup in the blue cup")
    assert put_sentence([[Y, R]], B, TABLE, SIZE) == words("put the yellow cup with the red cup in it in the big cup")
    assert put_sentence([[G, Y, R]], B, TABLE, COLOUR) == words(
        "put the green cup with the yellow cup with the red cup in it in it in the blue cup")


def _fake_scene(n=4):
    cups = [SimpleNamespace(name=f"cup{k}", index=k, spec=SimpleNamespace(colour=c.colour)) for k, c in enumerate(TABLE[:n])]
    return SimpleNamespace(cups=cups, time=0.0)


def _narrate_gazes(cfg: SpeechConfig, seed: int):
    scene = _fake_scene()
    nar = Narrator(cfg, scene, SimpleNamespace(moves=[]), seed)
    for k in range(20):
        scene.time = 10.0 * k  # apart enough that no utterance waits for the one before
        nar.on_event("gaze", scene, cup=f"cup{k % 4}", rest=True)
    return nar.spoken


def test_utterances_follow_their_events_without_noise():
    spoken = _narrate_gazes(SpeechConfig(), 0)
    assert len(spoken) == 20
    assert [s.utterance.t for s in spoken] == [s.event_t for s in spoken]  # 10 s apart: nothing queued
    assert {s.about for s in spoken} == {"look"}


def test_noise_is_seeded_and_shifts_and_adds_distractors():
    cfg = SpeechConfig(noise=0.5, shift=1.0)
    a, b, c = _narrate_gazes(cfg, 3), _narrate_gazes(cfg, 3), _narrate_gazes(cfg, 4)
    assert [s.to_event() for s in a] == [s.to_event() for s in b]
    assert [s.to_event() for s in a] != [s.to_event() for s in c]
    noise = [s for s in a if s.about == "noise"]
    assert noise and all(s.utterance.words[3] in DISTRACTOR_COLOURS for s in noise)
    shifts = [s.utterance.t - s.event_t for s in a if s.about == "look"]
    assert any(d < 0 for d in shifts) and any(d > 0 for d in shifts)
    assert all(abs(d) <= 1.0 + 1e-9 for d in shifts)


def test_speech_config_is_a_section():
    cfg = load_config(None, {"speech.noise": 0.2})
    assert cfg.speech.noise == 0.2 and cfg.to_dict()["speech"]["enabled"] is True
    with pytest.raises(ConfigError, match="speech.noise"):
        load_config(None, {"speech.noise": 1.5})


def _demo(speech: bool, strategy: str = "pairing", n: int = 2, seed: int = 5, pause: bool = False):
    from seriate.episode import Timings, demonstrate

    cfg = load_config(None, {"world.n_cups": n, "demo.strategy": strategy, "speech.enabled": speech,
                             "speech.pause": pause})
    return demonstrate(cfg, seed, Timings(), watch=False, keep_log=True)


def test_narration_without_pauses_leaves_the_physics_bit_identical(tmp_path):
    silent, spoken = _demo(False), _demo(True)
    a, b = silent.log.arrays(), spoken.log.arrays()
    assert a.keys() == b.keys()
    for k in a:
        assert a[k].shape == b[k].shape and a[k].tobytes() == b[k].tobytes(), k  # bit-identical, NaN too
    assert not silent.spoken
    said = [s.text() for s in spoken.spoken]
    # 2 cups: cup0 is small, cup1 big; the put sentence names them by colour or by comparison
    assert said[0] in ("put the red cup in the yellow cup", "put the smaller cup in the bigger cup")
    # "look at the small red cup" would have waited 4.2 s (> speech.max_wait) for the put sentence
    nar_unsaid = [u for u in spoken.spoken if u.about == "look" and u.move == 0]
    assert not nar_unsaid
    assert said[1:] == ["look at the big yellow cup"] and spoken.spoken[1].move == -1
    spoken.log.save(tmp_path)
    events = json.loads((tmp_path / "events.json").read_text())
    assert [e["t"] for e in events] == sorted(e["t"] for e in events)
    utt = [e for e in events if e["kind"] == "utterance"]
    assert [" ".join(e["words"]) for e in utt] == said
    grasp = next(e for e in events if e["kind"] == "grasp")
    assert utt[0]["t"] < grasp["t"]  # the caretaker names the cup as it reaches for it
    from seriate.words.child import Utterance
    assert utterances_json([Utterance(1.0, ("a", "b"))]) == [{"t": 1.0, "words": ["a", "b"]}]


def test_the_caretaker_waits_for_its_look_sentence_then_moves_and_says_the_put_sentence(tmp_path):
    """speech.pause (default): as its gaze turns to the cup it names it ("look at ...") with its arms
    still, and reaches for it only when the sentence has been said; the put sentence goes with the move."""
    silent, paused = _demo(False), _demo(True, pause=True)
    sp = paused.spoken
    assert [s.about for s in sp] == ["look", "put", "look"]
    look, put = sp[0].utterance, sp[1].utterance
    assert look.words[:2] == ("look", "at") and look.t == pytest.approx(sp[0].event_t)
    end = look.t + len(look.words) * 0.6
    assert put.t == pytest.approx(end)  # the move (and its sentence) starts when the look sentence ends
    arr = paused.log.arrays()
    t = arr["t"]
    during = (t > look.t + 0.05) & (t < end - 0.05)
    hands = arr["hand_pos"][during]
    assert np.abs(hands - hands[0]).max() < 2e-3  # [m] the arms still while it speaks
    assert paused.demo.duration > silent.demo.duration + (end - look.t)  # the pauses, at a move and at rest
    assert paused.demo.outcome.matches and silent.demo.outcome.matches


def test_a_child_carried_over_episodes_starts_each_with_its_word_units_at_rest(tmp_path):
    """Each episode has its own clock: the words heard at the end of one are not heard again at the
    start of the next (a child carried in memory learns as one saved and loaded between them)."""
    from seriate.episode import Timings, demonstrate
    from seriate.vision.stream import load_stream
    from seriate.words.child import Utterance, listen_and_watch

    cfg = load_config(None, {"world.n_cups": 2, "demo.strategy": "pairing", "camera.source": "ground_truth",
                             "speech.enabled": False})
    path = tmp_path / "features.npz"
    demonstrate(cfg, 5, Timings(), record_stream=str(path), watch=True)
    frames = load_stream(path)
    late = float(frames[-1].t) - 0.3  # a word heard just before the end
    child = listen_and_watch(frames, [Utterance(late, ("wug",))])
    A = child.A.copy()
    again = listen_and_watch(frames, [], child)  # a second, silent episode
    assert np.array_equal(again.A, A) and not again.V.any()
    # watching with words (the gaze-off measurement): no word heard is the observer as always
    from seriate.model.observer import observe
    from seriate.words.child import watch_with_words

    plain = observe(frames, cfg.model, record=False)
    quiet = watch_with_words(frames, [], child, cfg.model)
    assert quiet.demonstrated_steps() == plain.demonstrated_steps() and np.array_equal(quiet.W_P, plain.W_P)
    assert np.array_equal(child.A, A)  # it only listens


def test_a_narrated_recording_carries_its_utterances_and_the_child_listens(tmp_path):
    from seriate.episode import Timings, demonstrate
    from seriate.vision.stream import load_stream, read_meta
    from seriate.words.child import Utterance, listen_and_watch

    cfg = load_config(None, {"world.n_cups": 2, "demo.strategy": "pairing", "camera.source": "ground_truth"})
    path = tmp_path / "features.npz"
    w = demonstrate(cfg, 5, Timings(), record_stream=str(path), listen=True)
    meta = read_meta(path)["meta"]
    assert meta["utterances"] == utterances_json(sorted((s.utterance for s in w.spoken), key=lambda u: u.t))
    # the child of the episode heard the narration: every word form said while it watched
    frames = load_stream(path)
    heard_in_time = {x for s in w.spoken if s.utterance.t <= frames[-1].t for x in s.utterance.words}
    assert heard_in_time and heard_in_time <= set(w.lexicon.words)
    assert w.lexicon.A.max() > 0 and w.cups_seen[0] == ("cup0", "cup1") and w.cups_seen[1].shape == (2, 3, 3)
    # the same recording and utterances teach a new child the same associations (seriate words learn)
    again = listen_and_watch(frames, [Utterance(u["t"], tuple(u["words"])) for u in meta["utterances"]])
    assert set(again.words) == set(w.lexicon.words) and again.object_ids == w.lexicon.object_ids
    order = [again.words.index(x) for x in w.lexicon.words]  # words met at the same instant may swap
    assert np.allclose(again.A[:, order], w.lexicon.A, atol=2e-3)
