"""rcsim: MuJoCo simulation of the thesis' robot, PTZ and helicopter test beds."""

import os

# Off-screen rendering needs a GL backend chosen before mujoco is first imported; EGL
# (Mesa on the CPU here) works headless. A user's own MUJOCO_GL wins.
os.environ.setdefault("MUJOCO_GL", "egl")

__version__ = "0.1.0"
