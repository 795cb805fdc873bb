"""Settle mutmut's "suspicious" verdicts: run the fast suite under each such mutant.

    python scripts/mutation_suspicious.py [mutants]

mutmut calls a mutant suspicious when pytest could not run the tests it selected for it (exit
code 35): typically the mutant breaks a module at import, so collection fails and pytest answers
"found no collectors". That is a failing suite, but mutmut cannot tell it from a broken test
command. This script runs `pytest -x -q -m "not slow" tests/` inside the mutants tree with
MUTANT_UNDER_TEST set to each suspicious mutant, as mutmut itself selects a mutant, and writes
mutants/suspicious-verdicts.json: name -> {"exit_code", "killed", "first_error"}. A mutant counts
as killed only when the suite fails (exit 1, or 2 for errors during collection) and the
unmutated tree passes; scripts/mutation_score.py then reports it as killed.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

from mutmut.stats import status_by_exit_code

PYTEST = [sys.executable, "-m", "pytest", "-x", "-q", "-p", "no:cacheprovider", "-m", "not slow",
          "tests/"]
TIMEOUT_S = 600


def suspicious(mutants: Path) -> list[str]:
    names = []
    for meta in sorted(mutants.rglob("*.py.meta")):
        for name, code in json.loads(meta.read_text())["exit_code_by_key"].items():
            if code is not None and status_by_exit_code.get(code) == "suspicious":
                names.append(name)
    return sorted(names)


def run_suite(mutants: Path, mutant: str) -> tuple[int, str]:
    env = {**os.environ, "MUTANT_UNDER_TEST": mutant, "MUJOCO_GL": "egl"}
    env.pop("PYTHONPATH", None)
    done = subprocess.run(PYTEST, cwd=mutants, env=env, capture_output=True, text=True,
                          timeout=TIMEOUT_S)
    lines = [ln for ln in done.stdout.splitlines() if ln.startswith(("E ", "ERROR"))]
    return done.returncode, lines[0] if lines else ""


def main(argv: list[str]) -> int:
    mutants = Path(argv[1] if len(argv) > 1 else "mutants")
    names = suspicious(mutants)
    clean, _ = run_suite(mutants, "")
    if clean != 0:
        print(f"the unmutated fast suite fails in {mutants} (exit {clean}): nothing settled")
        return 1
    verdicts = {}
    for i, name in enumerate(names, 1):
        code, first = run_suite(mutants, name)
        verdicts[name] = {"exit_code": code, "killed": code in (1, 2), "first_error": first}
        print(f"[{i}/{len(names)}] {name}: exit {code} {first[:100]}", flush=True)
    out = mutants / "suspicious-verdicts.json"
    out.write_text(json.dumps(verdicts, indent=1))
    killed = sum(v["killed"] for v in verdicts.values())
    print(f"{killed} of {len(names)} suspicious mutants fail the fast suite; written to {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
