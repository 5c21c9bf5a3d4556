"""The one typed configuration of seriate: defaults in code, then a TOML file, then flags.

Example TOML (every key optional)::

    [world]
    n_cups = 3
    [demo]
    strategy = "pot"
    [model.assemblies]
    tau = 0.8
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping

from .configbase import load_toml, section, set_dotted, to_dict, update, validate
from .control.config import ControlConfig
from .imitation.config import ImitationConfig, RetrievalConfig
from .model.config import ModelConfig
from .robota_driver.config import RobotaConfig
from .speech.config import SpeechConfig
from .vision.config import CameraConfig
from .world.config import DemoConfig, WorldConfig
from .words.config import WordsConfig


@dataclass
class Config:
    world: WorldConfig = section(WorldConfig)
    demo: DemoConfig = section(DemoConfig)
    camera: CameraConfig = section(CameraConfig)
    model: ModelConfig = section(ModelConfig)
    control: ControlConfig = section(ControlConfig)
    robota: RobotaConfig = section(RobotaConfig)
    retrieval: RetrievalConfig = section(RetrievalConfig)
    imitation: ImitationConfig = section(ImitationConfig)
    speech: SpeechConfig = section(SpeechConfig)
    words: WordsConfig = section(WordsConfig)

    def to_dict(self) -> dict[str, Any]:
        return to_dict(self)


def load_config(
    path: str | Path | None = None, overrides: Mapping[str, Any] | None = None
) -> Config:
    """Defaults, updated from the TOML file at ``path``, then from ``{"a.b": value}`` overrides.

    Raises :class:`~seriate.errors.ConfigError` naming the field and its allowed range.
    """
    cfg = Config()
    if path is not None:
        cfg = update(cfg, load_toml(path))
    for dotted, value in (overrides or {}).items():
        if value is not None:
            cfg = set_dotted(cfg, dotted, value)
    validate(cfg)
    return cfg
