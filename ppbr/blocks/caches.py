"""One switch for every memo of the block world (for cold-start timings and tests)."""

from __future__ import annotations

import importlib

# Modules by full name: the package re-exports a function called `actions`, which shadows
# the module of that name as a package attribute.
_MEMOS: dict[str, tuple[str, ...]] = {
    "ppbr.blocks.group": ("_canonical", "_canonical_tuple"),
    "ppbr.blocks.actions": ("_successors", "_actions"),
    "ppbr.blocks.reward": ("best_overlap",),
    "ppbr.blocks.dp": ("_v_team", "_v_alone"),
    "ppbr.blocks.library": ("_named", "enumerate_structures", "library", "_goal_set"),
    "ppbr.blocks.builder": ("_build",),
}


def clear_caches() -> None:
    """Forget canonical forms, actions, scores, DP values, libraries and built games."""
    for module_name, names in _MEMOS.items():
        module = importlib.import_module(module_name)
        for name in names:
            getattr(module, name).cache_clear()
