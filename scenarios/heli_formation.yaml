# Thesis §6.6.2 (Fig. 6.8): H1 leads H2 and H3 for 5 minutes; steps in the leader's set
# point and in the offsets d12, d13. Followers track the leader's plan (6.41) with an LTV
# MPC of N = 10; the summary gives the RMS per helicopter and the implied d23.
testbed: heli
name: heli_formation
description: three mCX2 in a leader-follower formation, steps in the leader's reference and offsets, 5 min
seed: 0
duration: 300.0
start: [0.0, 0.0, 1.0, 0.0]
settle: 5.0
reference:
  kind: setpoints
  points:
    - [0.0, 0.0, 0.0, 1.0, 0.0]
    - [30.0, 0.3, 0.0, 1.2, 0.0]
    - [90.0, 0.3, -0.2, 1.0, 0.0]
    - [150.0, -0.3, 0.0, 1.2, 0.0]
    - [210.0, 0.0, 0.0, 1.0, 0.0]
controller:
  kind: ltv
  horizon: 10
formation:
  horizon: 10
  followers:
    - name: h2
      start: [0.0, 0.5, 1.0, 0.0]
      offsets:
        - [0.0, 0.0, 0.5, 0.0, 0.0]
        - [60.0, -0.3, 0.5, 0.0, 0.0]
        - [180.0, 0.0, 0.6, 0.2, 0.0]
    - name: h3
      start: [0.0, -0.5, 1.0, 0.0]
      offsets:
        - [0.0, 0.0, -0.5, 0.0, 0.0]
        - [120.0, -0.3, -0.5, 0.0, 0.0]
        - [240.0, 0.0, -0.6, -0.2, 0.0]
