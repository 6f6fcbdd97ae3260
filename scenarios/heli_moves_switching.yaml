# The set-point sequence as Ruckig moves on the flat outputs (limits hold by construction),
# LTI first, the LTV from 14 s, the LTI again from 30 s: inputs blend over 1 s.
extends: heli_setpoints
name: heli_moves_switching
description: Ruckig moves through the set points; LTI -> LTV at 14 s -> LTI at 30 s
reference:
  kind: moves
controller:
  kind: lti
  switches:
    - [14.0, ltv]
    - [30.0, lti]
