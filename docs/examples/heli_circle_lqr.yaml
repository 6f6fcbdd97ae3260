# Worked example (docs/controllers.md): the LQR of lqr_flight.py flies heli_circle_ltv's
# circle in place of the LTV MPC, through the same Vicon, filter period and DSM2 link.
extends: heli_circle_ltv
name: heli_circle_lqr
description: the circle of Fig. 6.6 flown by a user's LQR (docs/examples/)
controller:
  user:
    python: docs/examples/lqr_flight.py:LQRFlight
