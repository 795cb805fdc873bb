"""`ppbr-sim run SCENARIO`: play a scenario in physics, record it, optionally film it.

Writes DIR/<robot>.rrd (Rerun), DIR/<robot>.json and, with --video, DIR/<robot>.mp4 (and
DIR/side-by-side.mp4 when several robots play); with no --robot it plays the scenario's
`robots` list (corrigibility: IOC and PPBR) and prints them side by side.
"""

from __future__ import annotations

import argparse
import contextlib
import ctypes
import multiprocessing
import multiprocessing.connection
import multiprocessing.process
import os
import signal
import sys
import threading
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from ppbr.policies import ROBOTS
from scenarios.commands.run_play import (
    InterruptOnce,
    PlayJob,
    json_path,
    missing_record,
    play,
    read_record,
)
from scenarios.journal import (
    JOURNAL_SUFFIX,
    check_writable,
    dumps,
)
from scenarios.observers import DEFAULT_RECORD_HZ
from scenarios.parsing import CliError, check_count, check_seed, parse_noise, shown
from sim.layout import GRIPPERS

ROBOT_CHOICES = ROBOTS
MAX_RECORD_HZ = 1000.0
"""Above the physics rate (333 Hz at 3 ms) every step is recorded anyway."""


def register(sub: argparse._SubParsersAction) -> None:
    parser = sub.add_parser(
        "run",
        help="play a scenario in physics: Rerun recording, JSON record, optional MP4",
        description="Play a scenario (a shipped name such as 'corrigibility', or a TOML path) in "
        "MuJoCo: the simulated human places through its hand, the robot perceives, infers and "
        "places with the arm. Writes DIR/<robot>.rrd and DIR/<robot>.json (and DIR/<robot>.mp4 "
        "with --video), and DIR/<robot>.steps.jsonl as it goes: one flushed JSON line per turn, "
        "so a killed run still leaves what it did. Everything (the scenario file, its options, "
        "the arguments, DIR) is checked before the simulation starts. DIR that already holds "
        "results is refused unless --force. Ctrl-C (or SIGTERM) stops every robot within "
        "seconds; each unfinished episode's JSON then says status \"interrupted\" and where.",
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
        help="output directory (default: out/<scenario name>); must not hold an earlier "
        "run's results unless --force",
    )
    parser.add_argument(
        "--force", action="store_true",
        help="replace the results of an earlier run in DIR (its <robot>.json, .rrd, .mp4 and "
        ".steps.jsonl files, removed before this run starts); without it such a DIR is refused",
    )  # fmt: skip
    parser.add_argument(
        "--gripper", choices=GRIPPERS, default=None,
        help="the robot's end effector (default: the scenario's, else jaws); suction also "
        "places cells with neighbours across both horizontal axes",
    )
    parser.add_argument(
        "--human-noise", default=None, metavar="MM[,DEG]",
        help="the human hand's motor noise: σ of each release's position error (mm) and of "
        "its yaw (degrees; default the same number); overrides the scenario's [human_motor]",
    )
    parser.add_argument(
        "--video", action="store_true",
        help="also render DIR/<robot>.mp4 (and DIR/side-by-side.mp4 when several robots play)",
    )
    parser.add_argument(
        "--record-hz", type=float, default=DEFAULT_RECORD_HZ, metavar="HZ",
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
    if not robots:
        raise CliError(
            f"--robot names no robot (got {shown(','.join(args.robot))}); choose from "
            f"{', '.join(ROBOT_CHOICES)}"
        )
    for robot in robots:
        if robot not in ROBOT_CHOICES:
            raise CliError(
                f"--robot: unknown robot {shown(robot)}; choose from {', '.join(ROBOT_CHOICES)}"
            )
    return tuple(dict.fromkeys(robots))


INTERRUPTED_EXIT = 130
"""Exit status of a worker (and of the command) stopped by SIGINT or SIGTERM (128 + SIGINT)."""
STOP_GRACE_S = 10.0
"""After an interrupt, seconds a worker gets to record its episode as interrupted and close
its recording before it is killed."""
PARENT_POLL_S = 0.5
"""How often a worker checks that the process that started it is still alive."""
ORPHAN_GRACE_S = 10.0
"""Seconds an orphaned worker gets to write its interrupted record before it exits anyway."""
PR_SET_PDEATHSIG = 1
"""Linux prctl option: the signal the kernel sends a process when its parent dies."""
RESULT_SUFFIXES: tuple[str, ...] = (".json", ".rrd", ".mp4", JOURNAL_SUFFIX)
"""The files a run writes per robot: DIR/<robot><suffix>."""


def _run(args: argparse.Namespace) -> int:
    jobs, out, workers, name = _validated(args)
    _prepare_out(out, args.force)
    with _sigterm_interrupts():
        try:
            if workers == 1:
                for job in jobs:
                    play(job)
            else:
                _play_in_workers(jobs, workers)
        except KeyboardInterrupt:
            results = [r for r in map(read_record, jobs) if r is not None]
            if args.json:
                print(dumps({"scenario": name, "runs": results}))
            elif results:
                print(side_by_side(name, results))
            unplayed = [j.scenario.robot for j in jobs if not json_path(j).exists()]
            if unplayed:
                print(f"not played (interrupted first): {', '.join(unplayed)}", file=sys.stderr)
            raise
    results = [read_record(job) or missing_record(job) for job in jobs]
    if args.video and len(results) > 1:
        _side_by_side_video(results, out)
    if args.json:
        print(dumps({"scenario": name, "runs": results}))
    else:
        print(side_by_side(name, results))
    return 0 if all(r["status"] == "ok" for r in results) else 1


def _validated(args: argparse.Namespace) -> tuple[list[PlayJob], Path, int, str]:
    """Every argument and the whole scenario checked, before anything is written or run."""
    from scenarios.scenario import ScenarioError, check_players, load

    check_seed(args.seed, "--seed")
    check_count(args.workers, "--workers", 1)
    if not 0 < args.record_hz <= MAX_RECORD_HZ:
        raise CliError(f"--record-hz must be in (0, {MAX_RECORD_HZ:g}], got {args.record_hz:g}")
    try:
        base = load(args.scenario)
        noise = parse_noise(args.human_noise) if args.human_noise is not None else None
        base = base.with_overrides(prior=args.prior, seed=args.seed, gripper=args.gripper,
                                   human_noise=noise)
        robots = _robots(args, base.run_robots())
        scenarios = [base.with_overrides(robot=robot) for robot in robots]
        for scenario in scenarios:  # a --robot the file's own check did not cover
            check_players(scenario, robots=(scenario.robot,))
    except ScenarioError as exc:
        raise CliError(str(exc)) from exc
    out = args.out if args.out is not None else Path("out") / base.name
    workers = min(args.workers or os.cpu_count() or 1, len(robots))
    jobs = [
        PlayJob(scenario, out, args.video, not args.no_record, workers == 1, args.record_hz)
        for scenario in scenarios
    ]
    return jobs, out, workers, base.name


def _prepare_out(out: Path, force: bool) -> None:
    """Create DIR and prove it writable before any work; refuse to mix with earlier results
    unless --force, which removes them first (so no new partial file sits beside an old one)."""
    try:
        if out.exists() and not out.is_dir():
            raise CliError(f"--out {shown(str(out))} exists and is not a folder")
        out.mkdir(parents=True, exist_ok=True)
        check_writable(out)
    except (OSError, ValueError) as exc:
        reason = getattr(exc, "strerror", None) or str(exc)
        raise CliError(f"--out {shown(str(out))} cannot be written: {reason}") from None
    old = [
        out / f"{robot}{suffix}"
        for robot in ROBOT_CHOICES
        for suffix in RESULT_SUFFIXES
        if (out / f"{robot}{suffix}").exists()
    ]
    if old and not force:
        names = ", ".join(p.name for p in old[:4]) + (", ..." if len(old) > 4 else "")
        raise CliError(
            f"--out {shown(str(out))} already holds the results of a run ({names}); pass "
            "--force to replace them, or choose another --out"
        )
    for path in old:
        try:
            path.unlink()
        except OSError as exc:
            raise CliError(f"--force: cannot remove {shown(str(path))}: {exc.strerror}") from None


@contextlib.contextmanager
def _sigterm_interrupts() -> Iterator[None]:
    """SIGTERM stops the run like Ctrl-C (main thread only: signals are set there)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signal.SIGTERM, _raise_interrupt)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


def _raise_interrupt(signum: int, frame: Any) -> None:
    raise KeyboardInterrupt


def _play_in_workers(jobs: list[PlayJob], workers: int) -> None:
    """Each job in its own spawned process, at most `workers` at once. Each worker writes its
    own JSON; on an interrupt every running worker is told to stop (SIGINT), given
    STOP_GRACE_S to record its episode as interrupted, then killed; none outlives the run."""
    from scenarios.video import render_environment

    # Spawned, not forked: each worker opens its own EGL context for the video.
    context = multiprocessing.get_context("spawn")
    environment = render_environment((os.cpu_count() or 1) / workers)
    pending = list(jobs)
    running: list[multiprocessing.process.BaseProcess] = []
    try:
        while pending or running:
            while pending and len(running) < workers:
                job = pending.pop(0)
                process = context.Process(
                    target=_worker_main, args=(job, os.getpid(), environment),
                    name=f"ppbr-run-{job.scenario.robot}",
                )  # fmt: skip
                process.start()
                running.append(process)
            multiprocessing.connection.wait([p.sentinel for p in running], timeout=1.0)
            for finished in [p for p in running if not p.is_alive()]:
                finished.join()
                running.remove(finished)
    except BaseException:
        _stop(running)
        raise


def _stop(processes: list[multiprocessing.process.BaseProcess]) -> None:
    """SIGINT each live worker, wait up to STOP_GRACE_S, kill what is left (a second Ctrl-C
    kills at once)."""
    for process in processes:
        if process.is_alive() and process.pid is not None:
            with contextlib.suppress(ProcessLookupError):
                os.kill(process.pid, signal.SIGINT)
    deadline = time.monotonic() + STOP_GRACE_S
    try:
        for process in processes:
            process.join(max(0.0, deadline - time.monotonic()))
    except KeyboardInterrupt:
        pass
    for process in processes:
        if process.is_alive():
            process.kill()
        process.join()


def _worker_main(job: PlayJob, parent: int, environment: dict[str, str] | None = None) -> None:
    """A worker: stops (recording its episode as interrupted) at SIGINT or SIGTERM, and when
    the process that started it dies, whatever killed that one. `environment`: variables it
    sets before it renders (`scenarios.video.render_environment`), where the user has not."""
    for name, value in (environment or {}).items():
        os.environ.setdefault(name, value)
    handler = InterruptOnce()
    signal.signal(signal.SIGINT, handler)
    signal.signal(signal.SIGTERM, handler)
    _die_with_parent(parent)
    try:
        play(job)
    except KeyboardInterrupt:
        sys.exit(INTERRUPTED_EXIT)


def _die_with_parent(parent: int) -> None:
    """Ask the kernel for SIGINT when the parent dies (Linux), and watch for it from a thread
    everywhere: the thread interrupts the worker, and exits it after ORPHAN_GRACE_S."""
    if sys.platform.startswith("linux"):
        with contextlib.suppress(OSError, AttributeError):
            ctypes.CDLL(None, use_errno=True).prctl(PR_SET_PDEATHSIG, int(signal.SIGINT), 0, 0, 0)
    threading.Thread(target=_watch_parent, args=(parent,), daemon=True).start()


def _watch_parent(parent: int) -> None:
    while os.getppid() == parent:
        time.sleep(PARENT_POLL_S)
    os.kill(os.getpid(), signal.SIGINT)
    time.sleep(ORPHAN_GRACE_S)
    os._exit(INTERRUPTED_EXIT)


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
