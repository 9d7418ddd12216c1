"""Offscreen rendering for the env tests (tests/conftest.py sets the same on main)."""

import os

os.environ.setdefault("MUJOCO_GL", "egl")
