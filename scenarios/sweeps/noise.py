"""The motor-noise study of a physical sweep: per noise level and robot, how often physics
gives its symbolic twin's outcome, and why it does not when it does not.

An episode that ends otherwise than its twin is *explained* when its record says why: a
placement perceived as another action than the one intended, a typed fault, or an
abstention. Otherwise it is *silent*, which must never happen.
"""

from __future__ import annotations

import csv
from collections import Counter
from pathlib import Path
from typing import Any

NOISE_KEYS: tuple[str, ...] = (
    "position_mm", "yaw_deg", "robot", "episodes", "success_rate", "completed",
    "same_outcome_rate", "perceived_as_intended_rate", "abstained_rate", "faults",
    "explained", "silent",
)  # fmt: skip


def _level(key: dict[str, Any]) -> tuple[float, float]:
    mm, deg = key.get("human_noise", (0.0, 0.0))
    return float(mm), float(deg)


def noise_rows(records: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """One row per (noise level, robot), levels ascending, robots in the order they appear."""
    groups: dict[tuple[tuple[float, float], str], list[dict[str, Any]]] = {}
    for one in records:
        groups.setdefault((_level(one["key"]), one["key"]["robot"]), []).append(one["outcome"])
    robots = list(dict.fromkeys(one["key"]["robot"] for one in records))
    rows = []
    for (level, robot), mine in sorted(groups.items(), key=lambda g: (g[0][0], robots.index(
            g[0][1]))):
        differ = [o for o in mine
                  if o["status"] != "ok" or o["built_goal"] != o["symbolic_built_goal"]]
        explained = [o for o in differ
                     if o["status"] != "ok" or not o["perceived_matches_intended"]
                     or o.get("abstentions", 0) > 0]
        n = len(mine)
        rows.append({
            "position_mm": level[0],
            "yaw_deg": level[1],
            "robot": robot,
            "episodes": n,
            "success_rate": sum(o["success"] for o in mine) / n,
            "completed": sum(o["status"] == "ok" for o in mine),
            "same_outcome_rate": (n - len(differ)) / n,
            "perceived_as_intended_rate": sum(bool(o["perceived_matches_intended"])
                                              for o in mine) / n,
            "abstained_rate": sum(o.get("abstentions", 0) > 0 for o in mine) / n,
            "faults": dict(Counter(o["fault_type"] for o in mine if o["fault_type"])),
            "explained": len(explained),
            "silent": len(differ) - len(explained),
        })
    return rows


def format_noise(rows: list[dict[str, Any]]) -> str:
    """The study as a table."""
    lines = [
        "by human motor noise (position σ mm / yaw σ deg): success, same outcome as the "
        "symbolic twin, placements perceived as intended, abstentions, faults; a different "
        "outcome is explained (misperceived, fault, abstention) or silent",
        f"{'σ':>9}  {'robot':<10}{'eps':>5}{'succ':>7}{'same':>7}{'as-meant':>10}{'abst':>7}"
        f"{'expl':>6}{'silent':>8}  faults",
    ]
    for r in rows:
        faults = ", ".join(f"{k} x{v}" for k, v in r["faults"].items()) or "-"
        lines.append(
            f"{r['position_mm']:>4g}/{r['yaw_deg']:<4g}  {r['robot']:<10}{r['episodes']:>5}"
            f"{r['success_rate']:>7.2f}{r['same_outcome_rate']:>7.2f}"
            f"{r['perceived_as_intended_rate']:>10.2f}{r['abstained_rate']:>7.2f}"
            f"{r['explained']:>6}{r['silent']:>8}  {faults}"
        )
    return "\n".join(lines)


def write_noise_csv(rows: list[dict[str, Any]], path: Path) -> None:
    with path.open("w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(NOISE_KEYS)
        for r in rows:
            faults = ";".join(f"{k}={v}" for k, v in r["faults"].items())
            writer.writerow([faults if k == "faults" else r[k] for k in NOISE_KEYS])


def plot_noise(rows: list[dict[str, Any]], path: Path, title: str) -> None:
    """Success and abstention (and the same-outcome rate) vs noise, one line per robot."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 3, figsize=(12, 3.4), sharex=True)
    panels = (("success_rate", "success rate"), ("abstained_rate", "episodes with an abstention"),
              ("same_outcome_rate", "same outcome as the symbolic twin"))
    for ax, (key, label) in zip(axes, panels, strict=True):
        for robot in dict.fromkeys(r["robot"] for r in rows):
            mine = [r for r in rows if r["robot"] == robot]
            ax.plot([r["position_mm"] for r in mine], [r[key] for r in mine], marker="o",
                    label=robot)
        ax.set_ylim(-0.05, 1.05)
        ax.set_xlabel("human position σ (mm)")
        ax.set_title(label, fontsize=9)
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8)
    fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
