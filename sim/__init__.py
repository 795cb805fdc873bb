"""The MuJoCo world, the simulated human's hand and the perception shim (physics, not beliefs)."""
