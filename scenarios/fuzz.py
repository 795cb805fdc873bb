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
import math
import os
import random
import signal
import sys
import tempfile
import time
import warnings
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

LONG = "x" * 5000
"""A value far longer than any message should echo."""
LINE_LIMIT = 600
"""The longest error line a case accepts: prefix, field, choices and a cut echo."""
MODEL_KEYS = ("beta_h", "beta_r", "convention", "gamma")
CASE_TIMEOUT_S = 20.0
"""Seconds a case may take: bad input is refused in milliseconds, so a case still running
after this has started real work (physics, figures) on input it should have refused."""


class CaseTimeout(BaseException):
    """Raised by the alarm in a case that runs too long (a BaseException, so that no
    `except Exception` in the code under test can swallow it)."""

BASE: dict[str, Any] = {
    "name": "fuzz",
    "goals": ["T", "L"],
    "true_goal": "T",
    "prior": {"T": 0.2, "L": 0.8},
    "beta_h": math.inf,
    "beta_r": 1.0,
    "convention": "paper",
    "gamma": 1.0,
    "human": "h2",
    "robot": "ppbr",
    "robots": ["ioc", "ppbr"],
    "robot_options": {"prefer": ["up"]},
    "seed": 0,
    "anchor": {"x": 0.5, "y": 0.0, "yaw_deg": 0.0},
}
"""The corrigibility scenario: valid; each mutation below makes it invalid."""


@dataclass(frozen=True)
class Case:
    """One invocation: argv (with {dir} for the case's folder), the files to create first,
    and whether exit 0 is acceptable (else it must be exit 2)."""

    kind: str
    argv: tuple[str, ...]
    files: tuple[tuple[str, bytes | None], ...] = ()  # relative path -> bytes (None: folder)
    may_succeed: bool = False


@dataclass
class Tally:
    """Counts of a fuzz run, by command, and the failures (up to a few per kind)."""

    cases: int = 0
    by_kind: dict[str, int] = field(default_factory=dict)
    exit_codes: dict[int, int] = field(default_factory=dict)
    failures: list[str] = field(default_factory=list)


# ------------------------------------------------------------------ TOML without a writer


def toml_value(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if math.isnan(value):
            return "nan"
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
        return repr(value)
    if isinstance(value, str):
        return json.dumps(value)  # JSON's escapes are TOML basic-string escapes
    if isinstance(value, list):
        return "[" + ", ".join(toml_value(v) for v in value) + "]"
    if isinstance(value, dict):
        return "{" + ", ".join(f"{json.dumps(k)} = {toml_value(v)}" for k, v in value.items()) + "}"
    raise TypeError(f"no TOML for {type(value).__name__}")


def toml_text(raw: dict[str, Any]) -> str:
    return "".join(f"{json.dumps(k)} = {toml_value(v)}\n" for k, v in raw.items())


# ------------------------------------------------------------------ scenario mutations

Mutation = Callable[[random.Random, dict[str, Any]], Any]


def _set(key: str, *values: Any) -> Mutation:
    def mutate(rng: random.Random, raw: dict[str, Any]) -> dict[str, Any]:
        return raw | {key: rng.choice(values)}

    return mutate


def _drop(rng: random.Random, raw: dict[str, Any]) -> dict[str, Any]:
    key = rng.choice(["name", "goals", "true_goal", "prior", "human", "robot"])
    return {k: v for k, v in raw.items() if k != key}


def _unknown_field(rng: random.Random, raw: dict[str, Any]) -> dict[str, Any]:
    return raw | {rng.choice(["colour", "robot_option", "Name", LONG]): 1}


def _human_options(rng: random.Random, raw: dict[str, Any]) -> dict[str, Any]:
    human, options = rng.choice([
        ("h2", {rng.choice(MODEL_KEYS): 1.0}),
        ("h2", {"epsilon": 0.1}),
        ("h0", {"script": ["side"]}),
        ("noisy", {"epsilon": rng.choice([-0.1, 1.5, math.nan, "lots", True, [0.1]])}),
        ("noisy", {rng.choice(MODEL_KEYS): "paper"}),
        ("scripted", {}),
        ("scripted", {"script": rng.choice([[], "side", [1, 2], ["sideways"], [LONG],
                                            ["side", "fly"]])}),
        ("scripted", {"script": ["side"], "epsilon": 0.2}),
        ("h2", {LONG: 1}),
    ])  # fmt: skip
    return raw | {"human": human, "human_options": options}


def _robot_options(rng: random.Random, raw: dict[str, Any]) -> dict[str, Any]:
    options = rng.choice([
        {rng.choice(MODEL_KEYS): 0.5},
        {"prefer": rng.choice([["upward"], "up", [], [3], ["up", LONG], [None]])},
        {"abstain_off_model": rng.choice(["yes", 1, 0.0, [True]])},
        {"true_goal": "T"},  # for robots that are not the oracle
        {"temperature": 2},
        {LONG: 1},
    ])  # fmt: skip
    out = raw | {"robot_options": options}
    if rng.random() < 0.3:
        out |= {"robot": "oracle", "robots": ["oracle"],
                "robot_options": {"true_goal": rng.choice(["Q", 4, LONG])}}
    return out


def _name(rng: random.Random, raw: dict[str, Any]) -> dict[str, Any]:
    return raw | {"name": rng.choice([
        "/tmp/ppbr-fuzz-abs", "../../escape", "a/b", "x\0y", "", ".hidden", "..", "a..b",
        "name with space", LONG, "a\\b", "-dash", 7, ["x"], "é",
    ])}  # fmt: skip


def _anchor(rng: random.Random, raw: dict[str, Any]) -> dict[str, Any]:
    return raw | {"anchor": rng.choice([
        {"x": 5.0, "y": 0.0}, {"x": 0.5, "y": -3.0}, {"x": 0.5}, {"x": 0.5, "y": 0.0, "z": 1},
        {"x": 0.5, "y": 0.0, "yaw_deg": math.inf}, {"x": math.nan, "y": 0.0}, "somewhere", 3,
        {"x": "0.5", "y": 0.0}, [0.5, 0.0],
    ])}  # fmt: skip


SCENARIO_MUTATIONS: tuple[Mutation, ...] = (
    _drop,
    _unknown_field,
    _name,
    _anchor,
    _human_options,
    _robot_options,
    _set("goals", "T,L", ["T"], ["T", "T"], ["T", "Q"], ["T", "I3-lying"], 4, [], [1, 2],
         ["T", LONG]),
    _set("true_goal", "S", 1, "", LONG),
    _set("prior", {"T": 0.3, "L": 0.8}, {"T": -0.2, "L": 1.2}, {"T": 1.0}, [0.5],
         {"T": math.nan, "L": 0.5}, {"T": math.inf, "L": 0.0}, "flat", [0.5, "0.5"],
         {"T": 0.2, "L": 0.8, "S": 0.0}),
    _set("beta_h", -1.0, math.nan, "fast", True, [1.0], -math.inf),
    _set("beta_r", -0.5, math.nan, "slow", False, {"a": 1}),
    _set("convention", "other", 1, "", LONG),
    _set("gamma", 1.5, -0.1, math.nan, math.inf, "one"),
    _set("human", "h3", 2, "", LONG),
    _set("robot", "r9", None.__class__.__name__, "", LONG),
    _set("robots", ["ioc", "ioc"], ["r2d2"], "ioc", [1], [LONG]),
    _set("seed", -1, 1.5, "0", True, [0]),
    _set("description", 3, ["a"], {"a": 1}),
)


def _file_case(rng: random.Random) -> tuple[tuple[str, bytes | None], ...]:
    """A scenario file that cannot be run: bad fields, or bad bytes."""
    roll = rng.random()
    if roll < 0.75:
        raw = rng.choice(SCENARIO_MUTATIONS)(rng, dict(BASE))
        if rng.random() < 0.2:  # two problems at once: either may be named
            raw = rng.choice(SCENARIO_MUTATIONS)(rng, raw)
        try:
            text = toml_text(raw).encode()
        except TypeError:
            text = toml_text(BASE).encode() + b"colour = 1\n"
        return (("s.toml", text),)
    text = toml_text(BASE).encode()
    return (("s.toml", rng.choice([
        b"\xff\xfe" + text,
        text[: rng.randrange(1, len(text))] + b"\x80\x81",
        text.replace(b"corrigibility", b"corrig\xe9bility").replace(b'"fuzz"', b'"fu\xe9z"'),
        text[: rng.randrange(5, len(text) - 5)] + b" = = \n",
        text + b'name = "again"\n',
        text.replace(b"=", b":", 1),
        bytes(rng.randrange(256) for _ in range(200)),
        b"",
        text + b"[anchor]\nx = 0.5\n",
    ])),)  # fmt: skip


# ------------------------------------------------------------------ cases per command


def _run_case(rng: random.Random) -> Case:
    if rng.random() < 0.55:
        file_case = _file_case(rng)
        extra = rng.choice([(), ("--no-record",), ("--robot", "ppbr"), ("--workers", "1")])
        return Case("run-file", ("run", "{dir}/s.toml", "--out", "{dir}/out", *extra), file_case)
    if rng.random() < 0.15:
        which = rng.choice([("{dir}/x.toml", (("x.toml", None),)),
                            ("{dir}/missing.toml", ()), ("{dir}/no\0pe.toml", ()),
                            (LONG, ()), ("", ())])
        return Case("run-path", ("run", which[0], "--out", "{dir}/out"), which[1])
    bad = rng.choice([
        ("--robot", ","), ("--robot", " , "), ("--robot", LONG), ("--robot", "ioc,r2d2"),
        ("--seed", "-1"), ("--seed", "abc"), ("--seed", "1.5"), ("--prior", "1.5"),
        ("--prior", "nan"), ("--prior", "x"), ("--prior", "-0"), ("--workers", "0"),
        ("--workers", "-2"), ("--workers", "many"), ("--out", "{dir}/afile/sub"),
        ("--out", "{dir}/afile"), ("--out", "{dir}/o\0ut"), ("--out", "{dir}/full"),
        ("--colour", "red"), (LONG,),
    ])  # fmt: skip
    if bad == ("--prior", "-0"):
        bad = ("--prior", "-0.5")
    files: tuple[tuple[str, bytes | None], ...] = (("afile", b"a file\n"),
                                                   ("full/ppbr.json", b"{}\n"))
    extra = rng.choice([(), ("--robot", ",", "--workers", "1"), ("--no-record",)])
    if bad[0] in ("--out",):
        extra = ()
    argv = ("run", "corrigibility", *(() if bad[0] == "--out" else ("--out", "{dir}/out")),
            *bad, *extra)
    return Case("run-args", argv, files)


PRIORS = ("0.5", "0.2", "0", "1", "1e-320", "5e-324", "1e-300", "0.999999999999", "nan", "inf",
          "-0.1", "1.5", "x", "", LONG)
BETAS = ("inf", "0", "1", "7", "1e6", "1e308", "1e-320", "-1", "nan", "x", "", "-inf", LONG)
GAMMAS = ("0", "1", "0.5", "1e-320", "2", "-1", "nan", "x")
CONVENTIONS = ("paper", "consistent", "other", "", LONG)


def _choose(rng: random.Random, flag: str, values: tuple[str, ...]) -> tuple[str, ...]:
    return (flag, rng.choice(values)) if rng.random() < 0.6 else ()


def _analyze_case(rng: random.Random) -> Case:
    argv: tuple[str, ...] = ("analyze", "--json")
    roll = rng.random()
    if roll < 0.5:
        argv += ("--goals", rng.choice(("T,L", "T,L,I-standing,O-standing", "T", "T,T", ",",
                                        "T,Q", "T,I3-lying", "L-low,V-corner", LONG)))
        argv += _choose(rng, "--state", ("up", "side", "one", "empty", "0,0,0;1,0,0",
                                         "0,0,0;0,0,5", "0,0,0;0,0,1;0,0,2;1,0,0", "garbage",
                                         "1,2", LONG))
    elif roll < 0.6:
        argv += ("--all-pairs", "--size", rng.choice(("2", "7", "-1", "0", "100")))
    elif roll < 0.9:
        argv += _choose(rng, "--game", ("paper", "tetris", LONG))
    else:
        argv += ("--game", "paper", "--goals", "T,L")
    for flag, values in (("--prior", PRIORS), ("--beta-h", BETAS), ("--beta-r", BETAS),
                         ("--convention", CONVENTIONS), ("--gamma", GAMMAS)):
        argv += _choose(rng, flag, values)
    return Case("analyze", argv, may_succeed=True)


def _posterior_case(rng: random.Random) -> Case:
    argv: tuple[str, ...] = ("posterior", "--json")
    for flag, values in (("--game", ("paper", "tetris", LONG)), ("--prior", PRIORS),
                         ("--beta-h", BETAS), ("--beta-r", BETAS),
                         ("--action", ("side", "up", "down", "", LONG)),
                         ("--convention", CONVENTIONS)):
        argv += _choose(rng, flag, values)
    return Case("posterior", argv, may_succeed=True)


def _figures_case(rng: random.Random) -> Case:
    bad = rng.choice([("--resolution", "3"), ("--resolution", "0"), ("--resolution", "-5"),
                      ("--resolution", "100000"), ("--resolution", "x"),
                      ("--convention", "other"), ("--convention", LONG),
                      ("--out", "{dir}/afile"), ("--out", "{dir}/afile/sub"),
                      ("--out", "{dir}/f\0ig"), ("--bogus",)])
    out = () if bad[0] == "--out" else ("--out", "{dir}/figs")
    return Case("figures", ("figures", *out, *bad), (("afile", b"a file\n"),))


def _place_case(rng: random.Random) -> Case:
    bad = rng.choice([("--seed", "-1"), ("--seed", "x"), ("--trials", "0"), ("--trials", "-3"),
                      ("--trials", "many"), ("--start", "-1"), ("--start", "1.5"), (LONG,)])
    return Case("place", ("place", *bad))


GENERATORS: tuple[tuple[Callable[[random.Random], Case], float], ...] = (
    (_run_case, 0.45),
    (_analyze_case, 0.25),
    (_posterior_case, 0.15),
    (_figures_case, 0.08),
    (_place_case, 0.07),
)


def cases(n: int, seed: int = 0) -> list[Case]:
    """n cases, the same for the same seed."""
    rng = random.Random(seed)
    makers, weights = zip(*GENERATORS, strict=True)
    return [rng.choices(makers, weights)[0](rng) for _ in range(n)]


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
