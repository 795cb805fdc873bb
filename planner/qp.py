"""One differential-IK step: mink's QP, solved by DAQP without the layers between them.

`mink.solve_ik(configuration, tasks, dt, "daqp", ...)` builds the QP (`mink.build_ik`), checks
the configuration against its joint limits (a warning only, unless asked to raise), and hands
the QP to DAQP through qpsolvers, which checks and repacks it and wraps the answer. Here the same
QP goes to DAQP as it is:

    min ½ Δqᵀ H Δq + cᵀ Δq   s.t.   G Δq ≤ h,        v = Δq / dt,

every row of G an inequality with no lower bound, as qpsolvers passes it, so DAQP gets the
same numbers and returns the same velocity bit for bit. In a corrigibility episode the arm
makes 196 such steps; of the 265 us a `solve_ik` step took, the DAQP call through qpsolvers
was 53 us and the limit check 23 us (DAQP itself: 21 us). Without those layers the episode's
IK took 64.7-66.1 ms against 72.1-73.7 ms (medians of 8 episodes, three alternations).
"""

from __future__ import annotations

import ctypes
from collections.abc import Sequence

import daqp
import mink
import numpy as np

NO_LOWER_BOUND: float = -1e30
"""DAQP's lower bound for a one-sided row (qpsolvers' value: DAQP reads anything below
-1e20 as none)."""
INEQUALITY: int = 0
"""DAQP's `sense` of a plain inequality row (5 would make it an equality)."""


def ik_velocity(
    configuration: mink.Configuration,
    tasks: Sequence[mink.Task],
    dt: float,
    *,
    damping: float,
    limits: Sequence[mink.Limit],
) -> np.ndarray:
    """The velocity v = Δq / dt of the QP `mink.build_ik` builds for `tasks` under `limits`,
    as `mink.solve_ik` with DAQP returns it. The caller keeps the configuration inside its
    joint limits (mink's check only warns). Raises `mink.NoSolutionFound` when DAQP finds no
    solution (an infeasible QP)."""
    problem = mink.build_ik(configuration, tasks, dt, damping=damping, limits=limits)
    nv = problem.q.size
    if problem.G is None or problem.h is None:  # every limit inactive
        rows, upper = np.zeros((0, nv)), np.zeros(0)
    else:
        rows, upper = problem.G, problem.h
    lower = np.full(upper.size, NO_LOWER_BOUND)
    sense = np.full(upper.size, INEQUALITY, dtype=ctypes.c_int)
    delta_q, _, exitflag, _ = daqp.solve(problem.P, problem.q, rows, upper, lower, sense)
    if exitflag <= 0:
        raise mink.NoSolutionFound("daqp")
    velocity: np.ndarray = delta_q / dt
    return velocity
