"""The reward of SPEC §2: score(S; g) = max over σ ∈ G of |S ∩ σg| − |S \\ σg|.

Since |S ∩ σg| − |S \\ σg| = 2|S ∩ σg| − |S|, the score has the parity of |S|, so adding a
block changes it by exactly +1 ("correct") or −1 ("incorrect").
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Iterable
from functools import lru_cache

from ppbr.blocks.group import Canonical, canonical, rotate


@lru_cache(maxsize=1 << 18)
def best_overlap(state: Canonical, goal: Canonical) -> int:
    """max over σ ∈ G of |S ∩ σg| for canonical S and g (cached: the DP asks it often)."""
    best = 0
    for k in range(4):
        image = [rotate(q, k) for q in goal]
        # |S ∩ (R g + t)| is the number of pairs (s, q) with s − q = t on the same level.
        shifts = Counter(
            (sx - qx, sy - qy) for sx, sy, sz in state for qx, qy, qz in image if sz == qz
        )
        if shifts:
            best = max(best, max(shifts.values()))
    return best


def score(structure: Iterable[Iterable[int]], goal: Iterable[Iterable[int]]) -> int:
    """score(S; g) = 2 max_σ |S ∩ σg| − |S|."""
    state = canonical(structure)
    return 2 * best_overlap(state, canonical(goal)) - len(state)


def placement_reward(
    before: Iterable[Iterable[int]], after: Iterable[Iterable[int]], goal: Iterable[Iterable[int]]
) -> int:
    """score(after; g) − score(before; g): +1 or −1 for one placement."""
    return score(after, goal) - score(before, goal)
