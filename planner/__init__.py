"""mink IK pick-and-place for the arm: knows the arm and poses, not goals."""
