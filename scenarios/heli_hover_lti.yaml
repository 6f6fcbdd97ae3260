# Thesis §6.5.4 (Fig. 6.6): hover for 2 minutes under the LTI MPC (N = 18, 50 Hz), RMS per axis.
testbed: heli
name: heli_hover_lti
description: mCX2 hovering 2 min at (0, 0, 1) m under the LTI MPC (Sec. 6.5.4)
seed: 0
duration: 120.0
start: [0.0, 0.0, 1.0, 0.0]
reference:
  kind: setpoints
  points:
    - [0.0, 0.0, 0.0, 1.0, 0.0]
controller:
  kind: lti
  horizon: 18
