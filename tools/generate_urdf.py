#!/usr/bin/env python3
"""Regenerate every robot and cup URDF (deterministic: byte-identical on re-run).

    python tools/generate_urdf.py            # writes into <repo>/urdf/
    python tools/generate_urdf.py --out DIR  # writes into DIR
    python tools/generate_urdf.py --check    # exit 1 if urdf/ differs from the generator
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO))

from seriate.robots import all_urdfs, write_all  # noqa: E402


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=REPO / "urdf",
                    help="output folder (default: urdf/)")
    ap.add_argument("--check", action="store_true", help="compare instead of writing")
    args = ap.parse_args(argv)
    if args.check:
        stale = [rel for rel, text in all_urdfs().items()
                 if not (args.out / rel).is_file() or (args.out / rel).read_text("utf-8") != text]
        for rel in stale:
            print(f"out of date: {args.out / rel}")
        return 1 if stale else 0
    for path in write_all(args.out):
        print(path)
    return 0


if __name__ == "__main__":
    sys.exit(main())
