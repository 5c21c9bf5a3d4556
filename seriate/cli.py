"""The ``seriate`` command line. Each subcommand lives in its own module, imported on use.

A subcommand module defines ``HELP`` (one line), ``add_arguments(parser)`` and
``run(args) -> int``. Errors the user can act on (:class:`~seriate.errors.SeriateError`) are
printed on one line and exit with code 2.
"""

from __future__ import annotations

import argparse
import importlib
import os
import select
import signal
import sys

# name -> module; one line each, so that adding a subcommand touches one line here.
SUBCOMMANDS: dict[str, str] = {
    "demo": "seriate.commands.demo",
    "experiment": "seriate.commands.experiment",
    "run": "seriate.commands.run",
    "robota-emulator": "seriate.robota_driver.emulator_cli",
    "record": "seriate.vision.record",
    "config": "seriate.commands.config",
    "sweep": "seriate.commands.sweep",
    "words": "seriate.commands.words",
    "view": "seriate.commands.view",
    "instruct": "seriate.commands.instruct",
}


class _Parser(argparse.ArgumentParser):
    def error(self, message: str):  # argparse's own errors: one line, exit code 2
        self.exit(2, f"{self.prog}: error: {message}\n")


def build_parser() -> argparse.ArgumentParser:
    from .quiet import quiet_import_pybullet

    quiet_import_pybullet()
    parser = _Parser(
        prog="seriate",
        description="seriate: a child robot watches a caretaker nest cups, learns cell assemblies"
        " and imitates (Marian & Billard). Run 'seriate COMMAND --help' for a command's options.",
    )
    from . import __version__

    parser.add_argument("--version", action="version", version=f"seriate {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    for name, modname in SUBCOMMANDS.items():
        try:
            mod = importlib.import_module(modname)
        except ModuleNotFoundError as exc:
            if exc.name and modname.startswith(exc.name):
                continue  # subcommand not built yet in this version
            raise
        p = sub.add_parser(name, help=mod.HELP, description=mod.HELP)
        mod.add_arguments(p)
        p.set_defaults(_run=mod.run)
    return parser


def main(argv: list[str] | None = None) -> int:
    from .errors import SeriateError

    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "_run", None):
        parser.print_help()
        return 2
    try:
        code = int(args._run(args) or 0)
        sys.stdout.flush()  # a closed stdout shows here, not at exit
        return code
    except SeriateError as exc:
        print(f"seriate {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"seriate {args.command}: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        if not _stdout_closed():
            raise
        # the reader of stdout has gone (``seriate config | head -3``): stop silently, as the Unix
        # tools do when SIGPIPE ends them (the shell shows 128 + 13); what is still buffered goes
        # to /dev/null, so that nothing fails again at exit
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 128 + signal.SIGPIPE


def _stdout_closed() -> bool:
    """Whether stdout is a pipe (or socket) whose reading end is closed."""
    try:
        poll = select.poll()
        poll.register(sys.stdout.fileno(), select.POLLOUT)
        return any(ev & select.POLLERR for _, ev in poll.poll(0))
    except (OSError, ValueError, AttributeError):  # no fd (stdout replaced) or no poll()
        return False


if __name__ == "__main__":
    sys.exit(main())
