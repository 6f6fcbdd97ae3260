# epuck_mcmc_central with the thesis' acceptance threshold g2 = 0.51 (§4.5.3, chosen for
# (4.45)'s corner source): the case that missed the central maximum (issue 33, part 1), kept
# to show the cause on the bed beside the one-step rule's 0.30.
extends: epuck_mcmc_central
name: epuck_mcmc_central_thesis_g2
description: 7 e-pucks run Algorithm 3.1 on one source at the centre, the thesis' g2 = 0.51
mcmc:
  g2: 0.51
