"""A seeded fuzzer of the command line: malformed scenario files and arguments, fed in-process
to the real entry point `scenarios.cli.main`, nothing mocked.

Every case states what it expects. Bad input (every `run`, `figures` and `place` case here,
which would otherwise start physics or write figures) must give exit 2 and exactly one line on
stderr, naming the problem with input echoed at most ~100 characters, and write nothing.
`analyze` and `posterior` cases mix good and bad values: exit 0 with strict JSON (no NaN, no
Infinity) or exit 2 as above. No case may raise (a traceback) or warn.

    python -m scenarios.fuzz --cases 5000 [--seed 0]   # prints the counts; exit 1 on failures
"""

from __future__ import annotations

import argparse
import contextlib
import io
import json
import os
import signal
import sys
import tempfile
import time
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from scenarios.fuzz_cases import Case, cases

LINE_LIMIT = 600
"""The longest error line a case accepts: prefix, field, choices and a cut echo."""
CASE_TIMEOUT_S = 20.0
"""Seconds a case may take: bad input is refused in milliseconds, so a case still running
after this has started real work (physics, figures) on input it should have refused."""


class CaseTimeout(BaseException):
    """Raised by the alarm in a case that runs too long (a BaseException, so that no
    `except Exception` in the code under test can swallow it)."""


@dataclass
class Tally:
    """Counts of a fuzz run, by command, and the failures (up to a few per kind)."""

    cases: int = 0
    by_kind: dict[str, int] = field(default_factory=dict)
    exit_codes: dict[int, int] = field(default_factory=dict)
    failures: list[str] = field(default_factory=list)


# ------------------------------------------------------------------ TOML without a writer


# ------------------------------------------------------------------ scenario mutations




# ------------------------------------------------------------------ running one case


def _strict_json(text: str) -> Any:
    def refuse(constant: str) -> Any:
        raise ValueError(f"non-strict JSON constant {constant}")

    return json.loads(text, parse_constant=refuse)


def _listing(folder: Path) -> dict[str, bytes | None]:
    found: dict[str, bytes | None] = {}
    for path in sorted(folder.rglob("*")):
        rel = str(path.relative_to(folder))
        found[rel] = None if path.is_dir() else path.read_bytes()
    return found


def _alarm(signum: int, frame: Any) -> None:
    raise CaseTimeout


def run_case(case: Case, workspace: Path, timeout_s: float = CASE_TIMEOUT_S) -> str | None:
    """Run one case in-process with `workspace` as the working folder; None if it behaved."""
    from scenarios.cli import main

    folder = Path(tempfile.mkdtemp(dir=workspace))
    for rel, content in case.files:
        path = folder / rel
        path.parent.mkdir(parents=True, exist_ok=True)
        if content is None:
            path.mkdir()
        else:
            path.write_bytes(content)
    argv = [a.replace("{dir}", str(folder)) for a in case.argv]
    before = _listing(folder)
    cwd_before = sorted(os.listdir(workspace))
    stdout, stderr = io.StringIO(), io.StringIO()
    where = f"{case.kind} {_short(case.argv)}"
    try:
        with (contextlib.redirect_stdout(stdout), contextlib.redirect_stderr(stderr),
              warnings.catch_warnings()):
            warnings.simplefilter("error")
            previous = signal.signal(signal.SIGALRM, _alarm)
            signal.setitimer(signal.ITIMER_REAL, timeout_s)
            try:
                code = main(argv)
            finally:
                signal.setitimer(signal.ITIMER_REAL, 0)
                signal.signal(signal.SIGALRM, previous)
    except CaseTimeout:
        return f"{where}: still working after {timeout_s:g} s: it started work on bad input"
    except SystemExit as exc:  # argparse's --help and friends only
        return f"{where}: SystemExit({exc.code})"
    except BaseException as exc:  # a traceback for the user
        return f"{where}: raised {type(exc).__name__}: {_short(str(exc))}"
    err = stderr.getvalue()
    if code == 0 and case.may_succeed:
        if err.strip():
            return f"{where}: exit 0 with stderr {_short(err)}"
        try:
            _strict_json(stdout.getvalue())
        except ValueError as exc:
            return f"{where}: exit 0 but not strict JSON: {_short(str(exc))}"
        return None
    if code != 2:
        return f"{where}: exit {code}, stderr {_short(err)}"
    lines = err.splitlines()
    if len(lines) != 1 or not lines[0].startswith("ppbr-sim") or ": error: " not in lines[0]:
        return f"{where}: stderr is not one error line: {_short(err)}"
    if len(lines[0]) > LINE_LIMIT or "x" * 120 in lines[0]:
        return f"{where}: error line too long ({len(lines[0])} chars)"
    if stdout.getvalue():
        return f"{where}: exit 2 but printed {_short(stdout.getvalue())}"
    if _listing(folder) != before or sorted(os.listdir(workspace)) != cwd_before:
        return f"{where}: bad input wrote files"
    return None


def _short(text: object, limit: int = 160) -> str:
    quoted = repr(text)
    return quoted if len(quoted) <= limit else quoted[: limit - 3] + "..."


def fuzz(
    n: int, seed: int = 0, workspace: Path | None = None, timeout_s: float = CASE_TIMEOUT_S
) -> Tally:
    """Run n cases (in a scratch working folder, so a default out/ would show) and count."""
    tally = Tally()
    with tempfile.TemporaryDirectory() as scratch:
        space = workspace or Path(scratch)
        old = os.getcwd()
        os.chdir(space)
        try:
            for case in cases(n, seed):
                tally.cases += 1
                tally.by_kind[case.kind] = tally.by_kind.get(case.kind, 0) + 1
                problem = run_case(case, space, timeout_s)
                if problem is not None:
                    tally.failures.append(problem)
        finally:
            os.chdir(old)
    return tally


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m scenarios.fuzz", description=__doc__)
    parser.add_argument("--cases", type=int, default=5000)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--case-timeout", type=float, default=CASE_TIMEOUT_S,
                        help=f"seconds a case may run (default {CASE_TIMEOUT_S:g})")
    args = parser.parse_args(argv)
    began = time.perf_counter()
    tally = fuzz(args.cases, args.seed, timeout_s=args.case_timeout)
    wall = time.perf_counter() - began
    print(f"{tally.cases} cases in {wall:.1f} s (seed {args.seed}): "
          + ", ".join(f"{k} {v}" for k, v in sorted(tally.by_kind.items())))
    print(f"failures: {len(tally.failures)} of {tally.cases}; by command: " + ", ".join(
        f"{k} {sum(f.startswith(k + ' ') for f in tally.failures)}"
        for k in sorted(tally.by_kind)))
    for failure in tally.failures[:40]:
        print(f"  {failure}")
    return 1 if tally.failures else 0


if __name__ == "__main__":
    sys.exit(main())
