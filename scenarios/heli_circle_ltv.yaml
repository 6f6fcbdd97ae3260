# Thesis Fig. 6.5: a horizontal circle of 0.5 m radius tracked by the LTV MPC.
testbed: heli
name: heli_circle_ltv
description: mCX2 flying three laps of a 0.5 m circle (6 s a lap) under the LTV MPC (Fig. 6.5)
seed: 0
duration: 26.0
start: [0.5, 0.0, 1.0, 0.0]   # the circle's first point
settle: 2.0                   # RMS from the start of the trajectory
reference:
  kind: circle
  centre: [0.0, 0.0, 1.0]
  radius: 0.5
  lap_time: 6.0
  laps: 3
  ramp: 2.0
  start_time: 2.0
  yaw: 0.0
controller:
  kind: ltv
  horizon: 18
