"""Test configuration shared by every test module."""

import os

# MuJoCo picks its OpenGL backend when first imported: offscreen EGL, before any test imports it
# (GLFW would need a display, which these machines do not have).
os.environ.setdefault("MUJOCO_GL", "egl")
