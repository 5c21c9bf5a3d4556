"""``seriate config``: print every setting with its value, allowed range and meaning.

With ``--config FILE`` the values are those the file gives (after validation), so the command
also checks a configuration file before a long run.
"""

from __future__ import annotations

HELP = "print every configuration setting with its value, allowed range and meaning"


def add_arguments(parser) -> None:
    parser.add_argument("--config", default=None, metavar="FILE", help="TOML configuration file to check and show")


def run(args) -> int:
    from ..config import load_config
    from ..configbase import describe

    cfg = load_config(args.config)
    print("\n".join(describe(cfg)))
    return 0
