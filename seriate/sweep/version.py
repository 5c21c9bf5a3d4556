"""The code version that shapes an episode: a hash of the package's simulation and model source.

Part of every episode's key (a changed model, world or controller reruns the episodes it may
change); the command line, the sweep driver and the docs do not shape an episode and are left
out, so fixing a help text does not invalidate a study. The robot and cup descriptions (URDF)
are included.
"""

from __future__ import annotations

import hashlib
from functools import lru_cache
from pathlib import Path

PACKAGE = Path(__file__).resolve().parent.parent
# folders and files of the package that do not shape an episode
_OUTSIDE = {"commands", "sweep", "cli.py", "__main__.py", "robota_driver"}


def _files() -> list[tuple[str, Path]]:
    """(name, path) of every file that shapes an episode, sorted by name."""
    from ..paths import urdf_dir

    out = [(p.relative_to(PACKAGE).as_posix(), p) for p in PACKAGE.rglob("*.py")
           if p.relative_to(PACKAGE).parts[0] not in _OUTSIDE]
    u = urdf_dir()
    if u.is_dir():
        out += [("urdf/" + p.relative_to(u).as_posix(), p) for p in u.rglob("*")
                if p.is_file() and p.suffix in (".urdf", ".obj", ".stl", ".xml")]
    return sorted(out)


@lru_cache(maxsize=1)
def code_version() -> str:
    """16 hex digits of the SHA-256 over the relative names and contents of the files above."""
    from .. import __version__

    h = hashlib.sha256(__version__.encode())
    for rel, p in _files():
        h.update(rel.encode() + b"\0")
        h.update(p.read_bytes())
    return h.hexdigest()[:16]
