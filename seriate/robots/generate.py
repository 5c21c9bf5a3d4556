"""Every generated robot and cup description, by file name relative to the URDF folder."""

from __future__ import annotations

from pathlib import Path

from .cups import N_CUP_SIZES, cup_urdf
from .humanoid import caretaker_urdf, child_urdf
from .robota import robota_urdf

CARETAKER_FILE = "humanoid_caretaker.urdf"
CHILD_FILE = "humanoid_child.urdf"
ROBOTA_FILE = "robota_arm.urdf"


def cup_file(k: int) -> str:
    """Path of cup ``k``'s URDF relative to the URDF folder."""
    return f"cups/cup{k}.urdf"


def all_urdfs() -> dict[str, str]:
    """{relative path: URDF text} of every file the generator writes, in a fixed order."""
    files = {CARETAKER_FILE: caretaker_urdf(), CHILD_FILE: child_urdf(), ROBOTA_FILE: robota_urdf()}
    for k in range(N_CUP_SIZES):
        files[cup_file(k)] = cup_urdf(k)
    return files


def write_all(out_dir: str | Path) -> list[Path]:
    """Write every URDF under ``out_dir`` (byte-identical on every run); returns the paths."""
    out = Path(out_dir)
    written = []
    for rel, text in all_urdfs().items():
        path = out / rel
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_bytes(text.encode("utf-8"))
        written.append(path)
    return written
