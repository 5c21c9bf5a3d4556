"""Where a command writes (``--out``): checked before the work starts, so a bad path costs nothing.

A file or folder the command would write cannot be made under a path one of whose parents is a
file, nor where the nearest existing folder is not writable; a run folder cannot be a file.
"""

from __future__ import annotations

import os
from pathlib import Path

from .errors import DataFileError


def _check_parents(path: Path, what: str, itself: bool = False) -> None:
    """The nearest existing folder above ``path`` (or ``path`` itself) is a writable folder."""
    above = path.absolute().parents
    for parent in ((path.absolute(), *above) if itself else above):
        if parent.exists():
            if not parent.is_dir():
                raise DataFileError(f"cannot write the {what} {str(path)!r}: {str(parent)!r} is a file, "
                                    "not a folder")
            if not os.access(parent, os.W_OK | os.X_OK):
                raise DataFileError(f"cannot write the {what} {str(path)!r}: folder {str(parent)!r} "
                                    "is not writable")
            return


def output_file(out: str | os.PathLike, default_name: str, suffix: str, what: str) -> Path:
    """The file ``--out`` names: ``out`` with ``suffix`` added when it has another, or
    ``out/default_name`` when ``out`` is a folder (an existing one, or a name ending in '/')."""
    text = os.fspath(out)
    path = Path(text)
    if path.is_dir() or text.endswith(os.sep):
        path = path / default_name
    elif path.suffix != suffix:
        path = path.with_name(path.name + suffix)
    if path.is_dir():
        raise DataFileError(f"cannot write the {what} {str(path)!r}: it is a folder")
    _check_parents(path, what)
    return path


def output_folder(out: str | os.PathLike, what: str) -> Path:
    """The folder ``--out`` names (made later, by the writer): not an existing file."""
    path = Path(out)
    if path.exists() and not path.is_dir():
        raise DataFileError(f"--out {str(path)!r} is an existing file, not a {what}: name a new "
                            f"or an existing folder")
    _check_parents(path, what, itself=True)
    return path
