"""Scenario files, human and robot policies, the episode runner and the command line."""
