"""Opening a recording in the Rerun viewer (``seriate view``), with its usage analytics off.

The viewer seriate starts runs with its own configuration directory
(``$XDG_CACHE_HOME/seriate/rerun``, default ``~/.cache/seriate/rerun``) in which ``rerun
analytics disable`` has been run, so that it never sends usage data, whatever the user's own
Rerun settings, and without changing them. (Rerun reads its analytics setting from
``$XDG_CONFIG_HOME/rerun/analytics.json`` on Linux; on macOS and Windows it ignores those
variables, so there seriate runs ``rerun analytics disable`` for the user and says so.)
The web viewer and its data server are bound to 127.0.0.1.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

from ..errors import SeriateError
from .rerun_log import INSTALL_HINT, RECORDING_FILE, RerunMissing

WEB_PORT = 9090  # the web viewer's HTTP port (Rerun's default)
GRPC_PORT = 9876  # the viewer's data server (Rerun's default)


def viewer_binary() -> Path:
    """The Rerun viewer executable that rerun-sdk ships (RerunMissing without the extra)."""
    try:
        import rerun_cli
    except ImportError:
        raise RerunMissing(INSTALL_HINT) from None
    here = Path(rerun_cli.__file__).parent
    exe = ".exe" if sys.platform.startswith("win") else ""
    candidates = [here / "Rerun.app" / "Contents" / "MacOS" / "Rerun", here / f"rerun{exe}"]
    for c in candidates:
        if c.exists():
            return c
    raise RerunMissing(f"the Rerun viewer is missing from {here} (reinstall it: {INSTALL_HINT.split(': ', 1)[1]})")


def config_home() -> Path:
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "seriate" / "rerun"


def analytics_off_env(binary: Path | None = None, run=subprocess.run) -> tuple[dict, str]:
    """The environment for a viewer process with usage analytics off, and a note for the user
    ("" when nothing of theirs was touched)."""
    binary = binary or viewer_binary()
    env = dict(os.environ)
    home = config_home()
    note = ""
    if sys.platform.startswith("linux"):
        env["XDG_CONFIG_HOME"] = str(home / "config")
        env["XDG_DATA_HOME"] = str(home / "data")
    else:
        note = "seriate view: turned Rerun's usage analytics off for this user (rerun analytics disable)"
    cfg = Path(env.get("XDG_CONFIG_HOME", "")) / "rerun" / "analytics.json"
    if not (sys.platform.startswith("linux") and _disabled(cfg)):
        try:
            home.mkdir(parents=True, exist_ok=True)
            run([str(binary), "analytics", "disable"], env=env, stdout=subprocess.DEVNULL,
                stderr=subprocess.DEVNULL, check=True, timeout=60)
        except (OSError, subprocess.SubprocessError) as exc:
            raise SeriateError(f"cannot turn the viewer's usage analytics off ({exc}); not starting it") from None
        if sys.platform.startswith("linux") and not _disabled(cfg):
            raise SeriateError(f"the viewer's usage analytics are not off in {cfg}; not starting it")
    return env, note


def _disabled(cfg: Path) -> bool:
    import json

    try:
        return json.loads(cfg.read_text()).get("analytics_enabled") is False
    except (OSError, ValueError, AttributeError):
        return False


def find_recording(target: str | Path) -> Path:
    """``target`` is a run folder holding episode.rrd, or an .rrd file. An experiment's folder
    (``seriate experiment --figures --rerun``: one per episode folder) is refused naming them."""
    p = Path(target)
    if p.is_dir():
        p = p / RECORDING_FILE
        if not p.is_file():
            inner = sorted(q.parent.name for q in Path(target).glob(f"*/{RECORDING_FILE}"))
            if inner:
                more = f" (and {len(inner) - 3} more)" if len(inner) > 3 else ""
                raise SeriateError(f"no {RECORDING_FILE} in {str(target)!r}, but in its episode folders "
                                   f"{', '.join(inner[:3])}{more}: seriate view {Path(target) / inner[0]}")
            raise SeriateError(f"no {RECORDING_FILE} in {str(target)!r}: record one with "
                               f"'seriate demo --rerun --out {target}'")
        return p
    if p.is_file() and p.suffix == ".rrd":
        return p
    raise SeriateError(f"{str(target)!r} is neither a run folder nor an .rrd file")


def viewer_command(binary: Path, recording: Path, web: bool, port: int = WEB_PORT,
                   grpc_port: int = GRPC_PORT) -> list[str]:
    cmd = [str(binary)]
    if web:
        cmd += ["--web-viewer", "--bind", "127.0.0.1", "--web-viewer-port", str(port), "--port", str(grpc_port)]
    return cmd + [str(recording)]


def web_address(port: int = WEB_PORT, grpc_port: int = GRPC_PORT) -> str:
    return f"http://127.0.0.1:{port}/?url=rerun%2Bhttp%3A%2F%2F127.0.0.1%3A{grpc_port}%2Fproxy"
