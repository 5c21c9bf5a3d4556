"""Named developmental stages: points in the model's parameter space plus a retrieval model.

The paper (sections 3 and 7) accounts for the children's stages (Greenfield et al., 1972:
pairing -> pot -> subassembly; cup choice by proximity -> contiguity -> size) by the retrieval
model and by parameters of the neural model: joint attention, mnemonic capacity, the object
concept. A stage here sets only those (``docs/development.md`` says what each changes and where);
nothing names a strategy or a criterion.

- ``joint attention``: ``model.attention.joint_attention`` (share of the gaze-following weight
  w^T of eq. 4 the child uses) and ``model.attention.caretaker_gaze``;
- ``mnemonic capacity``: ``retrieval.theta_recall`` (a target state whose CA activity fell below
  it by the end of the demonstration is silent: it cannot be retrieved) and the retention
  ``retrieval.tau`` of retrieval activity (eq. 16);
- ``object concept``: ``model.recognition.object_concept`` (a structure is perceived and grasped
  as one object);
- the size concept of section 6.2 (``retrieval.size_concept``: whether a goal's feature
  constraints keep the cups' features, or only 'a cup into cups').

``apply_stage(config, name)`` returns the configuration with the stage's values set.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from .configbase import set_dotted, validate
from .errors import ConfigError


class StageError(ConfigError):
    """An unknown developmental stage."""


@dataclass(frozen=True)
class Stage:
    name: str
    retrieval_model: str  # "forward" | "callback" | "mcs"
    overrides: dict[str, object] = field(default_factory=dict)  # dotted field -> value
    why: str = ""


STAGES: dict[str, Stage] = {
    "12m": Stage(
        "12m", "forward",
        {
            "model.attention.joint_attention": 0.5,
            "model.recognition.object_concept": False,
            "retrieval.theta_recall": 0.01,
            "retrieval.size_concept": 0.0,
        },
        "about 12 months: retrieval is bottom-up (forward model, 7.1); gaze following is weaker than "
        "the constraints of 5.2 ask (joint attention 0.5: the caretaker's gaze still wins over static "
        "cups less often); only target states whose CA is still active at the end of the "
        "demonstration are retrievable (theta_recall = the assemblies' own activity threshold); a "
        "structure is not an object to it (Carey and Xu 2001: objects by place, not by features); "
        "no size concept.",
    ),
    "20m": Stage(
        "20m", "callback",
        {
            "model.attention.joint_attention": 0.8,
            "model.recognition.object_concept": False,
            "retrieval.theta_recall": 0.001,
            "retrieval.size_concept": 0.0,
        },
        "about 20 months: a hidden target state is called back from long-term memory and its "
        "predecessors with it (call-back model, 7.2); more of the demonstration survives "
        "(theta_recall ten times lower); the goal is 'a cup into the cups' of its target state "
        "(no size concept yet: the learned features of the cups do not bind the choice); a nest is "
        "still not an object it can move.",
    ),
    "30m": Stage(
        "30m", "mcs",
        {
            "model.attention.joint_attention": 1.0,
            "model.recognition.object_concept": True,
            "retrieval.theta_recall": 0.0,
            "retrieval.size_concept": 1.0,
        },
        "about 30 months: the whole sequence is simulated before acting (multiple constraint "
        "satisfaction, 7.3); full joint attention; target states are stored at a higher CA level "
        "(none is lost); a structure is one object (OR units over compound objects), so a nest can "
        "be moved as a unit; the goals keep the features of the cups they were learned on (the "
        "size concept of 6.2).",
    ),
}


def apply_stage(config, name: str):
    """``config`` with stage ``name``'s parameter values and retrieval model set (validated)."""
    if name not in STAGES:
        raise StageError(f"unknown stage {name!r}: allowed {', '.join(STAGES)}")
    st = STAGES[name]
    for dotted, value in st.overrides.items():
        config = set_dotted(config, dotted, value)
    config = set_dotted(config, "retrieval.model", st.retrieval_model)
    validate(config)
    return config


__all__ = ["STAGES", "Stage", "StageError", "apply_stage"]
