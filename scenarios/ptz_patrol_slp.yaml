# Table 5.3, SLP column: the rigs follow Algorithm 3.1 on their pan-tilt ranges, guided
# by the weighted-propensity maps (§5.2.3), after 10 000 burn-in steps.
extends: ptz_patrol_rlp
name: ptz_patrol_slp
description: two PTZ rigs, stochastic localisation patrolling (Alg. 5.1), 6 evaders, 900 s
strategy: slp
