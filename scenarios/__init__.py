"""Scenario files, the turn loop, its worlds and observers, sweeps and the command line."""

import os

# MuJoCo reads MUJOCO_GL when first imported: rendering here is offscreen (EGL), so choose it
# before any scenarios module can import mujoco.
os.environ.setdefault("MUJOCO_GL", "egl")
