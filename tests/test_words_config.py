"""The word learner's settings are the [words] section of the one configuration: `seriate config`
lists them, a TOML file sets them (validated like the others), and the words commands read them."""

from __future__ import annotations

import json

import numpy as np
import pytest

from seriate.cli import main
from seriate.config import load_config
from seriate.errors import ConfigError
from seriate.words.config import WordsConfig
from seriate.words.learner import WordLearner
from seriate.words.stimuli import at_time, ground_truth_display, novel_objects


def test_the_words_section_is_part_of_the_configuration(tmp_path, capsys):
    assert load_config().words == WordsConfig()
    f = tmp_path / "c.toml"
    f.write_text("[words]\neta = 0.07\nrecall_threshold = 0.1\n")
    cfg = load_config(f)
    assert (cfg.words.eta, cfg.words.recall_threshold, cfg.words.word_duration) == (0.07, 0.1, 0.6)
    assert main(["config", "--config", str(f)]) == 0
    out = capsys.readouterr().out
    assert "words.eta = 0.07" in out and "words.recall_threshold = 0.1" in out and "words.memory_time = 0.0" in out
    with pytest.raises(ConfigError, match="words.eta"):
        load_config(overrides={"words.eta": 0.0})
    f.write_text("[words]\nrecall_threshold = 2.0\n")
    for argv in (["words", "yu-smith", "--out", str(tmp_path / "o")], ["words", "learn", "--stream", "x.npz",
                                                                         "--utterances", "u.json", "--child", "c.json"]):
        assert main([*argv, "--config", str(f)]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and "words.recall_threshold" in err[0]
    assert not (tmp_path / "o").exists()


def test_the_learn_command_learns_with_the_configured_rate(tmp_path, capsys):
    from seriate.vision.stream import save_stream

    objects = novel_objects(2, np.random.default_rng(4))
    frame = ground_truth_display(objects, [0], 0.0)
    stream = tmp_path / "features.npz"
    save_stream(stream, [at_time(frame, k / 30) for k in range(45)])
    utter = tmp_path / "u.json"
    utter.write_text(json.dumps([{"t": 0.1, "words": ["dax"]}]))
    fast = tmp_path / "fast.toml"
    fast.write_text("[words]\neta = 0.07\n")  # twice the default
    A = {}
    for name, extra in (("default", []), ("fast", ["--config", str(fast)])):
        child = tmp_path / f"{name}.json"
        assert main(["words", "learn", "--stream", str(stream), "--utterances", str(utter), "--child", str(child), *extra]) == 0
        A[name] = WordLearner.load(child, WordsConfig()).A[0, 0, 0]
    capsys.readouterr()
    assert A["default"] > 0 and A["fast"] == pytest.approx(2 * A["default"], rel=0.02)  # slow learning: ~linear in eta
