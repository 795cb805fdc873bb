"""The PPBR core: finite assistance games, the H0-R1-H2-R3 hierarchy, and the block world.

Pure numpy: nothing here imports mujoco or rerun.
"""
