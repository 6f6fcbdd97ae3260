# Random-walk tracking check of thesis §4.5 / Fig. 4.12: six e-pucks, a new reference one
# 20 cm step away every T_nav = 3.125 s, driven onboard along Dubins paths; every pose
# the PC uses comes from the global eye's rendered images. The bed's hardware and
# pipeline values (camera, steppers, detector, EKF, u1_min, u2_max) are the defaults of
# rcsim/scenario.py; `rcsim show epuck_random_walk` prints them all.
testbed: robot
name: epuck_random_walk
description: 6 e-pucks random-walking, poses from the overhead camera (Fig. 4.12)
seed: 0
# The lab's imperfections (scenarios/profiles/robot_lab.yaml: camera mode, lens, noise,
# latencies, wheels); `realism: ideal` is the clean bed, kept for regression.
realism: lab
duration: 4800.0        # s: the thesis' 80 min experiment
planner: random_walk
robots:
  count: 6
  start: random
navigation:
  T_nav: 3.125          # s (Fig. 4.12)
random_walk:
  step: 0.20            # m
