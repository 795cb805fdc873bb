"""Benchmark `sweep`: physical episodes per wall second with 1 and 2 workers, for the process
pool and for Ray, as ratios measured in one run.

Every configuration plays the same EPISODES jobs (same seeds, so the same episodes). Two rates:
- steady: (N - W) / (t_N - t_W), t_i the time of the i-th result, W the workers: the rate once
  every worker has its imports done and one episode behind it (neither start-up nor the first
  episode's imports count; unbiased for W > 1, where results arrive in waves);
- cold: N / the whole call's wall, start-up (spawning, imports, starting Ray) included.
Targets: pool steady rate with 2 workers >= 1.7x one (on this 2-core machine); Ray's time per
episode at most 10 % above the pool's, at the same worker count. On a shared machine the rates
move with the neighbours' load (reported before and after), so each configuration also reports
its dispatch overhead, which the load moves much less: the wall time per episode between
results (W / steady rate) beyond the episodes' own wall time measured inside the workers, as
a fraction of the latter.
"""

from __future__ import annotations

import argparse
import os
import time
from typing import Any

SCALING_TARGET = 1.7  # 2 workers against 1 on 2 cores: 85 % parallel efficiency
RAY_OVERHEAD_TARGET = 0.10  # Ray's extra wall time per physical episode, against the pool
EPISODE_TIMEOUT_S = 600.0  # as the sweep's default: a benchmark episode that hangs is a fault
GRID: dict[str, Any] = {  # 4 cells (T,L; both true goals; IOC and PPBR) x 2 episodes
    "goals": ("T", "L"), "priors": (0.2,), "humans": ("h2",), "robots": ("ioc", "ppbr"),
    "episodes": 2,
}
CONFIGS: tuple[tuple[str, int], ...] = (("pool", 1), ("pool", 2), ("ray", 1), ("ray", 2))


class BenchmarkError(RuntimeError):
    """An episode of the benchmark did not complete, so its time means nothing."""


def _jobs() -> list[Any]:
    from scenarios.sweeps.cells import cells
    from scenarios.sweeps.job import jobs_of_cells

    model = {"beta_h": float("inf"), "beta_r": 1.0, "convention": "paper", "gamma": 1.0}
    cell_list = cells([GRID["goals"]], GRID["priors"], GRID["humans"], GRID["robots"],
                      GRID["episodes"], 0, None, (), model, {"prefer": ("up",)})
    return jobs_of_cells(cell_list, "physical")


def _time(backend_name: str, workers: int, jobs: list[Any]) -> dict[str, Any]:
    from scenarios.sweeps.backends import ProcessBackend, RayBackend

    backend: Any
    if backend_name == "ray":
        backend = RayBackend(workers, "physical", EPISODE_TIMEOUT_S, None)
    else:
        backend = ProcessBackend(workers, "physical", EPISODE_TIMEOUT_S)
    times: list[float] = []
    lines: list[dict[str, Any]] = []

    def on_done(done: list[dict[str, Any]]) -> None:
        times.extend(time.perf_counter() for _ in done)
        lines.extend(done)

    start = time.perf_counter()
    backend.run([(j,) for j in jobs], on_done)
    wall = time.perf_counter() - start
    bad = [r for r in lines if r["outcome"]["status"] != "ok"]
    if bad:
        raise BenchmarkError(f"{backend_name} x{workers}: {bad[0]['outcome']['error']}")
    n, w = len(times), workers
    steady = (n - w) / (times[-1] - times[w - 1])
    own = [r["timing"]["wall_s"] for r in lines[w:]]  # the episodes the steady rate saw
    own_mean = sum(own) / len(own)
    return {
        "dispatch_overhead": (w / steady - own_mean) / own_mean,
        "steady_episodes_per_s": steady,
        "cold_episodes_per_s": n / wall,
        "wall_s": wall,
        "first_result_s": times[0] - start,
        "episode_wall_s": sum(r["timing"]["wall_s"] for r in lines) / n,
        "load_average_1min": os.getloadavg()[0],
    }


def run(args: argparse.Namespace) -> dict[str, Any]:
    """Time the four configurations; print a table unless `args.json`."""
    try:
        import ray  # noqa: F401
    except ImportError:
        from scenarios.parsing import CliError

        raise CliError("bench sweep needs Ray: pip install -e '.[ray]'") from None
    repeat = getattr(args, "repeat", None) or 1
    jobs = _jobs()
    load_before = os.getloadavg()
    runs: dict[str, list[dict[str, Any]]] = {f"{b}x{w}": [] for b, w in CONFIGS}
    for _ in range(repeat):
        for backend_name, workers in CONFIGS:
            runs[f"{backend_name}x{workers}"].append(_time(backend_name, workers, jobs))
    load_after = os.getloadavg()
    # the best of the repeats: on a shared machine the slow runs measure the neighbours
    best = {name: max(rs, key=lambda r: r["steady_episodes_per_s"]) for name, rs in runs.items()}
    rate = {name: b["steady_episodes_per_s"] for name, b in best.items()}
    result: dict[str, Any] = {
        "episodes": len(jobs),
        "repeat": repeat,
        "cpus": os.cpu_count(),
        "load_average_1min": {"before": load_before[0], "after": load_after[0]},
        "configs": best,
        "pool_2_over_1": rate["poolx2"] / rate["poolx1"],
        "ray_2_over_1": rate["rayx2"] / rate["rayx1"],
        "ray_overhead_per_episode": {
            "1": rate["poolx1"] / rate["rayx1"] - 1.0,
            "2": rate["poolx2"] / rate["rayx2"] - 1.0,
        },
        "targets": {"two_over_one": SCALING_TARGET, "ray_overhead": RAY_OVERHEAD_TARGET},
    }
    if not getattr(args, "json", False):
        print(f"sweep benchmark: {len(jobs)} physical episodes per configuration, best of "
              f"{repeat}; {result['cpus']} CPUs, load average {load_before[0]:.1f} before, "
              f"{load_after[0]:.1f} after")
        print(f"{'config':<9}{'steady ep/s':>12}{'cold ep/s':>11}{'wall s':>8}"
              f"{'1st result s':>13}{'episode s':>10}{'dispatch':>10}{'load':>6}")
        for name, b in best.items():
            print(f"{name:<9}{b['steady_episodes_per_s']:>12.3f}{b['cold_episodes_per_s']:>11.3f}"
                  f"{b['wall_s']:>8.1f}{b['first_result_s']:>13.1f}{b['episode_wall_s']:>10.2f}"
                  f"{b['dispatch_overhead']:>+10.1%}{b['load_average_1min']:>6.1f}")
        over = result["ray_overhead_per_episode"]
        print(f"2 workers / 1: pool {result['pool_2_over_1']:.2f}x, ray "
              f"{result['ray_2_over_1']:.2f}x (target >= {SCALING_TARGET})")
        print(f"Ray's time per episode against the pool: {over['1']:+.1%} (1 worker), "
              f"{over['2']:+.1%} (2 workers) (target <= {RAY_OVERHEAD_TARGET:+.0%})")
    return result
