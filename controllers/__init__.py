"""Code that would run on the lab's PCs and robots.

Nothing here imports mujoco, dm_control or rcsim: it takes measurements as plain arrays
or the dataclasses of :mod:`controllers.messages` and returns commands.
"""
