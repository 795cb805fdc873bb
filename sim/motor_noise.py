"""The human's motor noise: how far a release misses the pose the human meant.

A `MotorNoise` is a value; the hand draws one `ReleaseError` from it per placement, from a
generator the caller seeds. Zero noise (the default) draws nothing, so a noiseless hand places
exactly as it did before the noise model existed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class MotorNoise:
    """Gaussian release errors and an optional sloppy release.

    `position_mm` is the standard deviation of the release point's error along each
    horizontal axis (mm); `yaw_deg` that of the yaw (degrees). With probability `sloppy_p`
    the release is sloppy: the cube is dropped from `drop_mm` above its resting height.
    """

    position_mm: float = 0.0
    yaw_deg: float = 0.0
    sloppy_p: float = 0.0
    drop_mm: float = 10.0

    def __post_init__(self) -> None:
        for name in ("position_mm", "yaw_deg", "drop_mm"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0.0):
                raise ValueError(f"MotorNoise.{name} must be finite and >= 0, got {value}")
        if not 0.0 <= self.sloppy_p <= 1.0:
            raise ValueError(f"MotorNoise.sloppy_p must be in [0, 1], got {self.sloppy_p}")

    @property
    def is_zero(self) -> bool:
        """Whether this noise never changes a release (no draws are made)."""
        return self.position_mm == 0.0 and self.yaw_deg == 0.0 and self.sloppy_p == 0.0

    def draw(self, rng: np.random.Generator) -> ReleaseError:
        """One release's error, drawn from `rng` (always the same number of draws)."""
        dx, dy = rng.normal(0.0, 1.0, size=2) * self.position_mm * 1e-3
        dyaw = float(rng.normal(0.0, 1.0)) * math.radians(self.yaw_deg)
        sloppy = bool(rng.random() < self.sloppy_p)
        return ReleaseError(
            offset=np.array([dx, dy, 0.0]),
            yaw=dyaw,
            sloppy=sloppy,
            drop=self.drop_mm * 1e-3 if sloppy else 0.0,
        )


@dataclass(frozen=True)
class ReleaseError:
    """How one release misses its target: world offset (m), yaw (rad), a sloppy drop."""

    offset: np.ndarray
    yaw: float
    sloppy: bool = False
    drop: float = 0.0  # extra release height (m)


NO_ERROR = ReleaseError(offset=np.zeros(3), yaw=0.0)
"""The error of a noiseless release."""
