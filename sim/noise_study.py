"""What perception makes of the human's noisy placements (`python -m sim.noise_study`).

Each sample: an anchor cube set on the table at a random pose, then one human placement with
motor noise at a random neighbouring cell (a side or on top), then perception (SPEC §3). The
outcome is the intended cell, another cell, or a perception fault by type.
"""

from __future__ import annotations

import argparse
import json
import math
from collections import Counter
from dataclasses import dataclass

import numpy as np

from sim.angles import yaw_quat
from sim.errors import SimError
from sim.hand import Hand
from sim.layout import WORKSPACE
from sim.motor_noise import MotorNoise
from sim.perception import LatticeFrame, perceive
from sim.world import World

TARGET_CELLS: tuple[tuple[int, int, int], ...] = ((1, 0, 0), (-1, 0, 0), (0, 1, 0), (0, -1, 0),
                                                   (0, 0, 1))


@dataclass(frozen=True)
class StudyRow:
    """Perception outcomes of `samples` noisy placements at one noise level."""

    position_mm: float
    yaw_deg: float
    sloppy_p: float
    samples: int
    outcomes: dict[str, int]
    median_error_mm: float


def sample(world: World, hand: Hand, rng: np.random.Generator) -> tuple[str, float]:
    """One anchor plus one noisy placement; the outcome and the placement's error (mm)."""
    frame = LatticeFrame.on_table(rng.uniform(*WORKSPACE.x), rng.uniform(*WORKSPACE.y),
                                  rng.uniform(-math.pi, math.pi))
    anchor, placed = world.block_ids("human")[:2]
    pos, yaw = frame.cell_to_world((0, 0, 0))
    world.set_block_pose(anchor, pos, yaw_quat(yaw))
    world.settle(1.0)
    cell = TARGET_CELLS[int(rng.integers(len(TARGET_CELLS)))]
    target, target_yaw = frame.cell_to_world(cell)
    try:
        placement = hand.place(placed, target, target_yaw)
    except SimError as exc:
        return f"hand error: {type(exc).__name__}", math.nan
    seen = perceive(world, near=np.asarray(frame.origin))
    error = placement.position_error * 1e3
    if seen.faults:
        faults = sorted(set(seen.faults.values()))
        who = "placed" if placed in seen.faults else "anchor"
        return f"fault ({who}): {', '.join(faults)}", error
    # The perceived frame is the anchor's, its yaw folded mod 90 deg: compare in the world.
    assert seen.frame is not None
    got, _ = seen.frame.cell_to_world(seen.cells[placed])
    intended = np.linalg.norm(got - target) < frame.edge / 2
    return ("intended cell" if intended else "other cell"), error


def study(sigmas_mm: list[float], samples: int, seed: int, yaw_deg: float = 0.0,
          sloppy_p: float = 0.0, drop_mm: float = 10.0) -> list[StudyRow]:
    """Run `samples` placements at each noise level (the same seeds at every level)."""
    world = World.load()
    rows = []
    for sigma in sigmas_mm:
        noise = MotorNoise(position_mm=sigma, yaw_deg=yaw_deg, sloppy_p=sloppy_p, drop_mm=drop_mm)
        outcomes: Counter[str] = Counter()
        errors = []
        for k in range(samples):
            world.reset(seed * 1000 + k)
            rng = np.random.default_rng([seed, k])
            hand = Hand(world, noise=noise, rng=np.random.default_rng([seed, k, 1]))
            outcome, error = sample(world, hand, rng)
            outcomes[outcome] += 1
            errors.append(error)
        rows.append(StudyRow(sigma, yaw_deg, sloppy_p, samples, dict(outcomes),
                             float(np.nanmedian(errors))))
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--sigmas", default="1,2,4,8", help="position sigmas (mm)")
    parser.add_argument("--yaw", type=float, default=0.0, help="yaw sigma (degrees)")
    parser.add_argument("--sloppy", type=float, default=0.0, help="probability of a drop")
    parser.add_argument("--drop", type=float, default=10.0, help="height of a drop (mm)")
    parser.add_argument("--samples", type=int, default=200)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    rows = study([float(s) for s in args.sigmas.split(",")], args.samples, args.seed, args.yaw,
                 args.sloppy, args.drop)
    for row in rows:
        print(json.dumps(row.__dict__))


if __name__ == "__main__":
    main()
