"""The symbolic sweep as a function: cells in, rows out, through the sweep engine."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from scenarios.sweeps import engine
from scenarios.sweeps.backends import make_backend
from scenarios.sweeps.cells import SweepCell
from scenarios.sweeps.job import jobs_of_cells
from scenarios.sweeps.jobs import execute
from scenarios.sweeps.summary import symbolic_result


def sweep(cell_list: Sequence[SweepCell], workers: int = 1) -> list[dict[str, Any]]:
    """Every cell's row, in order; `workers` > 1 runs batches of episodes in worker processes
    (`scenarios.sweeps`: the engine `ppbr-sim sweep` uses). An episode that raises is counted
    in its row's `errors` and left out of its success rate."""
    jobs = jobs_of_cells(cell_list, "symbolic")
    if workers <= 1:  # in this process: no dispatch to pay for
        return symbolic_result([execute(job) for job in jobs])["rows"]
    lines: list[dict[str, Any]] = []
    backend = make_backend("pool", workers, "symbolic", None, None, True)
    engine.run(jobs, backend, None, None, lines)
    return symbolic_result(lines)["rows"]
