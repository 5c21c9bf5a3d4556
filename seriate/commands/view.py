"""``seriate view RUN_FOLDER``: open a run folder's episode.rrd (``seriate demo --rerun``) in the
Rerun viewer; ``--web`` serves the web viewer on 127.0.0.1 for a machine without a display and
prints its address. The viewer's usage analytics are off (``seriate.recording.viewer``).
Without the viewer extra it says in one line how to install it (exit 2).
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys

HELP = "open a run folder's episode.rrd (seriate demo --rerun) in the Rerun viewer; --web for a browser"


def add_arguments(parser) -> None:
    parser.add_argument("folder", metavar="RUN_FOLDER", help="a run folder holding episode.rrd, or an .rrd file")
    parser.add_argument("--web", action="store_true",
                        help="serve the web viewer on 127.0.0.1 and print its address (no display needed)")
    parser.add_argument("--port", type=int, default=None, metavar="N",
                        help="the web viewer's HTTP port (default 9090; the data server uses 9876)")


def run(args) -> int:
    from ..errors import SeriateError
    from ..recording.viewer import (GRPC_PORT, WEB_PORT, analytics_off_env, find_recording, viewer_binary,
                                    viewer_command, web_address)

    port = WEB_PORT if args.port is None else args.port
    if not 1 <= port <= 65535 or port == GRPC_PORT:
        raise SeriateError(f"--port {port}: expected a port 1..65535 other than {GRPC_PORT} (the data server's)")
    recording = find_recording(args.folder)
    binary = viewer_binary()
    if not args.web and sys.platform.startswith("linux") and not (
            os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
        raise SeriateError("no display (DISPLAY is not set): use 'seriate view --web "
                           f"{args.folder}' and open the address it prints in a browser")
    env, note = analytics_off_env(binary)
    if note:
        print(note)
    if args.web:
        print(f"seriate view: serving {recording} at {web_address(port)} (bound to 127.0.0.1; Ctrl-C stops it)")
    sys.stdout.flush()
    try:
        proc = subprocess.Popen(viewer_command(binary, recording, args.web, port), env=env)
    except OSError as exc:
        raise SeriateError(f"cannot start the Rerun viewer {binary}: {exc.strerror}") from None
    def stop(signum, frame):  # a TERM (a service manager, kill) stops the viewer too
        raise KeyboardInterrupt

    previous = signal.signal(signal.SIGTERM, stop)
    try:
        return proc.wait()
    except KeyboardInterrupt:
        proc.terminate()
        try:
            proc.wait(timeout=5)
        except subprocess.TimeoutExpired:
            proc.kill()
        return 130
    finally:
        signal.signal(signal.SIGTERM, previous)
