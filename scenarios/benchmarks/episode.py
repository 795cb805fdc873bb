"""Benchmark `episode`: physical episode wall time with recording and video, against bare physics.

The corrigibility scenario's PPBR episode is played four ways (bare; with the .rrd recording;
with the MP4 video; with both) and each wall time is reported as a ratio to the bare episode
measured in the same run. A bare and a recorded episode are played first, untimed: the first
episode of a process pays for imports, the scene's compilation and the writer's start (0.7 s
bare instead of 0.33 here). With `--repeat N` the variants run in N rounds: each round plays
`SHORT_PAIRS` bare-and-recording pairs and each video variant once, in an order that turns
round from pair to pair and round to round (`_round_order`). The fastest run of a variant
counts; the "paired" column is the median of a variant's time over bare's: the recording's
over the bare run of its own pair, a video variant's over the median bare run of its round,
which a slow moment of the machine moves less (the recording's quartiles, printed below the
table and `paired_ratio_quartiles` in the JSON, show how far the pairs spread); the "+ms"
column is the median of the same pairs' differences, what the variant costs an episode; a line
below the table splits the recording's into CPU time in the episode's process and the rest
(`paired_extra_cpu_s_median` in the JSON), another into the time outside the episode's loop,
mostly its file's close, and in it (`paired_outside_loop_s_median`). A wall time is the whole
`run_episode` call, files closed.
The video's speed is given as frames per wall second: simulated seconds × 30 fps over the video
variant's wall time. Beside the bare real-time factor stands the same run's ceiling: simulated
seconds over the time the fastest bare episode spent inside `mj_step` (MuJoCo's step timer).
A loaded machine lowers both; the share between them says how much of the loop is physics.
Each run also reads the host's steal time (`scenarios.benchmarks.host`): what the host of a
virtual machine withheld from a median bare run, and from the recording's runs beyond their
bare runs' (`bare_steal_s_median`, `paired_extra_steal_s_median`), says when the figures
describe a busy host more than the code. A recorded run also reads its writer process's CPU
time (`writer_cpu_s_mean`): the work the recording does on another CPU, which the episode's own
CPU time does not count. The last line holds the figures against their targets (`TARGETS`,
`targets` in the JSON): each figure, its limit and whether it was met.
Each run's wall time goes to stderr as it ends (a sitting with `--repeat 3` takes minutes).
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from scenarios.benchmarks.host import host_steal_s, process_cpu_s
from scenarios.events import EpisodeEnded, EpisodeStarted

VARIANTS: tuple[tuple[str, bool, bool], ...] = (
    ("bare", False, False),
    ("recording", True, False),
    ("video", False, True),
    ("recording+video", True, True),
)


class BenchmarkError(RuntimeError):
    """An episode of the benchmark did not complete, so its time means nothing."""


class PhysicsClock:
    """An observer that reads, once the episode is over, the wall time MuJoCo spent in
    `mj_step` (its own step timer). It asks for no ticks, so the episode runs as it would
    without it."""

    def __init__(self) -> None:
        self._data: Any = None
        self.step_s: float | None = None

    def notify(self, event: Any) -> None:  # at every tick of a recorded or filmed episode
        if isinstance(event, EpisodeStarted) and event.physics is not None:
            self._data = event.physics.data
        elif isinstance(event, EpisodeEnded) and self._data is not None:
            import mujoco

            self.step_s = float(self._data.timer[mujoco.mjtTimer.mjTIMER_STEP].duration)

    def close(self) -> None:
        self._data = None


def _time_once(name: str, record: bool, video: bool, i: int, out: Path) -> dict[str, Any]:
    """One episode of a variant: the wall time of the whole call (the files are complete when
    it returns; the episode's own wall_seconds stops before the observers close them)."""
    from scenarios.episode import run_episode
    from scenarios.scenario import load

    scenario = load("corrigibility").with_overrides(robot="ppbr")
    rrd = out / f"{name}-{i}.rrd" if record else None
    mp4 = out / f"{name}-{i}.mp4" if video else None
    clock = PhysicsClock()
    writer = _process_writer() if record else None
    writer_cpu = process_cpu_s(writer.pid) if writer is not None and writer.pid else None
    steal = host_steal_s()
    cpu, start = time.process_time(), time.perf_counter()
    result = run_episode(scenario, rrd_path=rrd, video_path=mp4, extra_observers=[clock])
    wall, cpu = time.perf_counter() - start, time.process_time() - cpu
    steal_after = host_steal_s()
    writer_after = (process_cpu_s(writer.pid) if writer is not None and writer.pid
                    and writer.alive else None)  # the same writer: not one started since
    if result.status != "ok":
        raise BenchmarkError(f"{name} episode ended with {result.status}: {result.error}")
    return {"wall_s": wall, "cpu_s": cpu, "episode_loop_s": result.wall_seconds,
            "sim_s": result.sim_seconds, "mj_step_s": clock.step_s,
            "steal_s": (round(steal_after - steal, 6)  # clock ticks: no float residue
                        if steal is not None and steal_after is not None else None),
            "writer_cpu_s": (round(writer_after - writer_cpu, 6)
                             if writer_cpu is not None and writer_after is not None else None),
            "bytes": {k: Path(p).stat().st_size for k, p in result.files.items()}}


def _process_writer() -> Any:
    """The recordings' writer (started if it is not yet: a recorded episode starts it anyway);
    its `pid` is None where recordings are written on a thread of this process."""
    from scenarios.recording_writer import writer

    return writer()


SHORT_PAIRS = 4
"""Bare-and-recording pairs per round. They take under a second each, the video variants
15 s: more pairs cost little and steady the recording's paired ratio, which the machine's
moods (its bare episodes ranged 0.31-0.52 s in one sitting) move by more than the 5 % it
is held to."""


def _round_order(i: int) -> list[tuple[str, int]]:
    """Round i's episodes as (variant, pair): the short pairs, each the other way round from
    the last, then the video variants; odd rounds start with the video variants and play
    them the other way round. An episode ran a few ms faster straight after another than
    first (recording minus bare, 12 pairs each way in one sitting: 1.3 ms with bare first,
    10.5 ms with recording first), so a fixed order would credit one variant with the other's
    warm-up."""
    short = []
    for k in range(SHORT_PAIRS):
        pair = ["bare", "recording"] if (i * SHORT_PAIRS + k) % 2 == 0 else ["recording", "bare"]
        short += [(name, k) for name in pair]
    long = [("video", -1), ("recording+video", -1)]
    return short + long if i % 2 == 0 else long[::-1] + short


def _progress(line: str) -> None:
    """A line on stderr as each run ends (a sitting takes minutes; stdout keeps the table or
    the JSON alone)."""
    print(f"episode bench: {line}", file=sys.stderr, flush=True)


def _time_variants(repeat: int, out: Path) -> dict[str, list[dict[str, Any]]]:
    """Every variant's runs in each of `repeat` rounds (`_round_order`), so that a change of
    the machine's load falls on all of them; each run is kept with its round and pair."""
    flags = {name: (record, video) for name, record, video in VARIANTS}
    runs: dict[str, list[dict[str, Any]]] = {name: [] for name, _, _ in VARIANTS}
    for name, record, video in VARIANTS[:2]:  # warm-up, untimed
        run = _time_once(name, record, video, -1, out)
        _progress(f"warm-up, {name} (not counted): {run['wall_s']:.2f} s")
    total = repeat * len(_round_order(0))
    count = 0
    for i in range(repeat):
        for name, pair in _round_order(i):
            run = _time_once(name, *flags[name], count, out)
            runs[name].append({**run, "round": i, "pair": pair})
            count += 1
            which = f" (pair {pair + 1})" if pair >= 0 else ""
            _progress(f"{count}/{total}, round {i + 1}/{repeat}, {name}{which}: "
                      f"{run['wall_s']:.2f} s")
    return runs


def _fastest(runs: list[dict[str, Any]]) -> dict[str, Any]:
    """A variant's fastest run (without its place in the rounds), and every run's time."""
    best = min(runs, key=lambda r: r["wall_s"])
    return {**{k: v for k, v in best.items() if k not in ("round", "pair")},
            "walls_s": [r["wall_s"] for r in runs]}


def _references(runs: list[dict[str, Any]],
                bare: list[dict[str, Any]]) -> list[list[dict[str, Any]]]:
    """Each of a variant's runs' bare references: a run of a pair has the bare run of that
    pair, a video variant's run the bare runs of its round (their median is its reference)."""
    of_pair = {(b["round"], b["pair"]): b for b in bare}
    return [[of_pair[run["round"], run["pair"]]] if run["pair"] >= 0 else
            [b for b in bare if b["round"] == run["round"]] for run in runs]


def _paired_summary(runs: list[dict[str, Any]], bare: list[dict[str, Any]]) -> dict[str, Any]:
    """A variant's runs against their bare references (`_references`), as medians over the
    runs:

    - `paired_ratio_median`: of wall time over the reference's;
    - `paired_ratio_quartiles`: the ratios' first and third quartiles, the middle half of the
      pairs (a sitting's median moved 0.99-1.09 between sittings of the same code here);
    - `paired_extra_s_median`: of the wall-time differences, what the variant costs an
      episode (a recording's cost is nearly fixed, so this moves less with the machine's
      speed than the ratio does);
    - `paired_extra_cpu_s_median`: of the differences in the process's CPU time, the part of
      that cost spent computing in the episode's process (the rest is waiting for the
      recording's writer, or time the machine did not give it);
    - `paired_outside_loop_s_median`: of the differences in time outside the episode's loop
      (the whole call less the loop's `wall_seconds`: making the world and observers before
      it, closing the observers after it), for a recording mostly the wait for its writer to
      finish the file;
    - `paired_extra_steal_s_median`: of the differences in the host's steal time over all
      CPUs (`scenarios.benchmarks.host`), how much more time the host withheld from the
      variant's runs than from their bare runs (None where the system does not say)."""
    references = _references(runs, bare)

    def paired(key: str) -> list[tuple[float, float]]:
        return [(run[key], statistics.median(b[key] for b in reference))
                for run, reference in zip(runs, references, strict=True)]

    pairs = paired("wall_s")
    stolen = _every([*runs, *bare], "steal_s") is not None
    ratios = [wall / reference for wall, reference in pairs]
    q1, _, q3 = (statistics.quantiles(ratios, n=4, method="inclusive") if len(ratios) > 1
                 else ratios * 3)
    return {"paired_ratio_median": statistics.median(ratios),
            "paired_ratio_quartiles": [q1, q3],
            "paired_extra_s_median": statistics.median(wall - ref for wall, ref in pairs),
            "paired_extra_cpu_s_median": statistics.median(
                cpu - ref for cpu, ref in paired("cpu_s")),
            "paired_outside_loop_s_median": statistics.median(
                (wall - loop) - (ref_wall - ref_loop) for (wall, ref_wall), (loop, ref_loop)
                in zip(pairs, paired("episode_loop_s"), strict=True)),
            "paired_extra_steal_s_median": statistics.median(
                steal - ref for steal, ref in paired("steal_s")) if stolen else None}


def _every(runs: list[dict[str, Any]], key: str) -> list[float] | None:
    """Every run's `key`, or None where any run has none (the system does not say, or the
    run had no writer)."""
    values = [r.get(key) for r in runs]
    return None if None in values else [float(v) for v in values if v is not None]


def _median_steal(runs: list[dict[str, Any]]) -> float | None:
    """The median of the runs' steal time (None where any run has none)."""
    steals = _every(runs, "steal_s")
    return statistics.median(steals) if steals else None


def _mean_writer_cpu(runs: list[dict[str, Any]]) -> float | None:
    """The mean of the runs' writer CPU time (a mean, not a median: each run's is counted in
    clock ticks, 10 ms here, against ~80 ms a recording); None where any run has none."""
    cpus = _every(runs, "writer_cpu_s")
    return statistics.fmean(cpus) if cpus else None


def _recording_paired_ratio(result: dict[str, Any]) -> float | None:
    return float(result["variants"]["recording"]["paired_ratio_median"])


def _rrd_mb(result: dict[str, Any]) -> float | None:
    size = result["variants"]["recording"]["bytes"].get("rrd")
    return None if size is None else size / 1e6


def _top_level(key: str) -> Callable[[dict[str, Any]], float | None]:
    """A reader of the result's own `key` (None where the run lacks it)."""
    def read(result: dict[str, Any]) -> float | None:
        value = result.get(key)
        return None if value is None else float(value)
    return read


@dataclass(frozen=True)
class Target:
    """A figure the benchmark is held to: `read` from the result, at most or at least `limit`;
    `key` names it in the JSON's `targets`."""

    key: str
    label: str
    at_most: bool
    limit: float
    read: Callable[[dict[str, Any]], float | None]
    unit: str = ""
    digits: int = 1  # of the figure as printed


TARGETS: tuple[Target, ...] = (
    Target("recording_paired_ratio", "recording over bare (paired median)", True, 1.05,
           _recording_paired_ratio, "x", 3),
    Target("rrd_mb", "the recording's .rrd", True, 2.0, _rrd_mb, " MB", 2),
    Target("real_time_factor_bare", "bare real-time factor (fastest run)", False, 90.0,
           _top_level("real_time_factor_bare")),
    Target("video_frames_per_wall_s", "video frames per wall second", False, 60.0,
           _top_level("video_frames_per_wall_s")),
)
"""The targets set for the recorded, bare and video episode: the recording's paired median,
not its fastest run over the fastest bare, because a sitting's fastest runs can come from a
moment the host sped up (a recorded run beating every bare run)."""


def _targets(result: dict[str, Any]) -> dict[str, dict[str, Any]]:
    """Each target's figure, limit and whether the figure meets it (None: no figure)."""
    checked = {}
    for target in TARGETS:
        value = target.read(result)
        met = None if value is None else (value <= target.limit if target.at_most
                                          else value >= target.limit)
        checked[target.key] = {"value": value, "limit": target.limit,
                               "at_most": target.at_most, "met": met}
    return checked


def _targets_line(checked: dict[str, dict[str, Any]]) -> str:
    """One line: each target, its figure and whether it was met."""
    parts = []
    for target in TARGETS:
        entry = checked[target.key]
        sign = "<=" if target.at_most else ">="
        figure = ("no figure" if entry["value"] is None else
                  f"{entry['value']:.{target.digits}f}{target.unit}")
        verdict = "" if entry["met"] is None else ", met" if entry["met"] else ", missed"
        parts.append(f"{target.label} {sign} {target.limit:g}{target.unit}: {figure}{verdict}")
    return "targets: " + "; ".join(parts)


def _mj_step_factor(timing: dict[str, Any]) -> float | None:
    """Simulated seconds over the seconds spent in mj_step (None without MuJoCo's timer)."""
    step_s = timing.get("mj_step_s")
    return timing["sim_s"] / step_s if step_s else None


def run(args: argparse.Namespace) -> dict[str, Any]:
    """Time the four variants; print a table unless `args.json`."""
    repeat = getattr(args, "repeat", None) or 1
    import imageio_ffmpeg  # noqa: F401 - import costs are not the variants' costs
    import rerun  # noqa: F401
    import trimesh  # noqa: F401

    with tempfile.TemporaryDirectory(prefix="ppbr-bench-") as tmp:
        runs = _time_variants(repeat, Path(tmp))
    timings = {name: _fastest(done) for name, done in runs.items()}
    bare = timings["bare"]["wall_s"]
    result: dict[str, Any] = {
        "scenario": "corrigibility (ppbr)",
        "repeat": repeat,
        "bare_wall_s": bare,
        "sim_s": timings["bare"]["sim_s"],
        "real_time_factor_bare": timings["bare"]["sim_s"] / bare,
        # The ceiling in the same run: the fastest bare run's time inside mj_step alone. The
        # machine's load moves both; their ratio, the loop's share in physics, moves less.
        "real_time_factor_mj_step": _mj_step_factor(timings["bare"]),
        # what the host withheld from a median bare run: near 0 on a machine of its own
        "bare_steal_s_median": _median_steal(runs["bare"]),
        "variants": {
            name: {**t, "ratio_to_bare": t["wall_s"] / bare,
                   **_paired_summary(runs[name], runs["bare"]),
                   "writer_cpu_s_mean": _mean_writer_cpu(runs[name])}
            for name, t in timings.items()
        },
    }
    from scenarios.video import FPS

    video_wall = timings["video"]["wall_s"]
    result["video_frames_per_wall_s"] = timings["video"]["sim_s"] * FPS / video_wall
    result["targets"] = _targets(result)
    if not getattr(args, "json", False):
        print(f"episode benchmark: {result['scenario']}, {repeat} round(s) of "
              f"{SHORT_PAIRS} bare-and-recording pairs and each video variant once; the "
              "fastest run of each")
        print(f"{'variant':<18}{'wall s':>9}{'x bare':>9}{'paired':>9}{'+ms':>9}{'sim s':>8}"
              "  files")
        for name, t in result["variants"].items():
            files = ", ".join(f"{k} {v / 1e6:.1f} MB" for k, v in t["bytes"].items())
            print(f"{name:<18}{t['wall_s']:>9.2f}{t['ratio_to_bare']:>9.3f}"
                  f"{t['paired_ratio_median']:>9.3f}{1e3 * t['paired_extra_s_median']:>9.1f}"
                  f"{t['sim_s']:>8.1f}  {files}")
        recording = result["variants"]["recording"]
        low, high = recording["paired_ratio_quartiles"]
        print(f"recording: the middle half of its {len(runs['recording'])} pairs ran "
              f"{low:.3f}-{high:.3f}x their bare runs")
        extra, cpu = recording["paired_extra_s_median"], recording["paired_extra_cpu_s_median"]
        print(f"recording: of its {1e3 * extra:+.1f} ms, {1e3 * cpu:+.1f} ms of CPU time in the "
              f"episode's process (the rest, {1e3 * (extra - cpu):+.1f} ms, waiting for its "
              "writer or not given the CPU)")
        outside = recording["paired_outside_loop_s_median"]
        print(f"recording: {1e3 * outside:+.1f} ms of it outside the episode's loop (its "
              f"observer made before, its file closed after), {1e3 * (extra - outside):+.1f} ms "
              "in the loop")
        writer_cpu = recording["writer_cpu_s_mean"]
        if writer_cpu is not None:
            print(f"recording: its writer process used {1e3 * writer_cpu:.0f} ms of CPU time a "
                  f"recording (the mean of {len(runs['recording'])} runs; on another CPU where "
                  "there is one), beside the CPU time in the episode's process above")
        ceiling = result["real_time_factor_mj_step"]
        share = (f" (mj_step alone: {ceiling:.1f}; the episode spends "
                 f"{100 * result['real_time_factor_bare'] / ceiling:.0f}% of its wall time in it)"
                 if ceiling else "")
        print(f"bare physics real-time factor: {result['real_time_factor_bare']:.1f}{share}")
        bare_steal, extra_steal = (result["bare_steal_s_median"],
                                   recording["paired_extra_steal_s_median"])
        if bare_steal is not None and extra_steal is not None:
            print(f"host: withheld {1e3 * bare_steal:.0f} ms of CPU time (steal, all CPUs) "
                  f"from a median bare run, {1e3 * extra_steal:+.0f} ms from the recording's "
                  "runs against their bare runs (where these are not near 0, the host was "
                  "busy and the ratios say more about it than about the code)")
        print(f"video: {result['video_frames_per_wall_s']:.1f} frames ({FPS} fps of simulated "
              "time) per wall second")
        print(_targets_line(result["targets"]))
    return result
