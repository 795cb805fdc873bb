"""`ppbr-sim run SCENARIO`: play a scenario in physics, record it, optionally film it.

Writes DIR/<robot>.rrd (Rerun), DIR/<robot>.json and, with --video, DIR/<robot>.mp4 (and
DIR/side-by-side.mp4 when several robots play); with no --robot it plays the scenario's
`robots` list (corrigibility: IOC and PPBR) and prints them side by side.
"""

from __future__ import annotations

import argparse
import json
import multiprocessing
import os
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from pathlib import Path
from typing import Any, TextIO

from scenarios.commands.parsing import CliError

ROBOT_CHOICES = ("ppbr", "ioc", "oracle", "prior-only")


def register(sub: argparse._SubParsersAction) -> None:
    parser = sub.add_parser(
        "run",
        help="play a scenario in physics: Rerun recording, JSON record, optional MP4",
        description="Play a scenario (a shipped name such as 'corrigibility', or a TOML path) in "
        "MuJoCo: the simulated human places through its hand, the robot perceives, infers and "
        "places with the arm. Writes DIR/<robot>.rrd and DIR/<robot>.json (and DIR/<robot>.mp4 "
        "with --video).",
    )
    parser.add_argument("scenario", metavar="SCENARIO", help="shipped scenario name or .toml path")
    parser.add_argument(
        "--robot",
        action="append",
        default=None,
        metavar="ROBOT",
        help=f"robot model ({', '.join(ROBOT_CHOICES)}); repeat or comma-separate for several "
        "(default: the scenario's robots)",
    )
    parser.add_argument("--prior", type=float, default=None, help="prior of the first goal")
    parser.add_argument("--seed", type=int, default=None, help="seed (default: the file's)")
    parser.add_argument(
        "--out", type=Path, default=None, metavar="DIR",
        help="output directory (default: out/<scenario>)",
    )
    parser.add_argument(
        "--video", action="store_true",
        help="also render DIR/<robot>.mp4 (and DIR/side-by-side.mp4 when several robots play)",
    )
    parser.add_argument(
        "--record-hz", type=float, default=60.0, metavar="HZ",
        help="body poses sampled per simulated second for the recording (default 60; with "
        "--video at least the video's 30); a body's pose is written only when it moved",
    )
    parser.add_argument("--no-record", action="store_true", help="skip the .rrd recording")
    parser.add_argument("--json", action="store_true", help="print the results as JSON")
    parser.add_argument(
        "--workers",
        type=int,
        default=None,
        metavar="N",
        help="robots played at once, each in its own process (default: one per robot, at most "
        "the CPU count); 1 plays them one after the other",
    )
    parser.set_defaults(func=_run)


def _robots(args: argparse.Namespace, default: tuple[str, ...]) -> tuple[str, ...]:
    if not args.robot:
        return default
    robots = tuple(r.strip() for item in args.robot for r in item.split(",") if r.strip())
    for robot in robots:
        if robot not in ROBOT_CHOICES:
            raise CliError(f"unknown robot {robot!r}; choose from {', '.join(ROBOT_CHOICES)}")
    return tuple(dict.fromkeys(robots))


class ProgressBar:
    """One line on stderr per robot, redrawn in place on a terminal (one line per update when
    several robots play at once, so their lines do not overwrite each other)."""

    def __init__(
        self, label: str, stream: TextIO | None = None, width: int = 24, redraw: bool = True
    ) -> None:
        # Look sys.stderr up at call time: it is replaced under test capture and redirection.
        self.stream = stream if stream is not None else sys.stderr
        self.label, self.width = label, width
        self.tty = redraw and self.stream.isatty()
        self.start = time.perf_counter()
        self._last = ""

    def __call__(self, done: int, total: int, text: str) -> None:
        filled = int(self.width * done / max(total, 1))
        bar = "#" * filled + "-" * (self.width - filled)
        line = (
            f"[{self.label:>10}] |{bar}| {done}/{total} blocks  {text:<28.28}"
            f" {time.perf_counter() - self.start:6.1f} s"
        )
        if self.tty:
            self.stream.write("\r" + line)
        elif text != self._last:
            self.stream.write(line + "\n")
        self._last = text
        self.stream.flush()

    def finish(self, text: str) -> None:
        """End the line with the outcome."""
        if self.tty:
            self.stream.write("\n")
        self.stream.write(f"[{self.label:>10}] {text}\n")
        self.stream.flush()


def _run(args: argparse.Namespace) -> int:
    from scenarios.scenario import ScenarioError, load

    if args.seed is not None and args.seed < 0:
        raise CliError(f"--seed must be >= 0, got {args.seed}")
    if args.workers is not None and args.workers < 1:
        raise CliError(f"--workers must be at least 1, got {args.workers}")
    if not 0 < args.record_hz <= 1000:  # above the 500 Hz physics every step is recorded
        raise CliError(f"--record-hz must be in (0, 1000], got {args.record_hz:g}")
    try:
        base = load(args.scenario)
        base = base.with_overrides(prior=args.prior, seed=args.seed)
    except ScenarioError as exc:
        raise CliError(str(exc)) from exc
    robots = _robots(args, base.run_robots())
    out = args.out if args.out is not None else Path("out") / base.name
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise CliError(f"cannot create --out directory {str(out)!r}: {exc}") from exc

    workers = args.workers or min(len(robots), os.cpu_count() or 1)
    jobs = [
        PlayJob(base.with_overrides(robot=robot), out, args.video, not args.no_record, workers == 1,
                args.record_hz)
        for robot in robots
    ]
    if workers == 1:
        results = [play(job) for job in jobs]
    else:
        # Spawned, not forked: each worker opens its own EGL context for the video.
        context = multiprocessing.get_context("spawn")
        with ProcessPoolExecutor(max_workers=workers, mp_context=context) as pool:
            results = list(pool.map(play, jobs))
    if args.video and len(results) > 1:
        _side_by_side_video(results, out)
    if args.json:
        print(json.dumps({"scenario": base.name, "runs": results}, indent=2))
    else:
        print(side_by_side(base.name, results))
    return 0 if all(r["status"] == "ok" for r in results) else 1


@dataclass(frozen=True)
class PlayJob:
    """One robot's episode of a `run`, as handed to a worker process."""

    scenario: Any  # scenarios.scenario.Scenario, with its robot set
    out: Path
    video: bool
    record: bool
    redraw: bool  # progress redrawn in place (only when robots play one after the other)
    record_hz: float = 60.0  # body poses per simulated second in the recording


def play(job: PlayJob) -> dict[str, Any]:
    """Play one episode, write DIR/<robot>.json, and return its record."""
    from scenarios.episode import run_episode

    robot = job.scenario.robot
    bar = ProgressBar(robot, redraw=job.redraw)
    result = run_episode(
        job.scenario,
        rrd_path=job.out / f"{robot}.rrd" if job.record else None,
        video_path=job.out / f"{robot}.mp4" if job.video else None,
        progress=bar,
        record_hz=job.record_hz,
    )
    record = result.to_json()
    record["files"]["json"] = str(job.out / f"{robot}.json")
    (job.out / f"{robot}.json").write_text(json.dumps(record, indent=2) + "\n")
    bar.finish(
        f"{result.status}: built {result.built_goal or 'no goal'}, "
        f"{'success' if result.success else 'failure'} "
        f"({result.sim_seconds:.1f} s simulated, {result.wall_seconds:.1f} s wall)"
    )
    return record


def _side_by_side_video(results: list[dict[str, Any]], out: Path) -> None:
    """DIR/side-by-side.mp4: the robots' videos in one frame, in step, each labelled."""
    from scenarios.observers import ROBOT_LABELS
    from scenarios.side_by_side import SideBySideError, compose

    videos = [(ROBOT_LABELS.get(r["robot"], r["robot"]), r["files"]["video"])
              for r in results if r["files"].get("video")]
    try:
        path = compose(videos, out / "side-by-side.mp4")
    except SideBySideError as exc:
        print(f"no side-by-side video: {exc}", file=sys.stderr)
        return
    for r in results:
        r["files"]["side_by_side"] = str(path)


def _belief_text(belief: dict[str, float] | None) -> str:
    if not belief:
        return ""
    return " ".join(f"{g}={p:.2f}" for g, p in belief.items())


def side_by_side(name: str, runs: list[dict[str, Any]]) -> str:
    """A readable table: one column per robot, one row per step, then the outcome."""
    first = runs[0]
    prior = ", ".join(f"b({g})={p:.2f}" for g, p in first["prior"].items())
    header = (
        f"{name}: goals {', '.join(first['goals'])}; true goal {first['true_goal']}; {prior}; "
        f"human {first['human']}; seed {first['seed']}"
    )
    n_steps = max(len(r["steps"]) for r in runs)
    table: list[tuple[str, list[str]]] = []
    for i in range(n_steps):
        cells, actor = [], ""
        for run in runs:
            if i >= len(run["steps"]):
                cells.append("")
                continue
            step = run["steps"][i]
            actor = step["actor"]
            text = step["action"] or "abstains"
            if step["decision"] == "fault":
                text += " (failed)"
            if step["actor"] == "robot":
                text += f"  [{_belief_text(step['belief'])}]"
            cells.append(text)
        table.append((f"{i:<5}{actor:<7}", cells))
    width = max([30, *(len(c) + 2 for _, cells in table for c in cells)])
    lines = [header, f"{'step':<5}{'actor':<7}" + "".join(f"{r['robot']:<{width}}" for r in runs)]
    lines.extend(prefix + "".join(f"{c:<{width}}" for c in cells) for prefix, cells in table)
    outcome = []
    for run in runs:
        mark = "success" if run["success"] else "failure"
        text = f"{run['built_goal'] or 'none'} ({mark})"
        if run["status"] not in ("ok",):
            where = (run.get("error") or {}).get("where", "")
            text = f"{run['status']} at {where}" if where else run["status"]
        outcome.append(text)
    lines.append(f"{'built':<12}" + "".join(f"{c:<{width}}" for c in outcome))
    for run in runs:
        if run.get("error"):
            lines.append(f"{run['robot']}: {run['error']['type']}: {run['error']['message']}")
    files = sorted({str(Path(p).parent) for r in runs for p in r["files"].values()})
    lines.append(f"files in {', '.join(files)}")
    return "\n".join(lines)
