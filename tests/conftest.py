"""Test configuration shared by every test module."""

import os

# MuJoCo picks its OpenGL backend when first imported: offscreen EGL, before any test imports it
# (GLFW would need a display, which these machines do not have).
os.environ.setdefault("MUJOCO_GL", "egl")


if os.environ.get("MUTANT_UNDER_TEST"):
    import pytest

    @pytest.fixture(autouse=True)
    def _cold_memos() -> None:
        """Under mutmut only: every test starts with cold memos, so a function called beneath
        a memo runs (and is seen to run) in each test that needs it, not just in the first one,
        or at collection time, where mutmut sees no test at all (docs/TESTING.md)."""
        from ppbr import policies
        from ppbr.blocks.caches import clear_caches

        clear_caches()
        policies._levels.cache_clear()
        policies._algorithm1.cache_clear()
