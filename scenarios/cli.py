"""The `ppbr-sim` command line: a thin dispatcher over `scenarios.commands`."""

from __future__ import annotations

import argparse
import importlib
import signal
import sys
import threading
import warnings
from collections.abc import Sequence
from typing import NoReturn

from scenarios.parsing import CliError, check_seed, clip

PHYSICS_COMMANDS: frozenset[str] = frozenset({"run", "place"})
"""Commands whose numpy warnings stay warnings (see `main`)."""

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


class UsageError(Exception):
    """An argument argparse refused; printed as one line, exit 2, like every CliError."""

    def __init__(self, prog: str, message: str) -> None:
        super().__init__(message)
        self.prog = prog


class Parser(argparse.ArgumentParser):
    """argparse with one-line errors (no usage block) that quote input cut to ECHO_LIMIT;
    its sub-command parsers are of this class too."""

    def error(self, message: str) -> NoReturn:
        raise UsageError(self.prog, clip(message))


def build_parser() -> argparse.ArgumentParser:
    parser = Parser(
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


def _listen_to_interrupts() -> None:
    """Ctrl-C (SIGINT) stops a run or a sweep cleanly, even when the process started with
    SIGINT ignored, as a shell without job control starts its background commands: there a
    `kill -INT` would otherwise be lost and the run would play on."""
    if (threading.current_thread() is threading.main_thread()
            and signal.getsignal(signal.SIGINT) is signal.SIG_IGN):
        signal.signal(signal.SIGINT, signal.default_int_handler)


def main(argv: Sequence[str] | None = None) -> int:
    """Run one command; bad input is one line on stderr and exit 2, before any work starts.

    Floating-point trouble that numpy would only warn about (overflow, invalid, division by
    zero) is an error inside the game commands: a warning on stderr beside a result, or NaN in
    a JSON, would be worse than a clear failure (exit 1, one line). The physics commands keep
    numpy's warnings: there an episode's own status records what went wrong.
    """
    _listen_to_interrupts()
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except UsageError as exc:
        print(f"{exc.prog}: error: {exc}", file=sys.stderr)
        return 2
    try:
        check_seed(getattr(args, "seed", None))  # every command's --seed (run, place, sweep)
        with warnings.catch_warnings():
            if args.command not in PHYSICS_COMMANDS:
                warnings.simplefilter("error", RuntimeWarning)
            return int(args.func(args) or 0)
    except RuntimeWarning as exc:  # not the user's input: a bug, said in one line
        print(f"ppbr-sim {args.command}: error: numerical failure ({clip(str(exc))}); this is "
              "a bug: please report it with the command line", file=sys.stderr)
        return 1
    except CliError as exc:
        print(f"ppbr-sim {args.command}: error: {clip(str(exc))}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"ppbr-sim {args.command}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
