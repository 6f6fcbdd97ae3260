# Thesis §6.5.4 (Fig. 6.6): the same hover under the LTV MPC (its weights, no z integrator).
extends: heli_hover_lti
name: heli_hover_ltv
description: mCX2 hovering 2 min at (0, 0, 1) m under the LTV MPC (Sec. 6.5.4)
controller:
  kind: ltv
