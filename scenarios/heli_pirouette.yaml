# Thesis §6.5.4 (Kunz 2012): the circle while the heading turns twice a lap.
extends: heli_circle_ltv
name: heli_pirouette
description: mCX2 on a 0.5 m circle (8 s a lap) turning about its axis twice a lap, LTV MPC
duration: 22.0
reference:
  kind: pirouette
  lap_time: 8.0
  laps: 2
  yaw_turns_per_lap: 2.0
