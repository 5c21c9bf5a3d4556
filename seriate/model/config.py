"""Parameters of the neural model, named as in the paper (owner: model)."""

from __future__ import annotations

from dataclasses import dataclass

from ..configbase import param, section


@dataclass
class AttentionConfig:
    tau_inhibition: float = param(0.9, lo=0.0, hi=1.0, hi_open=True, doc="tau_ii of inhibitory units, eq. 7")


@dataclass
class AssemblyConfig:
    eta: float = param(0.001, lo=0.0, lo_open=True, hi=1.0, doc="learning rate of precedence links (sec. 5.4)")
    tau: float = param(0.9, lo=0.0, hi=1.0, hi_open=True, doc="memory decay tau_ii of cell assemblies, eq. 14")
    theta_s: float = param(0.8, lo=0.0, hi=1.0, doc="feature satisfaction threshold, eq. 15")


@dataclass
class ModelConfig:
    attention: AttentionConfig = section(AttentionConfig)
    assemblies: AssemblyConfig = section(AssemblyConfig)
