"""xauv_mj: an X-rudder AUV on MuJoCo with the controller of Xia et al. (2020)."""

import os as _os

# dm_control picks its GL backend when it is first imported, and its default (GLFW) needs a
# display. Offscreen EGL works on headless machines and with Mesa's software renderer; a user who
# wants another backend sets MUJOCO_GL before importing xauv_mj. Every submodule imports this first.
_os.environ.setdefault("MUJOCO_GL", "egl")

__version__ = "0.1.0"
