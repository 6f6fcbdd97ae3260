# Random-walk tracking check of thesis §4.5 / Fig. 4.12: six e-pucks, a new reference one
# 20 cm step away every T_nav = 3.125 s, driven onboard along Dubins paths; every pose
# the PC uses comes from the global eye's rendered images. Values left out keep the
# defaults of rcsim/scenario.py (the thesis' where it gives one).
testbed: robot
name: epuck_random_walk
description: 6 e-pucks random-walking, poses from the overhead camera (Fig. 4.12)
seed: 0
duration: 4800.0        # s: the thesis' 80 min experiment
planner: random_walk
robots:
  count: 6
  start: random
navigation:
  T_nav: 3.125          # s (Fig. 4.12)
  u1_min: 0.026         # m/s (§4.5.3)
  u2_max: 1.7           # rad/s (§4.5.3)
random_walk:
  step: 0.20            # m
camera:
  fps: 10.0             # the thesis gives no rate; see docs/robot_bed.md
  width: 960
  height: 540
  calibration:          # the lab's calibration of the global eye
    fovy_deg: 43.3
    position: [0.0, 0.0, 2.5]
    rpy_deg: [0.0, 0.0, 0.0]
