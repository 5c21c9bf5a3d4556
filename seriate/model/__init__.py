"""The neural model of sections 5.1-5.4: attention, object recognition, cell assemblies, precedence.

``observe(stream, cfg)`` runs it over FeatureFrames and returns the learned structure. Nothing
here imports the simulator or the camera: the model learns only from the frames.
"""

from .config import ModelConfig
from .observer import Observer, observe
from .structure import PAPER_KINDS, LearnedStructure
from .weights import SaliencyWeights, solve_weights

__all__ = ["LearnedStructure", "ModelConfig", "Observer", "PAPER_KINDS", "SaliencyWeights", "observe", "solve_weights"]
