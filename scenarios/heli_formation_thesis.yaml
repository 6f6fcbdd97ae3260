# Thesis §6.6.2 (Table 6.1) as the lab flew it: every helicopter under the LTI MPC at
# N = 10 (the experiments' choice, "to achieve fast computation times"), 5 minutes of step
# changes in the leader's set point and in the offsets d12, d13, and steps in the leader's
# heading, at 64, 122 and 170 s, where Figs. 6.9–6.10 show the largest errors. The step
# sizes are not printed: the positions' are heli_formation's, the headings' a quarter turn
# (a guess). `heli_formation` flies the same steps without the heading changes under
# §6.6.1's LTV design.
testbed: heli
name: heli_formation_thesis
description: Table 6.1's formation experiment - three mCX2 under LTI N = 10, steps in position, offsets and the leader's heading, 5 min
seed: 0
duration: 300.0
start: [0.0, 0.0, 1.0, 0.0]
settle: 5.0
reference:
  kind: setpoints
  points:
    - [0.0, 0.0, 0.0, 1.0, 0.0]
    - [30.0, 0.3, 0.0, 1.2, 0.0]
    - [64.0, 0.3, 0.0, 1.2, 1.5708]
    - [90.0, 0.3, -0.2, 1.0, 1.5708]
    - [122.0, 0.3, -0.2, 1.0, 0.0]
    - [150.0, -0.3, 0.0, 1.2, 0.0]
    - [170.0, -0.3, 0.0, 1.2, -1.5708]
    - [210.0, 0.0, 0.0, 1.0, -1.5708]
    - [240.0, 0.0, 0.0, 1.0, 0.0]
controller:
  kind: lti
  horizon: 10
formation:
  horizon: 10
  followers:
    - name: h2
      kind: lti
      start: [0.0, 0.5, 1.0, 0.0]
      offsets:
        - [0.0, 0.0, 0.5, 0.0, 0.0]
        - [60.0, -0.3, 0.5, 0.0, 0.0]
        - [180.0, 0.0, 0.6, 0.2, 0.0]
    - name: h3
      kind: lti
      start: [0.0, -0.5, 1.0, 0.0]
      offsets:
        - [0.0, 0.0, -0.5, 0.0, 0.0]
        - [120.0, -0.3, -0.5, 0.0, 0.0]
        - [240.0, 0.0, -0.6, -0.2, 0.0]
