"""Benchmark `episode`: physical episode wall time with recording and video, against bare physics.

The corrigibility scenario's PPBR episode is played four ways (bare; with the .rrd recording;
with the MP4 video; with both) and each wall time is reported as a ratio to the bare episode
measured in the same run. With `--repeat N` each variant runs N times and the minimum counts.
The video's speed is given as frames per wall second: simulated seconds × 30 fps over the video
variant's wall time.
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path
from typing import Any

VARIANTS: tuple[tuple[str, bool, bool], ...] = (
    ("bare", False, False),
    ("recording", True, False),
    ("video", False, True),
    ("recording+video", True, True),
)


class BenchmarkError(RuntimeError):
    """An episode of the benchmark did not complete, so its time means nothing."""


def _time_variant(name: str, record: bool, video: bool, repeat: int, out: Path) -> dict[str, Any]:
    from scenarios.episode import run_episode
    from scenarios.scenario import load

    scenario = load("corrigibility").with_overrides(robot="ppbr")
    walls, sims, sizes = [], [], {}
    for i in range(repeat):
        rrd = out / f"{name}-{i}.rrd" if record else None
        mp4 = out / f"{name}-{i}.mp4" if video else None
        result = run_episode(scenario, rrd_path=rrd, video_path=mp4)
        if result.status != "ok":
            raise BenchmarkError(f"{name} episode ended with {result.status}: {result.error}")
        walls.append(result.wall_seconds)
        sims.append(result.sim_seconds)
        sizes = {k: Path(p).stat().st_size for k, p in result.files.items()}
    return {
        "wall_s": min(walls),
        "sim_s": sims[walls.index(min(walls))],
        "bytes": sizes,
    }


def run(args: argparse.Namespace) -> dict[str, Any]:
    """Time the four variants; print a table unless `args.json`."""
    repeat = getattr(args, "repeat", None) or 1
    import imageio_ffmpeg  # noqa: F401 - import costs are not the variants' costs
    import rerun  # noqa: F401
    import trimesh  # noqa: F401

    with tempfile.TemporaryDirectory(prefix="ppbr-bench-") as tmp:
        timings = {
            name: _time_variant(name, record, video, repeat, Path(tmp))
            for name, record, video in VARIANTS
        }
    bare = timings["bare"]["wall_s"]
    result: dict[str, Any] = {
        "scenario": "corrigibility (ppbr)",
        "repeat": repeat,
        "bare_wall_s": bare,
        "sim_s": timings["bare"]["sim_s"],
        "real_time_factor_bare": timings["bare"]["sim_s"] / bare,
        "variants": {
            name: {**t, "ratio_to_bare": t["wall_s"] / bare} for name, t in timings.items()
        },
    }
    from scenarios.video import FPS

    video_wall = timings["video"]["wall_s"]
    result["video_frames_per_wall_s"] = timings["video"]["sim_s"] * FPS / video_wall
    if not getattr(args, "json", False):
        print(f"episode benchmark: {result['scenario']}, min of {repeat} run(s)")
        print(f"{'variant':<18}{'wall s':>9}{'x bare':>9}{'sim s':>8}  files")
        for name, t in result["variants"].items():
            files = ", ".join(f"{k} {v / 1e6:.1f} MB" for k, v in t["bytes"].items())
            print(f"{name:<18}{t['wall_s']:>9.2f}{t['ratio_to_bare']:>9.2f}{t['sim_s']:>8.1f}  "
                  f"{files}")
        print(f"bare physics real-time factor: {result['real_time_factor_bare']:.1f}")
        print(f"video: {result['video_frames_per_wall_s']:.1f} frames ({FPS} fps of simulated "
              "time) per wall second")
    return result
