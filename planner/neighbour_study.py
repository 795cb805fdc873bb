"""How far the robot's placements move the human's noisy blocks (`python -m
planner.neighbour_study`): lattice targets against `sim.targets.robot_target`.

Each sample: the human (with motor noise) places an anchor and its two neighbours (1, 0, 0)
and (0, 1, 0); the robot (vacuum cup) then places the corner cell (1, 1, 0), between two noisy
blocks, and (1, 0, 1) on top of one. Reported per noise level and target mode: how far the
blocks already built moved during each robot placement, the robot cube's distance from its
lattice point, and what perception said afterwards.
"""

from __future__ import annotations

import argparse
import json
import math
from collections import Counter
from typing import Any

import numpy as np

from planner.errors import PlannerError
from planner.pick_place import PickPlace
from sim.errors import SimError
from sim.hand import Hand
from sim.layout import WORKSPACE
from sim.motor_noise import MotorNoise
from sim.perception import LatticeFrame, perceive
from sim.targets import robot_target
from sim.world import World

HUMAN_CELLS: tuple[tuple[int, int, int], ...] = ((0, 0, 0), (1, 0, 0), (0, 1, 0))
ROBOT_CELLS: tuple[tuple[int, int, int], ...] = ((1, 1, 0), (1, 0, 1))


def sample(world: World, planner: PickPlace, hand: Hand, rng: np.random.Generator,
           corrected: bool) -> dict[str, Any]:
    """One sample; the displacements (mm) of built blocks during each robot placement."""
    frame = LatticeFrame.on_table(rng.uniform(*WORKSPACE.x), rng.uniform(*WORKSPACE.y),
                                  rng.uniform(-math.pi, math.pi))
    for cell in HUMAN_CELLS:
        try:
            hand.place_cell(frame, cell)
        except SimError as exc:
            return {"skipped": f"hand: {type(exc).__name__}"}
    seen = perceive(world, near=np.asarray(frame.origin))
    if seen.faults:
        return {"skipped": f"human placement faults: {sorted(set(seen.faults.values()))}"}
    moved: list[float] = []
    lattice_errors: list[float] = []
    clamped: list[bool] = []
    for cell in ROBOT_CELLS:
        seen = perceive(world, near=np.asarray(frame.origin))
        assert seen.frame is not None
        # The perceived frame is the anchor's, its yaw folded mod 90 deg: the cell in it.
        cell = seen.frame.world_to_cell(frame.cell_to_world(cell)[0])[0]
        if corrected:
            target = robot_target(seen, cell)
            pos, yaw = target.pos, target.yaw
            clamped.append(target.clamped)
        else:
            pos, yaw = seen.frame.cell_to_world(cell)
        block = world.next_block("robot")
        try:
            result = planner.place_block(world, block, pos, yaw)
        except PlannerError as exc:
            return {"failed": f"{type(exc).__name__}: {exc}", "moved_mm": moved,
                    "clamped": clamped[:len(moved)]}
        moved.append(result.others_moved * 1e3)
        if not corrected:
            clamped.append(False)
        lattice, _ = seen.frame.cell_to_world(cell)
        lattice_errors.append(float(np.linalg.norm(world.block_pose(block)[0] - lattice)) * 1e3)
    after = perceive(world, near=np.asarray(frame.origin))
    return {"moved_mm": moved, "lattice_error_mm": lattice_errors, "clamped": clamped,
            "faults": sorted(set(after.faults.values()))}


def study(sigmas: list[float], samples: int, seed: int) -> list[dict[str, Any]]:
    world = World.load(gripper="suction")
    planner = PickPlace(gripper="suction")
    rows = []
    for sigma in sigmas:
        for corrected in (False, True):
            results = []
            for k in range(samples):
                world.reset(seed * 1000 + k)
                hand = Hand(world, noise=MotorNoise(position_mm=sigma),
                            rng=np.random.default_rng([seed, k, 1]))
                results.append(sample(world, planner, hand, np.random.default_rng([seed, k]),
                                      corrected))
            moved = [m for r in results if "moved_mm" in r for m in r["moved_mm"]]
            flags = [c for r in results if "moved_mm" in r
                     for c in r["clamped"][: len(r["moved_mm"])]]
            unclamped = [m for m, c in zip(moved, flags, strict=True) if not c]
            lattice = [e for r in results for e in r.get("lattice_error_mm", [])]
            rows.append({
                "sigma_mm": sigma,
                "targets": "robot_target" if corrected else "lattice",
                "samples": samples,
                "robot_placements": len(moved),
                "moved_mm": {"median": float(np.median(moved)) if moved else math.nan,
                             "p90": float(np.percentile(moved, 90)) if moved else math.nan,
                             "max": float(np.max(moved)) if moved else math.nan,
                             "over_1mm": int(np.sum(np.asarray(moved) > 1.0))},
                "clamped_targets": int(sum(flags)),
                "moved_mm_unclamped_max": float(np.max(unclamped)) if unclamped else math.nan,
                "per_placement_moved_mm": [round(m, 3) for m in moved],
                "robot_from_lattice_mm": {"median": float(np.median(lattice)) if lattice
                                          else math.nan,
                                          "max": float(np.max(lattice)) if lattice else math.nan},
                "skipped": dict(Counter(r["skipped"] for r in results if "skipped" in r)),
                "failed": [r["failed"] for r in results if "failed" in r],
                "faults_after": dict(Counter(f for r in results for f in r.get("faults", []))),
            })
            print(json.dumps(rows[-1]), flush=True)
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--sigmas", default="2,4", help="the human's position sigmas (mm)")
    parser.add_argument("--samples", type=int, default=15)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    study([float(s) for s in args.sigmas.split(",")], args.samples, args.seed)


if __name__ == "__main__":
    main()
