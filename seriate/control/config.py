"""Configuration of the kinematic controller (owner: control)."""

from __future__ import annotations

from dataclasses import dataclass

from ..configbase import param


@dataclass
class ControlConfig:
    solver: str = param("dls", choices=("dls", "qp"), doc="kinematic solver behind the motion primitives")
    qp_backend: str = param("osqp", choices=("osqp", "daqp", "proxqp"), doc="QP solver used by the qp controller")
    damping: float = param(1e-3, lo=0.0, hi=10.0, doc="Levenberg-Marquardt damping weight")
