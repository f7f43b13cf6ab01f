"""Shared test set-up: headless rendering (must be set before MuJoCo picks a GL backend)."""

import os

os.environ.setdefault("MUJOCO_GL", "egl")
