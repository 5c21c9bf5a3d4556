"""Parameters of the word learner and of the Yu & Smith (2007) procedure (owner: words).

The learner's parameters are the child's defaults: the same child that watches the cup task. Its
memory decay is not a parameter of its own: the word units decay as the cell assemblies do, with
the model's mnemonic parameter (``ModelConfig.assemblies.tau``, read by :func:`memory_tau`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..configbase import param, validate
from ..errors import ConfigError

FRAME_RATE_OF_TAU = 30.0  # [Hz] the tick of ModelConfig's per-tick tau values (camera.fps default)


@dataclass
class WordsConfig:
    """The learner (sections 3, 5.3.2, 8): word units, associations, bootstrapping."""

    eta: float = param(
        0.035, lo=0.0, lo_open=True, hi=100.0, unit="1/s",
        doc="learning rate of the word-referent associations, per second of co-activity",
    )
    word_duration: float = param(
        0.6, lo=0.01, hi=5.0, unit="s", doc="how long a heard word form drives its word unit",
    )
    memory_time: float = param(
        0.0, lo=0.0, hi=600.0, unit="s",
        doc="time constant of the word units' memory; 0: the model's CA decay (model.assemblies.tau)",
    )
    alignment: bool = param(
        True, doc="the attended object's credit is shared among the active words by how well each already "
                  "names it (Fazly et al. 2010's alignment; false: eq. 11 as written)",
    )
    alignment_prior: float = param(
        0.05, lo=0.0, lo_open=True, hi=100.0,
        doc="lambda: the association every word is given with every object unit when its referents are "
            "compared (p(l|w) = (A_wl + lambda) / (sum_l A_wl + n lambda)); large: no competition",
    )
    recall_threshold: float = param(
        0.064, lo=0.0, hi=1.0,
        doc="a heard word cues an object's attention (V^T, eq. 5) only where its response exceeds this (eq. 15's H)",
    )


@dataclass
class YuSmithConfig:
    """The procedure of Yu & Smith (2007) as this experiment runs it."""

    pairs: int = param(18, lo=2, hi=200, doc="word-object pairs")
    repetitions: int = param(6, lo=1, hi=100, doc="presentations of each word during training")
    seconds_per_word: float = param(
        3.0, lo=0.1, hi=60.0, unit="s",
        doc="training time per word of a trial (a 2x2 trial lasts 6 s, a 4x4 one 12 s: ~5.4 min in every condition)",
    )
    test_time: float = param(2.0, lo=0.1, hi=60.0, unit="s", doc="duration of a test display")
    fps: float = param(30.0, lo=1.0, hi=240.0, unit="Hz", doc="ticks per second (the camera's frame rate)")

    def check(self) -> None:
        if self.fps * self.seconds_per_word < 2:
            raise ConfigError("yu_smith.seconds_per_word must span at least two ticks at yu_smith.fps")


def memory_tau(model_cfg, words_cfg: WordsConfig, dt: float) -> float:
    """Per-tick decay of a word unit for ticks of ``dt`` [s] (eq. 14's tau_ii, in seconds).

    ``words.memory_time`` > 0 sets the time constant; else the model's cell-assembly decay:
    ``model.assemblies`` in seconds if the model has it (``memory_time`` / ``tau_time``), else
    its per-tick ``tau`` on the model's tick (``assemblies.tick`` if the model has one, else the
    camera's 1/30 s), T = -tick / ln tau (3.3 s for tau = 0.99 per 1/30 s).
    """
    validate(words_cfg, prefix="words.")
    T = words_cfg.memory_time
    if T <= 0:
        asm = model_cfg.assemblies
        for name in ("memory_time", "tau_time", "tau_seconds"):
            if isinstance(getattr(asm, name, None), (int, float)) and getattr(asm, name) > 0:
                T = float(getattr(asm, name))
                break
        else:  # per-tick tau on the model's tick (assemblies.tick when it has one, else 1/30 s)
            tau, tick = float(asm.tau), float(getattr(asm, "tick", 1.0 / FRAME_RATE_OF_TAU))
            T = -tick / math.log(tau) if 0 < tau < 1 else 0.0
    return math.exp(-dt / T) if T > 0 else 0.0


def memory_seconds(model_cfg, words_cfg: WordsConfig) -> float:
    """The word units' memory time constant [s] (for reports)."""
    tau = memory_tau(model_cfg, words_cfg, 1.0 / FRAME_RATE_OF_TAU)
    return -1.0 / (FRAME_RATE_OF_TAU * math.log(tau)) if 0 < tau < 1 else 0.0
