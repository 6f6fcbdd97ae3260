# Thesis Fig. 6.7: the set-point sequence once per horizon; RMS and solver time per N.
extends: heli_setpoints
name: heli_horizon_sweep
description: heli_setpoints flown for N = 2, 7, 18, 60, 110 (Fig. 6.7)
sweep:
  horizons: [2, 7, 18, 60, 110]
