# Algorithm 3.1 on the robot bed (thesis §4.5.3, Figs. 4.13-4.15): seven e-pucks localise
# the maximum of the virtual field (4.45), every pose from the overhead camera. Each robot
# is its own chain: every T_s = 3.6 s it takes its measured pose and the field there and
# gets the next reference pose 20 cm ahead; headings that come within the clearance of
# another robot's next segment are not admissible (§4.5.2). g1, g2, r_D and the 24 x 17
# histogram are the defaults of the `mcmc:` and `field:` sections (`rcsim show epuck_mcmc`).
testbed: robot
name: epuck_mcmc
description: 7 e-pucks run Algorithm 3.1 on the field (4.45), poses from the camera (Fig. 4.14)
seed: 0
duration: 1800.0        # s: 30 min, the thesis' longest common run length (Fig. 4.15)
planner: mcmc
robots:
  count: 7              # §4.5.3: the setup's maximum
  start: random
navigation:
  T_nav: 3.6            # s, T_s of §4.5.3
  turn_radius: u1_min   # Dubins radius u1_min / u2_max, which the least T_s of §4.5.3 implies
mcmc:
  step: 0.20            # m, v̄T
field:                  # (4.45) as printed: cm from the search space's lower-left corner
  kind: exponential     # C(x) = sum_i w_i exp(-m_i |x - x_s,i|), plain distance (SPEC §2)
  unit: 0.01            # m per unit: positions and m_i in cm
  origin: corner
  sources: [[40, 40], [80, 160], [128, 80], [200, 128], [216, 48]]
  weights: [1.0, 0.4, 0.55, 0.65, 0.2]
  rates: [0.06, 0.07, 0.13, 0.35, 0.145]
