"""Whether PyBullet's GUI can open on this machine's display ($DISPLAY).

Without a working X display ``p.connect(p.GUI)`` ends the calling process (no exception, exit 1,
PyBullet's own "cannot connect to X server"), so the display is tried first in a child process.
"""

from __future__ import annotations

import os
import subprocess
import sys

# Opens the X display as PyBullet's GUI does (libX11, then GLX); its exit code says what failed.
_DISPLAY_PROBE = """
import ctypes, ctypes.util, sys
def lib(name, soname):
    try:
        return ctypes.CDLL(soname)
    except OSError:
        found = ctypes.util.find_library(name)
        return ctypes.CDLL(found) if found else None
x11 = lib("X11", "libX11.so.6")
if x11 is None:
    sys.exit(3)
x11.XOpenDisplay.restype = ctypes.c_void_p
x11.XOpenDisplay.argtypes = [ctypes.c_char_p]
d = x11.XOpenDisplay(None)
if not d:
    sys.exit(4)
gl = lib("GL", "libGL.so.1")
if gl is None:
    sys.exit(5)
gl.glXQueryExtension.argtypes = [ctypes.c_void_p, ctypes.c_void_p, ctypes.c_void_p]
if not gl.glXQueryExtension(d, None, None):
    sys.exit(6)
"""
_DISPLAY_FAILURES = {3: "libX11 is not installed", 4: "cannot connect to the X server",
                     5: "libGL is not installed", 6: "the X server has no GLX"}


def display_problem(timeout: float = 10.0) -> str | None:
    """Why PyBullet's GUI cannot open on ``$DISPLAY`` (None: it can).

    Tried in a child process: without a working display, ``p.connect(p.GUI)`` ends the process
    that calls it (no exception), and a remote display that does not answer would hang it.
    """
    display = os.environ.get("DISPLAY")
    if not display:
        return "DISPLAY is not set"
    try:
        r = subprocess.run([sys.executable, "-I", "-c", _DISPLAY_PROBE], capture_output=True, timeout=timeout)
    except subprocess.TimeoutExpired:
        return f"the X server at DISPLAY={display} does not answer"
    if r.returncode == 0:
        return None
    return f"{_DISPLAY_FAILURES.get(r.returncode, 'cannot open')} at DISPLAY={display}"
