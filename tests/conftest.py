"""Test set-up: offscreen rendering through EGL (Mesa's software renderer without a GPU)."""

import os

# Must happen before mujoco or dm_control is first imported.
os.environ.setdefault("MUJOCO_GL", "egl")
