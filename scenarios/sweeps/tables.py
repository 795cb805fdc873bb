"""The symbolic sweep's outputs: the cross-play table, DIR/sweep.csv, the printed tables and
DIR/sweep.png (success vs prior)."""

from __future__ import annotations

import csv
from pathlib import Path
from typing import Any

from scenarios.sweep_spec import SweepSpec


def cross_play(rows: list[dict[str, Any]]) -> dict[str, dict[str, float]]:
    """{human: {robot: mean success rate}} over every goal set, true goal and prior."""
    table: dict[str, dict[str, list[float]]] = {}
    for row in rows:
        table.setdefault(row["human"], {}).setdefault(row["robot"], []).append(row["success_rate"])
    return {h: {r: sum(v) / len(v) for r, v in by.items()} for h, by in table.items()}


def write_csv(rows: list[dict[str, Any]], path: Path) -> None:
    """One line per cell."""
    keys = ["goals", "true_goal", "prior", "human", "robot", "episodes", "success_rate"]
    with path.open("w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow([*keys, "abstained"])
        for row in rows:
            writer.writerow(
                [";".join(row["goals"])] + [row[k] for k in keys[1:]] + [row["abstained"]]
            )


def print_tables(result: dict[str, Any], spec: SweepSpec) -> None:
    """Success rate per prior for each (goal set, true goal, human, robot), then cross-play."""
    rows = result["rows"]
    priors = spec.priors
    prefer = ",".join(spec.robot_options.get("prefer", ())) or "none (random)"
    print(
        f"success rate over {spec.episodes} episodes per cell (prior = b(first goal)); "
        f"robot tie preference: {prefer}"
    )
    print(
        f"{'goals':<12}{'true':<8}{'human':<7}{'robot':<11}" + "".join(f"{p:>6.2f}" for p in priors)
    )
    groups: dict[tuple, dict[float, float]] = {}
    for row in rows:
        key = (",".join(row["goals"]), row["true_goal"], row["human"], row["robot"])
        groups.setdefault(key, {})[row["prior"]] = row["success_rate"]
    for (goals, truth, human, robot), by_prior in groups.items():
        rates = "".join("     -" if by_prior.get(p) is None else f"{by_prior[p]:>6.2f}"
                        for p in priors)
        print(f"{goals:<12}{truth:<8}{human:<7}{robot:<11}{rates}")
    if result.get("errors"):
        print("episodes that erred (left out of the rates): "
              + ", ".join(f"{k} x{v}" for k, v in result["errors"].items()))
    print("\ncross-play: mean success over goal sets, true goals and priors")
    robots = list(spec.robots)
    print(f"{'human':<8}" + "".join(f"{r:>12}" for r in robots))
    for human, by in result["cross_play"].items():
        print(f"{human:<8}" + "".join(f"{by[r]:>12.3f}" if r in by else f"{'-':>12}"
                                      for r in robots))


def plot(rows: list[dict[str, Any]], spec: SweepSpec, path: Path) -> None:
    """Success vs prior: one panel per (goal set, true goal) and human, one line per robot."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    panels = list(dict.fromkeys((",".join(r["goals"]), r["true_goal"]) for r in rows))
    fig, axes = plt.subplots(
        len(spec.humans),
        len(panels),
        figsize=(4.2 * len(panels), 3.2 * len(spec.humans)),
        squeeze=False,
        sharex=True,
        sharey=True,
    )
    for i, human in enumerate(spec.humans):
        for j, (goals, truth) in enumerate(panels):
            ax = axes[i][j]
            for robot in spec.robots:
                pts = sorted(
                    (r["prior"], r["success_rate"])
                    for r in rows
                    if r["human"] == human
                    and r["robot"] == robot
                    and ",".join(r["goals"]) == goals
                    and r["true_goal"] == truth
                )
                ax.plot([p for p, _ in pts], [s for _, s in pts], marker="o", ms=3, label=robot)
            ax.axvline(1 / 3, color="grey", ls=":", lw=1)
            ax.axvline(2 / 3, color="grey", ls=":", lw=1)
            first = goals.split(",")[0]
            ax.set_title(f"goals {goals}, true {truth}, human {human}", fontsize=9)
            ax.set_ylim(-0.05, 1.05)
            if i == len(spec.humans) - 1:
                ax.set_xlabel(f"prior b({first})")
            if j == 0:
                ax.set_ylabel("success rate")
            ax.grid(alpha=0.3)
    axes[0][0].legend(fontsize=8, loc="lower right")
    m = spec.model
    prefer = ",".join(spec.robot_options.get("prefer", ())) or "none (random)"
    fig.suptitle(
        f"symbolic sweep, {spec.episodes} episodes per point; beta_h={m['beta_h']}, "
        f"beta_r={m['beta_r']}, convention {m['convention']}\nrobot tie preference "
        f"{prefer}; dotted: b = 1/3, 2/3",
        fontsize=9,
    )
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
