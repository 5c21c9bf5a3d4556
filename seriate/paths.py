"""Where the project's data files live: robot and cup descriptions, calibration files.

With an editable install (the README's quick start) they are read from the repository; with a
regular install from ``<prefix>/share/seriate``. ``SERIATE_URDF_DIR`` overrides the URDF folder.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

REPO_ROOT = Path(__file__).resolve().parent.parent


def _first_existing(*candidates: Path) -> Path:
    for c in candidates:
        if c.is_dir():
            return c
    return candidates[0]


def urdf_dir() -> Path:
    """Folder holding the generated URDFs (``humanoid_*.urdf``, ``robota_arm.urdf``, ``cups/``)."""
    env = os.environ.get("SERIATE_URDF_DIR")
    if env:
        return Path(env)
    return _first_existing(REPO_ROOT / "urdf", Path(sys.prefix) / "share" / "seriate" / "urdf")


def calibration_dir() -> Path:
    """Folder holding the Robota arm's calibration files."""
    return _first_existing(
        REPO_ROOT / "calibration", Path(sys.prefix) / "share" / "seriate" / "calibration"
    )
