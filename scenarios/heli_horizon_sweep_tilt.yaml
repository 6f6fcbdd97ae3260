# Thesis Fig. 6.7 with a constraint that binds: the rotor disc's 30° tilt limit (the
# mCX2 model's max_tilt) as the MPCs' cyclic bound, |u_x| <= 0.32, |u_y| <= 0.27, so the
# set-point steps saturate the cyclic. The summary gives per N how often each input sat
# on its bound; docs/heli.md reads RMS against N from it.
extends: heli_horizon_sweep
name: heli_horizon_sweep_tilt
description: heli_horizon_sweep with the 30 deg tilt limit as the MPC's cyclic bound (Fig. 6.7)
controller:
  max_tilt: 0.5236
