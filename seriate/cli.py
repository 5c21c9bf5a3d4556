"""The ``seriate`` command line. Each subcommand lives in its own module, imported on use.

A subcommand module defines ``HELP`` (one line), ``add_arguments(parser)`` and
``run(args) -> int``. Errors the user can act on (:class:`~seriate.errors.SeriateError`) are
printed on one line and exit with code 2.
"""

from __future__ import annotations

import argparse
import importlib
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
        return int(args._run(args) or 0)
    except SeriateError as exc:
        print(f"seriate {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"seriate {args.command}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
