"""Import pybullet without its C-level banner ("pybullet build time ...") on stderr.

The command line imports pybullet through this before anything else, so that an error the user
caused stays one line whichever module imports pybullet next.
"""

from __future__ import annotations

import os
import sys


def quiet_import_pybullet() -> None:
    if "pybullet" in sys.modules:
        return
    sys.stderr.flush()
    saved, devnull = os.dup(2), os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(devnull, 2)
        import pybullet  # noqa: F401
    except ImportError:
        pass  # the module that needs it reports the missing dependency
    finally:
        os.dup2(saved, 2)
        os.close(saved)
        os.close(devnull)
