"""A sweep's summary, built from its episode lines alone (DIR/episodes.jsonl): the rows per
cell, the tables, DIR/sweep.csv, DIR/sweep.png and DIR/summary.json."""

from __future__ import annotations

import csv
import json
from collections import Counter
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from scenarios.sweeps.job import key_id
from scenarios.sweeps.noise import noise_rows, plot_noise, write_noise_csv
from scenarios.sweeps.physical import EpisodeOutcome, rows
from scenarios.sweeps.tables import cross_play, plot, write_csv


@dataclass(frozen=True)
class LineCell:
    """A cell as its lines name it (what the row builders read)."""

    index: int
    goals: tuple[str, ...]
    true_goal: str
    prior: float
    human: str
    robot: str


def unique(records: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """One line per episode (the first, should a line ever repeat), in (cell, k) order."""
    seen: dict[str, dict[str, Any]] = {}
    for one in records:
        seen.setdefault(key_id(one["key"]), one)
    return sorted(seen.values(), key=lambda r: (r["key"]["cell"], r["key"]["k"]))


def cells_of(records: list[dict[str, Any]]) -> list[LineCell]:
    found: dict[int, LineCell] = {}
    for one in records:
        key = one["key"]
        found.setdefault(key["cell"], LineCell(key["cell"], tuple(key["goals"]),
                                               key["true_goal"], key["prior"], key["human"],
                                               key["robot"]))
    return [found[i] for i in sorted(found)]


def _cell_fields(cell: LineCell) -> dict[str, Any]:
    return {"goals": list(cell.goals), "true_goal": cell.true_goal, "prior": cell.prior,
            "human": cell.human, "robot": cell.robot}


def symbolic_result(records: list[dict[str, Any]]) -> dict[str, Any]:
    """Success rate per cell (over its episodes; errors counted apart) and cross-play."""
    records = unique(records)
    by_cell: dict[int, list[dict[str, Any]]] = {}
    for one in records:
        by_cell.setdefault(one["key"]["cell"], []).append(one["outcome"])
    rows = []
    for cell in cells_of(records):
        mine = by_cell[cell.index]
        ok = [o for o in mine if o["status"] != "error"]
        rows.append({
            **_cell_fields(cell),
            "episodes": len(mine),
            "success_rate": sum(o["success"] for o in ok) / len(ok) if ok else None,
            "abstained": sum(o.get("abstentions", 0) > 0 for o in ok),
            "errors": len(mine) - len(ok),
        })
    errors = Counter(o["outcome"]["fault_type"] for o in records
                     if o["outcome"]["status"] == "error")
    return {
        "rows": rows,
        "cross_play": cross_play([r for r in rows if r["success_rate"] is not None]),
        "episodes": len(records),
        "errors": dict(errors),
        "retries": sum(r.get("attempts", 1) - 1 for r in records),
    }


def outcomes(records: list[dict[str, Any]]) -> list[Any]:
    """The lines as `sweeps.physical.EpisodeOutcome`s."""

    return [
        EpisodeOutcome(
            cell=r["key"]["cell"], k=r["key"]["k"], status=o["status"],
            built_goal=o["built_goal"], success=o["success"],
            symbolic_built_goal=o["symbolic_built_goal"], symbolic_success=o["symbolic_success"],
            fault_type=o["fault_type"], error=o["error"],
            perceived_matches_intended=o["perceived_matches_intended"],
            wall_s=r["timing"]["wall_s"], sim_s=r["timing"]["sim_s"],
            abstentions=o.get("abstentions", 0),
        )
        for r in records
        for o in (r["outcome"],)
    ]


def physical_result(records: list[dict[str, Any]]) -> dict[str, Any]:
    """Physical beside symbolic success per cell, faults by type, agreement with the twins."""
    records = unique(records)
    done = outcomes(records)
    completed = [o for o in done if o.status == "ok"]
    faults = Counter(o.fault_type for o in done if o.fault_type is not None)
    levels = {r["key"]["cell"]: r["key"].get("human_noise", [0.0, 0.0]) for r in records}
    cells = cells_of(records)
    table = [{**row, "human_noise": levels[cell.index]}
             for row, cell in zip(rows(cells, done), cells, strict=True)]
    return {
        "rows": table,
        "episodes": len(done),
        "faults": dict(faults.most_common()),
        "fault_details": [
            {"cell": o.cell, "k": o.k, "status": o.status, "error": o.error}
            for o in done
            if o.error
        ],
        "agreement": {
            "compared": len(completed),
            "agree": sum(o.built_goal == o.symbolic_built_goal for o in completed),
        },
        "retries": sum(r.get("attempts", 1) - 1 for r in records),
        "noise": noise_rows(records),
        "sim_seconds": sum(o.sim_s for o in done),
        "episode_wall_seconds": sum(o.wall_s for o in done),
    }


def result_of(mode: str, records: list[dict[str, Any]]) -> dict[str, Any]:
    return physical_result(records) if mode == "physical" else symbolic_result(records)


def write_physical_csv(rows: list[dict[str, Any]], path: Path) -> None:
    keys = ["goals", "true_goal", "prior", "human", "robot", "episodes", "completed", "faults",
            "success_rate", "symbolic_success_rate", "agree", "disagree", "human_noise"]
    with path.open("w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(keys)
        for row in rows:
            writer.writerow([";".join(row["goals"])] + ["" if row[k] is None else row[k]
                                                        for k in keys[1:]])


def plot_physical(result: dict[str, Any], path: Path, title: str) -> None:
    """Per (human, robot, prior): a matrix of true goal × the set's other goals, symbolic and
    physical side by side; green success, red failure, grey a physical fault."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    rows = result["rows"]
    groups = list(dict.fromkeys((r["human"], r["robot"], r["prior"]) for r in rows))
    truths = sorted({r["true_goal"] for r in rows})
    others = sorted({",".join(g for g in r["goals"] if g != r["true_goal"]) for r in rows})
    side = max(3.0, 0.28 * len(others) + 1.5)
    fig, axes = plt.subplots(len(groups), 2, figsize=(2 * side, max(2.5, 0.28 * len(truths)
                                                                    + 1.4) * len(groups)),
                             squeeze=False)
    cmap = matplotlib.colors.ListedColormap(["#d62728", "#2ca02c", "#9e9e9e"])
    for g, (human, robot, prior) in enumerate(groups):
        for col, world in enumerate(("symbolic", "physical")):
            grid = np.full((len(truths), len(others)), np.nan)
            for r in rows:
                if (r["human"], r["robot"], r["prior"]) != (human, robot, prior):
                    continue
                i = truths.index(r["true_goal"])
                j = others.index(",".join(x for x in r["goals"] if x != r["true_goal"]))
                if world == "symbolic":
                    grid[i, j] = r["symbolic_success_rate"]
                elif r["completed"] == 0:
                    grid[i, j] = 2.0  # faulted
                else:
                    grid[i, j] = round(r["success_rate"])
            ax = axes[g][col]
            ax.imshow(np.ma.masked_invalid(grid), cmap=cmap, vmin=0, vmax=2, aspect="auto",
                      interpolation="nearest")
            ax.set_xticks(range(len(others)), others, rotation=90, fontsize=6)
            ax.set_yticks(range(len(truths)), truths, fontsize=6)
            ax.set_title(f"{world}: {robot}, human {human}, prior b(first) {prior}", fontsize=8)
            ax.set_xlabel("the set's other goal", fontsize=7)
            ax.set_ylabel("true goal", fontsize=7)
    agreement = result["agreement"]
    faults = ", ".join(f"{k} {v}" for k, v in result["faults"].items()) or "none"
    fig.suptitle(f"{title}\ngreen success, red failure, grey physical fault; agreement "
                 f"{agreement['agree']}/{agreement['compared']}; faults: {faults}", fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def write_outputs(out: Path, mode: str, spec: Any, result: dict[str, Any]) -> list[str]:
    """DIR/sweep.csv, DIR/sweep.png, DIR/summary.json from `result` (of the lines)."""
    if mode == "physical":
        write_physical_csv(result["rows"], out / "sweep.csv")
        title = f"physical sweep, {spec.episodes} episode(s) per cell, seed {spec.seed}"
        plot_physical(result, out / "sweep.png", title)
        if len(result["noise"]) > len({r["robot"] for r in result["noise"]}):  # several levels
            write_noise_csv(result["noise"], out / "noise.csv")
            plot_noise(result["noise"], out / "noise.png", f"{title}: by human motor noise")
    else:
        write_csv(result["rows"], out / "sweep.csv")
        plot(result["rows"], spec, out / "sweep.png")
    (out / "summary.json").write_text(json.dumps(result, indent=2, allow_nan=False) + "\n")
    return [str(out / n) for n in ("episodes.jsonl", "sweep.csv", "sweep.png", "summary.json")]
