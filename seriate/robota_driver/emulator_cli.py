"""``seriate robota-emulator``: serve an emulated Robota arm on a pseudo-terminal until stopped."""

from __future__ import annotations

import argparse
import os
import signal
import sys

from ..configbase import validate
from ..errors import ConfigError
from .config import EmulatorConfig
from .emulator import RobotaEmulator
from .pty_server import PtyServer

HELP = "serve an emulated Robota arm on a pseudo-terminal (prints its device path)"


def device_id(text: str) -> int:
    """A 32-bit device id, decimal or 0x-hexadecimal."""
    value = int(text, 0)
    if not 0 <= value < 2**32:
        raise ValueError(text)
    return value


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--device-id", type=device_id, default=EmulatorConfig().device_id,
                        help="device id the emulator reports (default %(default)#010x, the shipped calibration's)")
    parser.add_argument("--watchdog", type=float, default=EmulatorConfig().watchdog_period,
                        help="watchdog period at power-up [s], 0 = off (default %(default)s)")
    parser.add_argument("--link", metavar="PATH", help="also make a symbolic link PATH to the device (removed on exit)")


def run(args: argparse.Namespace) -> int:
    cfg = EmulatorConfig(device_id=args.device_id, watchdog_period=args.watchdog)
    validate(cfg)
    server = PtyServer(RobotaEmulator(cfg))
    server.open()
    link = args.link
    if link:
        try:
            if os.path.islink(link):
                os.unlink(link)
            os.symlink(server.path, link)
        except OSError as exc:
            server.stop()
            raise ConfigError(f"cannot create the link {link!r}: {exc.strerror}") from None
    print(server.path, flush=True)
    print(f"Robota emulator (device id {cfg.device_id:#010x}) serving on {server.path}; Ctrl-C to stop",
          file=sys.stderr, flush=True)
    for signum in (signal.SIGTERM, signal.SIGHUP):  # stop cleanly: the link is removed
        signal.signal(signum, lambda *_: server.request_stop())
    try:
        server.serve_forever()
    except KeyboardInterrupt:
        pass
    finally:
        server.stop()
        if link and os.path.islink(link):
            os.unlink(link)
    return 0
