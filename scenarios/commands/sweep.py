"""`ppbr-sim sweep`: success rates over the cross product of goal sets, true goals, priors,
human models and robot models; `--symbolic` on the block world, `--physical` in MuJoCo
(`scenarios.physical_sweep.run(args)`, same namespace). With `--out DIR` the symbolic sweep
writes DIR/sweep.csv and DIR/sweep.png (success vs prior, one panel per true goal and human).
"""

from __future__ import annotations

import argparse
import csv
import json
import sys
from pathlib import Path
from typing import Any

from ppbr.blocks import BlocksError
from ppbr.errors import PPBRError
from ppbr.policies import HUMANS, ROBOTS, PolicyError
from scenarios.commands.parsing import CliError
from scenarios.sweep_spec import SweepSpec, parse_spec


def register(sub: argparse._SubParsersAction) -> None:
    parser = sub.add_parser(
        "sweep",
        help="success rates of robot models over priors, true goals and human models",
        description=(
            "Run whole episodes over the cross product (goal set, true goal, prior, human, "
            "robot) and print success rates and the cross-play table. --symbolic uses the "
            "block world alone; --physical runs the MuJoCo episodes."
        ),
    )
    mode = parser.add_mutually_exclusive_group()
    mode.add_argument("--symbolic", action="store_true", help="symbolic episodes (default)")
    mode.add_argument("--physical", action="store_true", help="physical (MuJoCo) episodes")
    parser.add_argument(
        "--goals", default="T,L", help="goal set(s): names by ',', sets by ';' (T,L)"
    )
    parser.add_argument(
        "--true-goals", default=None, help="true goals to run (default: every goal of a set)"
    )
    parser.add_argument(
        "--priors",
        default=None,
        help="priors of the first goal of a set, by ',' (symbolic: 0.05 to 0.95 by 0.05; "
        "physical: 0.2,0.5,0.8)",
    )
    parser.add_argument(
        "--humans",
        default=None,
        help=f"human models from {HUMANS} (symbolic: h2,h0; physical: h2)",
    )
    parser.add_argument("--robots", default="ioc,ppbr", help=f"robot models from {ROBOTS}")
    parser.add_argument(
        "--episodes", type=int, default=None, help="episodes per cell (symbolic 20, physical 1)"
    )
    parser.add_argument("--seed", type=int, default=0, help="base seed (0)")
    parser.add_argument(
        "--state", default="empty", help="start state: empty, one, up, side or cells (empty)"
    )
    parser.add_argument(
        "--robot-prefer",
        default="up",
        metavar="LABELS",
        help=(
            "action labels, by ',', that break exact ties among the robot's best actions, "
            "first present wins; the default 'up' is the paper's assumption that the robot "
            "places its first block above the anchor; '' breaks ties at random (up)"
        ),
    )
    parser.add_argument("--beta-h", default="inf", help="β^H of both players, or inf (inf)")
    parser.add_argument("--beta-r", default="1", help="β^R inside the models (1)")
    parser.add_argument("--convention", default="paper", help="'paper' or 'consistent'")
    parser.add_argument("--gamma", default="1", help="discount γ per round (1)")
    parser.add_argument("--out", default=None, help="write sweep.csv and sweep.png here")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.add_argument(
        "--workers", type=int, default=None, help="worker processes (symbolic 1, physical 2)"
    )
    parser.set_defaults(func=_run)


def symbolic_sweep(spec: SweepSpec) -> dict[str, Any]:
    """Rows of success rates and the cross-play table (mean over priors and true goals)."""
    from scenarios.symbolic import cells, sweep

    cell_list = cells(
        spec.goal_sets,
        spec.priors,
        spec.humans,
        spec.robots,
        spec.episodes,
        spec.seed,
        spec.true_goals,
        spec.start,
        spec.model,
        spec.robot_options,
    )
    try:
        rows = sweep(cell_list, spec.workers)
    except (PolicyError, BlocksError, PPBRError) as exc:
        raise CliError(str(exc)) from exc
    return {"rows": rows, "cross_play": cross_play(rows)}


def cross_play(rows: list[dict[str, Any]]) -> dict[str, dict[str, float]]:
    """{human: {robot: mean success rate}} over every goal set, true goal and prior."""
    table: dict[str, dict[str, list[float]]] = {}
    for row in rows:
        table.setdefault(row["human"], {}).setdefault(row["robot"], []).append(row["success_rate"])
    return {h: {r: sum(v) / len(v) for r, v in by.items()} for h, by in table.items()}


def _run(args: argparse.Namespace) -> int:
    if args.physical:
        from scenarios import physical_sweep  # imports mujoco: only when asked for

        result = physical_sweep.run(parse_spec(args), args)
        if args.json:
            print(json.dumps(result, indent=2))
        if result["episodes"] and not result["agreement"]["compared"]:
            print(f"ppbr-sim sweep: every one of the {result['episodes']} physical episodes "
                  "faulted; nothing to compare", file=sys.stderr)
            return 1
        return 0
    spec = parse_spec(args)
    result = symbolic_sweep(spec)
    if args.out:
        out = Path(args.out)
        out.mkdir(parents=True, exist_ok=True)
        write_csv(result["rows"], out / "sweep.csv")
        plot(result["rows"], spec, out / "sweep.png")
        result["files"] = [str(out / "sweep.csv"), str(out / "sweep.png")]
    if args.json:
        print(json.dumps(result, indent=2))
    else:
        print_tables(result, spec)
    return 0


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
        rates = "".join(f"{by_prior[p]:>6.2f}" for p in priors)
        print(f"{goals:<12}{truth:<8}{human:<7}{robot:<11}{rates}")
    print("\ncross-play: mean success over goal sets, true goals and priors")
    robots = list(spec.robots)
    print(f"{'human':<8}" + "".join(f"{r:>12}" for r in robots))
    for human, by in result["cross_play"].items():
        print(f"{human:<8}" + "".join(f"{by[r]:>12.3f}" for r in robots))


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
