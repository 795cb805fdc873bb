"""Print the mutation score per module from mutmut's results in mutants/ (see docs/TESTING.md).

Killed = killed + timeout + caught by type check, and the "suspicious" mutants that
scripts/mutation_suspicious.py found to fail the fast suite (mutants/suspicious-verdicts.json);
the score is killed / (killed + survived + no tests): a mutant that no test runs counts against
the score like a survivor. Suspicious mutants not settled that way stay under "other".
"""

from __future__ import annotations

import json
import sys
from collections import Counter
from pathlib import Path

from mutmut.stats import status_by_exit_code

SETTLED = "suspicious, the suite fails"
KILLED = {"killed", "timeout", "caught by type check", SETTLED}
LIVE = {"survived", "no tests"}


def module_counts(mutants: Path) -> dict[str, Counter[str]]:
    """Module name -> Counter of mutant statuses."""
    verdicts_file = mutants / "suspicious-verdicts.json"
    verdicts = json.loads(verdicts_file.read_text()) if verdicts_file.exists() else {}
    counts: dict[str, Counter[str]] = {}
    for meta in sorted(mutants.rglob("*.py.meta")):
        results = json.loads(meta.read_text())["exit_code_by_key"]
        if not results:
            continue
        module = ".".join(meta.relative_to(mutants).with_suffix("").with_suffix("").parts)
        statuses: Counter[str] = Counter()
        for name, code in results.items():
            status = status_by_exit_code[code]
            if status == "suspicious" and verdicts.get(name, {}).get("killed"):
                status = SETTLED
            statuses[status] += 1
        counts[module] = statuses
    return counts


def score(counter: Counter[str]) -> tuple[int, int, float]:
    killed = sum(counter[s] for s in KILLED)
    live = sum(counter[s] for s in LIVE)
    return killed, live, 100.0 * killed / max(1, killed + live)


def main(argv: list[str]) -> int:
    mutants = Path(argv[1] if len(argv) > 1 else "mutants")
    counts = module_counts(mutants)
    if not counts:
        print(f"no mutmut results under {mutants}/: run scripts/mutation.sh first")
        return 1
    print(
        f"{'module':32} {'mutants':>7} {'killed':>6} {'survived':>8} {'no tests':>8} "
        f"{'other':>5} {'score':>6}"
    )
    totals: dict[str, Counter[str]] = {"ppbr (all)": Counter(), "all": Counter()}
    for module, counter in counts.items():
        killed, _, pct = score(counter)
        other = sum(counter.values()) - killed - counter["survived"] - counter["no tests"]
        print(
            f"{module:32} {sum(counter.values()):7} {killed:6} {counter['survived']:8} "
            f"{counter['no tests']:8} {other:5} {pct:5.1f}%"
        )
        totals["all"] += counter
        if module.startswith("ppbr."):
            totals["ppbr (all)"] += counter
    for name, counter in totals.items():
        killed, live, pct = score(counter)
        print(f"{name:32} {sum(counter.values()):7} {killed:6} {live:8} {'':8} {'':5} {pct:5.1f}%")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
