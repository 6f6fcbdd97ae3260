"""rcsim: MuJoCo simulation of the thesis' robot, PTZ and helicopter test beds."""

import os

# Off-screen rendering needs a GL backend chosen before mujoco is first imported; EGL
# (Mesa on the CPU here) works headless. A user's own MUJOCO_GL wins.
os.environ.setdefault("MUJOCO_GL", "egl")
# The controllers multiply small matrices: BLAS threads buy nothing, and on a busy 2-core
# machine a BLAS thread waiting for a core stalled MPC solves by 30–80 ms (0.5 ms with
# one thread). Set before numpy loads OpenBLAS; a user's own setting wins.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

__version__ = "0.1.0"
