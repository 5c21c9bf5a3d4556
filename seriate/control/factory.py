"""``make_solver``: the one place that maps a solver name to a :class:`KinematicSolver`.

"dls" is the damped least-squares step (``dls.py``); "qp" the QP controller (``qp.py``). Both
take ``(robot, controlled_joints, hand_frame=..., eye_frames=..., config=...)``, so motion
primitives and demonstrations do not care which one runs.
"""

from __future__ import annotations

import importlib
from typing import Sequence

from ..errors import ConfigError
from .base import KinematicSolver
from .config import ControlConfig
from .robot_model import RobotModel

SOLVERS = {"dls": ("seriate.control.dls", "DLSSolver"), "qp": ("seriate.control.qp", "QPController")}


def make_solver(
    name: str,
    robot: RobotModel,
    controlled_joints: Sequence[str],
    hand_frame: str | None = None,
    eye_frames: str | Sequence[str] = (),
    config: ControlConfig | None = None,
) -> KinematicSolver:
    """A solver ``name`` ("dls" or "qp") for ``robot`` moving ``controlled_joints``."""
    if name not in SOLVERS:
        raise ConfigError(f"unknown kinematic solver {name!r}: allowed {', '.join(sorted(SOLVERS))}")
    module, cls = SOLVERS[name]
    try:
        mod = importlib.import_module(module)
    except ModuleNotFoundError as exc:
        if exc.name == module:
            raise ConfigError(f"kinematic solver {name!r} is not available in this version") from None
        raise
    return getattr(mod, cls)(
        robot, controlled_joints, hand_frame=hand_frame, eye_frames=eye_frames, config=config
    )
