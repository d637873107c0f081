"""``streetlib`` console entry point.

Each sub-command lives in its own module of this package and exposes
``add_parser(subparsers)``; the parser it registers carries ``func`` (called
with the parsed arguments, returns an exit code).
"""

from __future__ import annotations

import argparse
import importlib
import sys

from streetlib.errors import StreetlibError

#: sub-command modules, in the order ``streetlib --help`` lists them
COMMANDS = ("data", "train", "export", "synthesize", "extract", "stats", "design", "scene")


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="streetlib",
        description="Street layout design via conditional adversarial learning.",
    )
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for name in COMMANDS:
        importlib.import_module(f"streetlib.cli.{name}").add_parser(subparsers)
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except StreetlibError as error:
        print(f"streetlib: error: {error}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("streetlib: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
