# Two equal sources of (4.45)'s strongest kind, 120 cm apart on the long axis (issue 33,
# part 1's four-field report): tied maxima (fields.TIE), κ scored against the first the
# histogram reaches; g2 by the one-step rule of epuck_mcmc_central (0.30).
extends: epuck_mcmc_central
name: epuck_mcmc_two_maxima
description: 7 e-pucks run Algorithm 3.1 on two equal sources
field:
  sources: [[60, 87.5], [180, 87.5]]
  weights: [1.0, 1.0]
  rates: [0.06, 0.06]
