"""Where the wall time of one physical episode goes: physics, IK, perception, decisions, glue.

    python scripts/profile_episode.py [SCENARIO] [--robot ppbr] [--record] [--repeat 3]

Plays the scenario once to warm up (imports, first compiles), then `--repeat` times with a
stopwatch around a few entry points, and prints each group's exclusive time (a group's time
minus the groups called inside it: a perception's settle steps count as physics) for the
fastest run. Physics is `mj_step` and the open-loop runs (`mujoco.rollout` over the arm's
paths, the hand's segments, the waits). "Python glue" is the rest of the episode: the
planner's path following, the hand, settling checks, the turn loop. The stopwatches cost
about 1 us per call, counted in the group they wrap.
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from collections import Counter
from collections.abc import Callable
from pathlib import Path
from typing import Any

GLUE = "Python glue (planner, hand, settling, loop)"
PHYSICS = "physics (mj_step, rollout)"


class Stopwatches:
    """Exclusive time per group, over nested calls of wrapped functions."""

    def __init__(self) -> None:
        self.totals: Counter[str] = Counter()
        self.calls: Counter[str] = Counter()
        self._children: list[float] = []  # per open call: time spent in wrapped callees

    def wrap(self, group: str, fn: Callable[..., Any]) -> Callable[..., Any]:
        def timed(*args: Any, **kwargs: Any) -> Any:
            self._children.append(0.0)
            start = time.perf_counter()
            try:
                return fn(*args, **kwargs)
            finally:
                elapsed = time.perf_counter() - start
                inner = self._children.pop()
                self.totals[group] += elapsed - inner
                self.calls[group] += 1
                if self._children:
                    self._children[-1] += elapsed

        return timed


def instrument(watches: Stopwatches) -> None:
    """Wrap the entry points of each group (module attributes, so every caller sees them)."""
    import mujoco

    import planner.trajectory
    import ppbr.policies
    import scenarios.observers
    import scenarios.recording
    import sim.perception
    import sim.world

    mujoco.mj_step = watches.wrap(PHYSICS, mujoco.mj_step)
    roll = sim.world.World._roll
    sim.world.World._roll = watches.wrap(PHYSICS, roll)  # type: ignore[method-assign]
    ik = planner.trajectory.ArmIk
    ik.solve = watches.wrap("IK solves (mink + daqp)", ik.solve)  # type: ignore[method-assign]
    planner.trajectory.line = watches.wrap("tool paths (besides IK)", planner.trajectory.line)
    sim.perception.perceive = watches.wrap("perception", sim.perception.perceive)
    for cls in (ppbr.policies.LevelHuman, ppbr.policies.NoisyHuman, ppbr.policies.ScriptedHuman):
        cls.act = watches.wrap("decisions (ppbr)", cls.act)  # type: ignore[method-assign]
    robot = ppbr.policies.LevelRobot
    robot.respond = watches.wrap("decisions (ppbr)", robot.respond)  # type: ignore[method-assign]
    observer = scenarios.observers.RecordingObserver
    for name in ("notify", "close"):
        setattr(observer, name, watches.wrap("recording (main thread)", getattr(observer, name)))
    recorder = scenarios.recording.Recorder
    recorder.__init__ = watches.wrap(  # type: ignore[method-assign]
        "recording (main thread)", recorder.__init__)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenario", nargs="?", default="corrigibility")
    parser.add_argument("--robot", default="ppbr")
    parser.add_argument("--record", action="store_true", help="with the .rrd recording")
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()
    os.environ.setdefault("MUJOCO_GL", "egl")
    from scenarios.episode import run_episode
    from scenarios.scenario import load

    scenario = load(args.scenario).with_overrides(robot=args.robot)
    watches = Stopwatches()
    instrument(watches)
    best: tuple[float, Counter[str], Counter[str], float] | None = None
    with tempfile.TemporaryDirectory() as tmp:
        for i in range(args.repeat + 1):
            watches.totals.clear()
            watches.calls.clear()
            rrd = Path(tmp) / f"{i}.rrd" if args.record else None
            start = time.perf_counter()
            result = run_episode(scenario, rrd_path=rrd)
            wall = time.perf_counter() - start
            if i > 0 and (best is None or wall < best[0]):
                best = (wall, Counter(watches.totals), Counter(watches.calls), result.sim_seconds)
    assert best is not None
    wall, totals, calls, sim = best
    totals[GLUE] = wall - sum(totals.values())
    print(f"{args.scenario} ({args.robot}{', recording' if args.record else ''}): {sim:.1f} s "
          f"simulated in {wall:.3f} s wall (fastest of {args.repeat}; real-time factor "
          f"{sim / wall:.1f})")
    print(f"| {'where':44} | {'calls':>6} | {'wall s':>7} | {'share':>6} |")
    print(f"|{'-' * 46}|{'-' * 8}|{'-' * 9}|{'-' * 8}|")
    for name, seconds in totals.most_common():
        count = str(calls[name]) if name in calls else ""
        print(f"| {name:44} | {count:>6} | {seconds:7.3f} | {100 * seconds / wall:5.1f}% |")


if __name__ == "__main__":
    main()
