# Thesis §5.4.3 / Table 5.3: six e-pucks evade along straight lines between way-points
# drawn by their likelihoods; two PTZ rigs patrol by random line patrolling (Alg. 5.2)
# under the pan-tilt MPC (5.5); detections counted on the rigs' rendered images. The
# rigs' Table 5.1 numbers, the importance squares (Fig. 5.5 analog) and the way-points
# are the defaults of rcsim/config/auropas.py (`rcsim show ptz_patrol_rlp`).
testbed: auropas
name: ptz_patrol_rlp
description: two PTZ rigs, random line patrolling, 6 evaders, 900 s (Table 5.3)
seed: 0
duration: 900.0
strategy: rlp
robots:
  count: 6
  start: random
navigation:
  T_nav: 3.125          # s: the robot bed's period
