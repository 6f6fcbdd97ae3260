# One source of (4.45)'s strongest kind at the middle of a side (issue 33, part 1's
# four-field report): 40 cm in from the long lower edge, as (4.45)'s own maximum lies 40 cm
# from two, g2 by the one-step rule of epuck_mcmc_central (0.30).
extends: epuck_mcmc_central
name: epuck_mcmc_side
description: 7 e-pucks run Algorithm 3.1 on one source at the middle of a side
field:
  sources: [[120, 40]]
  weights: [1.0]
  rates: [0.06]
