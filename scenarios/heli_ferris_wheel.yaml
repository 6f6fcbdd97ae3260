# Thesis §6.5.4 (Kunz 2012): a circle in the vertical x–z plane, from its lowest point.
extends: heli_circle_ltv
name: heli_ferris_wheel
description: mCX2 on a vertical 0.4 m circle about (0, 0, 1) m (8 s a lap), LTV MPC
duration: 22.0
start: [0.0, 0.0, 0.6, 0.0]
reference:
  kind: ferris_wheel
  centre: [0.0, 0.0, 1.0]
  radius: 0.4
  lap_time: 8.0
  laps: 2
