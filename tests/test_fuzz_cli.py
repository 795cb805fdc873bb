"""Seeded fuzzing of the command line through its real entry point (`scenarios.fuzz`).

A few hundred malformed scenario files and argument lists for run, analyze, posterior,
figures and place: no traceback, no warning, exit 2 with one short line for bad input and
nothing written, strict JSON (no NaN) when a command succeeds. The larger run is
`python -m scenarios.fuzz --cases 5000`.
"""

from __future__ import annotations

import pytest

from scenarios.fuzz import cases, fuzz

CI_CASES = 400
"""Cases per test run: every command and mutation family, in about 8 s on one busy core."""


def test_generator_is_seeded_and_covers_every_command() -> None:
    first, again = cases(CI_CASES, seed=9), cases(CI_CASES, seed=9)
    assert first == again
    kinds = {c.kind for c in first}
    assert kinds == {"run-file", "run-path", "run-args", "analyze", "posterior", "figures",
                     "place"}


@pytest.mark.parametrize("seed", [0])
def test_fuzzed_invocations_fail_cleanly(seed: int) -> None:
    tally = fuzz(CI_CASES, seed=seed)
    assert tally.cases == CI_CASES
    assert tally.failures == []
