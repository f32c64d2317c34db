"""Tooling above the simulator and the detector: ``python -m mine_nav_tools.reproduce`` (the paper's
tables on simulated scenes)."""
