"""`ppbr-sim bench`: timed benchmarks, reported as ratios against an in-run baseline."""

from __future__ import annotations

import argparse
import importlib
import json

from scenarios.parsing import CliError

SUITES: dict[str, str] = {
    "core": "Algorithm 1 against solving the oracle values of the same game",
    "blocks": "the n = 4 all-pairs analysis and a 1,000-episode symbolic sweep",
    "episode": "physical episode wall time with recording and video, against bare physics",
    "envs": "PettingZoo/Gymnasium environment steps per second, symbolic and physical",
    "sweep": "physical sweep episodes per wall second, 1 and 2 workers, process pool and Ray",
}


def register(sub: argparse._SubParsersAction) -> None:
    parser = sub.add_parser(
        "bench",
        help="run benchmarks (ratios against a baseline measured in the same run)",
        description="Run benchmark suites. "
        + " ".join(f"'{name}': {what}." for name, what in SUITES.items()),
    )
    parser.add_argument(
        "suites",
        nargs="*",
        metavar="SUITE",
        help=f"suites to run, from {', '.join(SUITES)} (default: core and blocks)",
    )
    parser.add_argument("--repeat", type=int, default=None, help="repetitions per timing")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.set_defaults(func=_run)


def _run(args: argparse.Namespace) -> int:
    names = args.suites or ["core", "blocks"]
    unknown = [n for n in names if n not in SUITES]
    if unknown:
        raise CliError(f"unknown suite {unknown[0]!r}; choose from {', '.join(SUITES)}")
    if args.repeat is not None and args.repeat < 1:
        raise CliError(f"--repeat must be at least 1, got {args.repeat}")
    results = {}
    for name in names:
        try:
            module = importlib.import_module(f"scenarios.benchmarks.{name}")
        except ModuleNotFoundError as exc:
            if exc.name == f"scenarios.benchmarks.{name}":
                raise CliError(f"benchmark suite {name!r} is not built yet") from exc
            raise
        results[name] = module.run(args)
    if args.json:
        print(json.dumps(results, indent=2))
    return 0
