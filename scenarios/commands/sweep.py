"""`ppbr-sim sweep`: success rates over the cross product of goal sets, true goals, priors,
human models and robot models; `--symbolic` on the block world, `--physical` in MuJoCo beside
each episode's symbolic twin. Both run through `scenarios.sweeps` (backends pool or ray). With
`--out DIR` each finished episode is a line of DIR/episodes.jsonl at once, and DIR/sweep.csv,
DIR/sweep.png and DIR/summary.json are built from those lines; `--resume DIR` finishes a
killed sweep, `--summarize DIR` rebuilds the outputs alone.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

from ppbr.policies import HUMANS, ROBOTS
from scenarios.parsing import CliError
from scenarios.sweep_spec import SweepSpec, parse_spec, spec_from_json, spec_to_json
from scenarios.sweeps.backends import BACKENDS
from scenarios.sweeps.store import Store, check_out
from scenarios.sweeps.tables import print_tables
from sim.layout import GRIPPERS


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
    parser.add_argument(
        "--human-noise", default=None, metavar="LEVELS",
        help="physical: the human hand's motor-noise levels, position σ in mm by ',' "
        "(0,1,2,4,8); a level's yaw σ in degrees is the same number, or MM:DEG. Each level "
        "plays the whole grid with the same policy seeds; a table, DIR/noise.csv and "
        "DIR/noise.png compare the levels (default 0)",
    )
    parser.add_argument(
        "--gripper", choices=GRIPPERS, default=None,
        help="physical: the robot's end effector (jaws)",
    )
    runs = parser.add_argument_group(
        "where results go",
        "With --out DIR every finished episode is appended at once to DIR/episodes.jsonl "
        "(one flushed JSON line: its cell key, seed, episode index k, outcome, fault type); "
        "DIR/sweep.csv, DIR/sweep.png and DIR/summary.json are built from that file. A sweep "
        "killed at any point keeps every finished episode: --resume DIR runs the rest.",
    )
    runs.add_argument("--out", default=None, metavar="DIR", help="stream results here")
    runs.add_argument(
        "--resume", default=None, metavar="DIR",
        help="finish the sweep in DIR: run only the episodes that have no line yet (the grid "
        "comes from DIR/sweep.json; grid options given must match it)",
    )
    runs.add_argument(
        "--force", action="store_true",
        help="--out DIR already holds a sweep: delete its results and start over",
    )
    runs.add_argument(
        "--summarize", default=None, metavar="DIR",
        help="rebuild DIR's CSV, PNG, summary.json and table from DIR/episodes.jsonl alone",
    )
    runs.add_argument(
        "--record", action="store_true",
        help="physical: a Rerun recording per episode, DIR/episodes/c<cell>-k<k>.rrd",
    )
    runs.add_argument(
        "--video", action="store_true",
        help="physical: an MP4 per episode, DIR/episodes/c<cell>-k<k>.mp4",
    )
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    engine = parser.add_argument_group(
        "where episodes run",
        "pool (default): worker processes on this machine; ray: Ray actors, one per CPU, on a "
        "local Ray instance or, with --address, on an existing cluster (pip install -e "
        "'.[ray]'). A worker that dies under an episode is replaced and the episode tried "
        "once more, then recorded as an error; the sweep goes on.",
    )
    engine.add_argument("--backend", choices=BACKENDS, default="pool", help="the engine (pool)")
    engine.add_argument(
        "--address", default=None,
        help="ray: join this cluster (HOST:PORT of a head started by 'ray start --head')",
    )
    engine.add_argument(
        "--workers", type=int, default=None,
        help="workers (pool: symbolic 1, physical 2; ray: every CPU of the instance)",
    )
    engine.add_argument(
        "--episode-timeout", type=float, default=None, metavar="S",
        help=f"an episode still running after S seconds is killed and recorded as an error "
        f"(physical {PHYSICAL_TIMEOUT_S:.0f}; symbolic: none)",
    )
    parser.set_defaults(func=_run)
    global _DEFAULTS
    _DEFAULTS = parser


PHYSICAL_TIMEOUT_S = 600.0
"""A bare physical episode takes ~1.2 s wall, a slow one under load ~20 s: ten minutes is a
hang, not a slow episode."""
_DEFAULTS: argparse.ArgumentParser | None = None


def _mode(args: argparse.Namespace) -> str:
    return "physical" if args.physical else "symbolic"


def _validate(args: argparse.Namespace, mode: str) -> None:
    if args.resume is not None and args.out is not None and Path(args.out) != Path(args.resume):
        raise CliError(f"--out {args.out!r} and --resume {args.resume!r} name two folders")
    out = args.out or args.resume
    if (args.record or args.video) and mode != "physical":
        raise CliError("--record and --video need --physical (symbolic episodes have no scene)")
    if (args.record or args.video) and out is None:
        raise CliError("--record and --video need --out DIR (the files go to DIR/episodes/)")
    if args.force and args.resume is not None:
        raise CliError("--force starts over, --resume finishes: give one")
    if args.address is not None and args.backend != "ray":
        raise CliError("--address needs --backend ray")
    if args.episode_timeout is not None and not args.episode_timeout > 0:
        raise CliError(f"--episode-timeout must be a positive number, got {args.episode_timeout}")
    if args.backend == "ray":
        try:
            import ray  # noqa: F401
        except ImportError:
            raise CliError("--backend ray needs Ray: pip install -e '.[ray]'") from None


def _grid_spec(args: argparse.Namespace, mode: str, store: Store | None) -> SweepSpec:
    """The sweep's grid: from the options, or (--resume with no grid option) DIR/sweep.json."""
    spec = parse_spec(args)
    if args.resume is None or store is None:
        return spec
    manifest = store.read_manifest()
    if manifest is None:
        raise CliError(f"--resume {args.resume!r}: no sweep.json there; nothing to resume")
    if manifest["spec"]["mode"] != mode:
        raise CliError(f"--resume {args.resume!r} holds a {manifest['spec']['mode']} sweep; "
                       f"add --{manifest['spec']['mode']}")
    assert _DEFAULTS is not None
    plain = _DEFAULTS.parse_args([f"--{mode}"])
    asked, default = spec_to_json(spec, mode), spec_to_json(parse_spec(plain), mode)
    if asked != default:  # grid options given: they must be the folder's
        for name, value in manifest["spec"].items():
            if asked[name] != value:
                raise CliError(f"--resume {args.resume!r}: the folder's sweep has {name} "
                               f"{value!r}, the options ask for {asked[name]!r}")
    return spec_from_json(manifest["spec"], spec.workers)


def _prepare(args: argparse.Namespace, spec: SweepSpec, mode: str, out: Path) -> Store:
    """Check DIR before any work and claim it (DIR/sweep.json) unless resuming."""
    store = Store(out)
    if args.resume is None:
        check_out(out)
        held = store.read_manifest() is not None or bool(store.records())
        if held and not args.force:
            raise CliError(f"--out {str(out)!r} already holds a sweep's results; --resume "
                           f"{str(out)!r} finishes it, --force starts over")
        if held:
            store.clear()
        store.write_manifest({"spec": spec_to_json(spec, mode), "version": 1})
    return store


def _run(args: argparse.Namespace) -> int:
    if args.summarize is not None:
        return _summarize(Path(args.summarize), args)
    mode = _mode(args)
    _validate(args, mode)
    out_text = args.out or args.resume
    out = Path(out_text) if out_text is not None else None
    if args.resume is not None:
        if not Path(args.resume).is_dir():
            raise CliError(f"--resume {args.resume!r} is not a folder; nothing to resume")
        check_out(Path(args.resume))
    store = Store(out) if args.resume is not None and out is not None else None
    workers_given = args.workers is not None
    spec = _grid_spec(args, mode, store)
    if mode == "physical" and spec.start:
        raise CliError("--state: the physical sweep starts from the empty table; omit --state")
    if out is not None:
        store = _prepare(args, spec, mode, out)
    from scenarios.sweeps import engine
    from scenarios.sweeps.backends import make_backend
    from scenarios.sweeps.job import jobs_for

    jobs = jobs_for(spec, mode, out, args.record, args.video)
    timeout = args.episode_timeout
    if timeout is None and mode == "physical":
        timeout = PHYSICAL_TIMEOUT_S
    backend = make_backend(args.backend, spec.workers, mode, timeout, args.address,
                           workers_given)
    sink: list[dict[str, Any]] = []
    progress = engine.Progress(f"{mode} sweep", len(jobs), 0)
    try:
        stats = engine.run(jobs, backend, store, progress, sink)
    except KeyboardInterrupt:
        if out is not None:
            print(f"sweep interrupted; the finished episodes are in {out}/episodes.jsonl: "
                  f"finish with --resume {out}", file=sys.stderr)
        raise
    records = store.records() if store is not None else sink
    sys.stderr.write(
        f"[{mode} sweep] {stats.ran} episode(s) run, {stats.resumed} already done, "
        f"backend {backend.name} x{backend.workers}, {stats.wall_s:.1f} s wall, "
        f"{stats.retries} retried\n"
    )
    return _report(mode, spec, records, out, args, stats.wall_s)


def _summarize(out: Path, args: argparse.Namespace) -> int:
    store = Store(out)
    if not out.is_dir():
        raise CliError(f"--summarize {str(out)!r} is not a folder")
    manifest = store.read_manifest()
    if manifest is None:
        raise CliError(f"--summarize {str(out)!r}: no sweep.json there")
    records = store.records()
    if not records:
        raise CliError(f"--summarize {str(out)!r}: no finished episode in episodes.jsonl")
    mode = manifest["spec"]["mode"]
    return _report(mode, spec_from_json(manifest["spec"]), records, out, args, None)


def _report(mode: str, spec: SweepSpec, records: list[dict[str, Any]], out: Path | None,
            args: argparse.Namespace, wall_s: float | None) -> int:
    """Summary from the lines; files, table or JSON; the exit status."""
    from scenarios.sweeps.summary import result_of, write_outputs

    result = result_of(mode, records)
    result["wall_seconds"] = wall_s
    if out is not None and records:
        result["files"] = write_outputs(out, mode, spec, result)
    if args.json:
        print(json.dumps(result, indent=2))
    elif mode == "physical":
        from scenarios.sweeps.physical import format_table

        print(format_table(result))
    else:
        print_tables(result, spec)
    if mode == "physical" and result["episodes"] and not result["agreement"]["compared"]:
        print(f"ppbr-sim sweep: every one of the {result['episodes']} physical episodes "
              "faulted; nothing to compare", file=sys.stderr)
        return 1
    if mode == "symbolic" and result["episodes"] and all(
        r["success_rate"] is None for r in result["rows"]
    ):
        print(f"ppbr-sim sweep: every one of the {result['episodes']} episodes erred",
              file=sys.stderr)
        return 1
    return 0
