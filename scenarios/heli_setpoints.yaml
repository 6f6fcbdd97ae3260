# Thesis §6.5.4 (Fig. 6.7): set-point changes every 4 s under the LTI MPC, 45 s. From a
# hover at (0, 0, 1) m the thesis' five points are flown (4 s … 20 s), then the first four
# again at the heading the fifth left (3π), and the heading turns back to 0 at 40 s.
testbed: heli
name: heli_setpoints
description: LTI MPC through the thesis' set-point sequence, a change every 4 s, 45 s (Fig. 6.7)
seed: 0
duration: 45.0
start: [0.0, 0.0, 1.0, 0.0]
settle: 4.0
reference:
  kind: setpoints
  points:
    - [0.0, 0.0, 0.0, 1.0, 0.0]
    - [4.0, 0.3, 0.0, 1.4, 0.0]
    - [8.0, 0.3, 0.3, 1.4, 0.0]
    - [12.0, -0.5, 0.3, 1.4, 0.0]
    - [16.0, -0.5, 0.3, 1.0, 0.0]
    - [20.0, -0.5, 0.3, 1.0, 9.42477796076938]   # 3π
    - [24.0, 0.3, 0.0, 1.4, 9.42477796076938]
    - [28.0, 0.3, 0.3, 1.4, 9.42477796076938]
    - [32.0, -0.5, 0.3, 1.4, 9.42477796076938]
    - [36.0, -0.5, 0.3, 1.0, 9.42477796076938]
    - [40.0, -0.5, 0.3, 1.0, 0.0]
controller:
  kind: lti
  horizon: 18
