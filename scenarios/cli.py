"""The `ppbr-sim` command line: a thin dispatcher over `scenarios.commands`."""

from __future__ import annotations

import argparse
import importlib
import sys
from collections.abc import Sequence

from scenarios.commands.parsing import CliError

# Order is the order shown in --help.
COMMAND_MODULES: tuple[str, ...] = (
    "run",
    "analyze",
    "posterior",
    "figures",
    "sweep",
    "place",
    "bench",
)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="ppbr-sim",
        description=(
            "Pragmatic-Pedagogic Best Response (PPBR) in a MuJoCo block world: a robot arm "
            "builds a block structure with a simulated human whose goal it must infer."
        ),
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for name in COMMAND_MODULES:
        try:
            module = importlib.import_module(f"scenarios.commands.{name}")
        except ModuleNotFoundError as exc:
            if exc.name == f"scenarios.commands.{name}":
                continue  # command not built yet
            raise
        module.register(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except CliError as exc:
        print(f"ppbr-sim {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
