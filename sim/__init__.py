"""The MuJoCo world, the simulated human's hand and the perception shim (physics, not beliefs)."""

import os

# MuJoCo reads MUJOCO_GL when first imported: offscreen EGL unless the user chose otherwise.
os.environ.setdefault("MUJOCO_GL", "egl")
