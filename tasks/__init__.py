"""Peg-in-hole tasks on dm-control/MuJoCo: geometry, scene, controller, suites (no learning).

Rendering is headless by default: ``MUJOCO_GL`` is set to ``egl`` unless the user chose a backend.
"""

import os

os.environ.setdefault("MUJOCO_GL", "egl")
