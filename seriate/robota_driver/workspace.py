"""From motor targets on the table to hand waypoints in the Robota arm's reachable box.

Motor targets (``motor_targets.json``, written by ``seriate demo``; docs/demo_log.md) are moves
``{"action": "carry", "target": "cup1", "target_xyz": [x, y, z], "recipient": "cup2",
"recipient_xyz": [x, y, z], ...}`` in the world frame [m]. The arm is far smaller than the
table, so an affine map, axis by axis, sends the cups' area of the table (``layout.cups_area``,
and heights from the table top up to ``world_z_span`` above it) onto the box the arm's hand
reaches well (``PlayConfig.arm_*``, base frame of urdf/robota_arm.urdf)::

    p_arm[i] = arm_min[i] + (p_world[i] - world_min[i]) * (arm_max[i] - arm_min[i]) / (world_max[i] - world_min[i])

clipped into the arm's box. World +X (from the caretaker towards the child) goes to the arm's
+X (forward), world +Y to the arm's +Y (the doll's left), +Z to +Z: the doll sits in the
caretaker's place. A carry becomes six waypoints: over the target (``lift``), at it (``touch``),
over it, over the recipient, at it, over it.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import DataFileError
from ..world.config import WorldConfig
from ..world.layout import cups_area
from .config import PlayConfig

MOTOR_TARGETS_FILE = "motor_targets.json"


@dataclass(frozen=True)
class WorkspaceMap:
    world_min: np.ndarray  # (3,) [m] world frame
    world_max: np.ndarray  # (3,) [m]
    arm_min: np.ndarray  # (3,) [m] arm base frame
    arm_max: np.ndarray  # (3,) [m]

    @classmethod
    def from_config(cls, world: WorldConfig, play: PlayConfig) -> "WorkspaceMap":
        x0, x1, y0, y1 = cups_area(world)
        z0 = world.table_height
        return cls(
            world_min=np.array([x0, y0, z0]), world_max=np.array([x1, y1, z0 + play.world_z_span]),
            arm_min=np.array([play.arm_x_min, play.arm_y_min, play.arm_z_min]),
            arm_max=np.array([play.arm_x_max, play.arm_y_max, play.arm_z_max]),
        )

    def __call__(self, p_world) -> np.ndarray:
        """The arm-frame point [m] for world point ``p_world`` [m] (clipped into the arm's box)."""
        s = (self.arm_max - self.arm_min) / (self.world_max - self.world_min)
        p = self.arm_min + (np.asarray(p_world, dtype=float) - self.world_min) * s
        return np.clip(p, self.arm_min, self.arm_max)

    def to_dict(self) -> dict:
        return {k: getattr(self, k).tolist() for k in ("world_min", "world_max", "arm_min", "arm_max")}


@dataclass(frozen=True)
class Waypoint:
    move: int  # index of the move in the motor targets
    label: str  # for example "over cup1"
    world: np.ndarray  # (3,) [m]
    arm: np.ndarray  # (3,) [m] hand target in the arm's base frame


def load_motor_targets(path: str | Path) -> list[dict]:
    """Read and check ``motor_targets.json`` (a list of moves, or ``{"moves": [...]}``)."""
    p = Path(path)
    try:
        data = json.loads(p.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise DataFileError(f"motor targets file {str(p)!r} does not exist") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise DataFileError(f"cannot read motor targets {str(p)!r}: {exc}") from None
    except json.JSONDecodeError as exc:
        raise DataFileError(f"motor targets {str(p)!r} are not valid JSON (line {exc.lineno}: {exc.msg})") from None
    moves = data.get("moves") if isinstance(data, dict) else data
    if not isinstance(moves, list):
        raise DataFileError(f"motor targets {str(p)!r}: expected a list of moves")
    for i, m in enumerate(moves):
        if not isinstance(m, dict) or m.get("action") != "carry":
            raise DataFileError(f"motor targets {str(p)!r}: move {i} is not a {{'action': 'carry', ...}} object")
        for key in ("target_xyz", "recipient_xyz"):
            v = m.get(key)
            ok = isinstance(v, list) and len(v) == 3 and all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in v)
            if not ok or not np.all(np.isfinite(np.array(v, dtype=float))):
                raise DataFileError(f"motor targets {str(p)!r}: move {i} needs {key} as three finite numbers [m], got {v!r}")
    return moves


def waypoints(moves: list[dict], wmap: WorkspaceMap, play: PlayConfig) -> list[Waypoint]:
    """Six hand waypoints per carry (see the module docstring), mapped into the arm's box."""
    out = []
    up, at = np.array([0.0, 0.0, play.lift]), np.array([0.0, 0.0, play.touch])
    for i, m in enumerate(moves):
        t, r = np.array(m["target_xyz"], dtype=float), np.array(m["recipient_xyz"], dtype=float)
        tn, rn = m.get("target", "target"), m.get("recipient", "recipient")
        for label, w in ((f"over {tn}", t + up), (f"at {tn}", t + at), (f"over {tn}", t + up),
                         (f"over {rn}", r + up), (f"at {rn}", r + at), (f"over {rn}", r + up)):
            out.append(Waypoint(i, label, w, wmap(w)))
    return out
