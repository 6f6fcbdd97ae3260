"""Code that would run on the lab's PCs and robots.

Nothing here imports mujoco, dm_control or rcsim: it takes measurements as plain arrays
or small dataclasses, and returns commands. The roles a test bed calls are the
protocols of :mod:`controllers.common.roles`.
"""
