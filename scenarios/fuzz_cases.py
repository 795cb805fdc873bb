"""The fuzzer's cases: malformed scenario files and argument lists for every command, drawn from
a seeded generator (`scenarios.fuzz` runs them)."""

from __future__ import annotations

import json
import math
import random
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from scenarios.records import MODEL_KEYS

LONG = "x" * 5000
"""A value far longer than any message should echo."""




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


Mutation = Callable[[random.Random, dict[str, Any]], Any]


def set(key: str, *values: Any) -> Mutation:
    def mutate(rng: random.Random, raw: dict[str, Any]) -> dict[str, Any]:
        return raw | {key: rng.choice(values)}

    return mutate


def drop(rng: random.Random, raw: dict[str, Any]) -> dict[str, Any]:
    key = rng.choice(["name", "goals", "true_goal", "prior", "human", "robot"])
    return {k: v for k, v in raw.items() if k != key}


def unknown_field(rng: random.Random, raw: dict[str, Any]) -> dict[str, Any]:
    return raw | {rng.choice(["colour", "robot_option", "Name", LONG]): 1}


def human_options(rng: random.Random, raw: dict[str, Any]) -> dict[str, Any]:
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


def robot_options(rng: random.Random, raw: dict[str, Any]) -> dict[str, Any]:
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


def name(rng: random.Random, raw: dict[str, Any]) -> dict[str, Any]:
    return raw | {"name": rng.choice([
        "/tmp/ppbr-fuzz-abs", "../../escape", "a/b", "x\0y", "", ".hidden", "..", "a..b",
        "name with space", LONG, "a\\b", "-dash", 7, ["x"], "é",
    ])}  # fmt: skip


def anchor(rng: random.Random, raw: dict[str, Any]) -> dict[str, Any]:
    return raw | {"anchor": rng.choice([
        {"x": 5.0, "y": 0.0}, {"x": 0.5, "y": -3.0}, {"x": 0.5}, {"x": 0.5, "y": 0.0, "z": 1},
        {"x": 0.5, "y": 0.0, "yaw_deg": math.inf}, {"x": math.nan, "y": 0.0}, "somewhere", 3,
        {"x": "0.5", "y": 0.0}, [0.5, 0.0],
    ])}  # fmt: skip


SCENARIO_MUTATIONS: tuple[Mutation, ...] = (
    drop,
    unknown_field,
    name,
    anchor,
    human_options,
    robot_options,
    set("goals", "T,L", ["T"], ["T", "T"], ["T", "Q"], ["T", "I3-lying"], 4, [], [1, 2],
         ["T", LONG]),
    set("true_goal", "S", 1, "", LONG),
    set("prior", {"T": 0.3, "L": 0.8}, {"T": -0.2, "L": 1.2}, {"T": 1.0}, [0.5],
         {"T": math.nan, "L": 0.5}, {"T": math.inf, "L": 0.0}, "flat", [0.5, "0.5"],
         {"T": 0.2, "L": 0.8, "S": 0.0}),
    set("beta_h", -1.0, math.nan, "fast", True, [1.0], -math.inf),
    set("beta_r", -0.5, math.nan, "slow", False, {"a": 1}),
    set("convention", "other", 1, "", LONG),
    set("gamma", 1.5, -0.1, math.nan, math.inf, "one"),
    set("human", "h3", 2, "", LONG),
    set("robot", "r9", None.__class__.__name__, "", LONG),
    set("robots", ["ioc", "ioc"], ["r2d2"], "ioc", [1], [LONG]),
    set("seed", -1, 1.5, "0", True, [0]),
    set("description", 3, ["a"], {"a": 1}),
)


def file_case(rng: random.Random) -> tuple[tuple[str, bytes | None], ...]:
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


def run_command_case(rng: random.Random) -> Case:
    if rng.random() < 0.55:
        drawn = file_case(rng)
        extra = rng.choice([(), ("--no-record",), ("--robot", "ppbr"), ("--workers", "1")])
        return Case("run-file", ("run", "{dir}/s.toml", "--out", "{dir}/out", *extra), drawn)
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


def choose(rng: random.Random, flag: str, values: tuple[str, ...]) -> tuple[str, ...]:
    return (flag, rng.choice(values)) if rng.random() < 0.6 else ()


def analyze_case(rng: random.Random) -> Case:
    argv: tuple[str, ...] = ("analyze", "--json")
    roll = rng.random()
    if roll < 0.5:
        argv += ("--goals", rng.choice(("T,L", "T,L,I-standing,O-standing", "T", "T,T", ",",
                                        "T,Q", "T,I3-lying", "L-low,V-corner", LONG)))
        argv += choose(rng, "--state", ("up", "side", "one", "empty", "0,0,0;1,0,0",
                                         "0,0,0;0,0,5", "0,0,0;0,0,1;0,0,2;1,0,0", "garbage",
                                         "1,2", LONG))
    elif roll < 0.6:
        argv += ("--all-pairs", "--size", rng.choice(("2", "7", "-1", "0", "100")))
    elif roll < 0.9:
        argv += choose(rng, "--game", ("paper", "tetris", LONG))
    else:
        argv += ("--game", "paper", "--goals", "T,L")
    for flag, values in (("--prior", PRIORS), ("--beta-h", BETAS), ("--beta-r", BETAS),
                         ("--convention", CONVENTIONS), ("--gamma", GAMMAS)):
        argv += choose(rng, flag, values)
    return Case("analyze", argv, may_succeed=True)


def posterior_case(rng: random.Random) -> Case:
    argv: tuple[str, ...] = ("posterior", "--json")
    for flag, values in (("--game", ("paper", "tetris", LONG)), ("--prior", PRIORS),
                         ("--beta-h", BETAS), ("--beta-r", BETAS),
                         ("--action", ("side", "up", "down", "", LONG)),
                         ("--convention", CONVENTIONS)):
        argv += choose(rng, flag, values)
    return Case("posterior", argv, may_succeed=True)


def figures_case(rng: random.Random) -> Case:
    bad = rng.choice([("--resolution", "3"), ("--resolution", "0"), ("--resolution", "-5"),
                      ("--resolution", "100000"), ("--resolution", "x"),
                      ("--convention", "other"), ("--convention", LONG),
                      ("--out", "{dir}/afile"), ("--out", "{dir}/afile/sub"),
                      ("--out", "{dir}/f\0ig"), ("--bogus",)])
    out = () if bad[0] == "--out" else ("--out", "{dir}/figs")
    return Case("figures", ("figures", *out, *bad), (("afile", b"a file\n"),))


def place_case(rng: random.Random) -> Case:
    bad = rng.choice([("--seed", "-1"), ("--seed", "x"), ("--trials", "0"), ("--trials", "-3"),
                      ("--trials", "many"), ("--start", "-1"), ("--start", "1.5"), (LONG,)])
    return Case("place", ("place", *bad))


GENERATORS: tuple[tuple[Callable[[random.Random], Case], float], ...] = (
    (run_command_case, 0.45),
    (analyze_case, 0.25),
    (posterior_case, 0.15),
    (figures_case, 0.08),
    (place_case, 0.07),
)


def cases(n: int, seed: int = 0) -> list[Case]:
    """n cases, the same for the same seed."""
    rng = random.Random(seed)
    makers, weights = zip(*GENERATORS, strict=True)
    return [rng.choices(makers, weights)[0](rng) for _ in range(n)]
