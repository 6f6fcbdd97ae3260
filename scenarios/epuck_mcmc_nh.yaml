# epuck_mcmc with the proposal bias (Alg. 4.2, NH): headings are drawn around the direction
# of each robot's best measurement, then restricted by the other robots (§4.5.2).
extends: epuck_mcmc
name: epuck_mcmc_nh
description: 7 e-pucks run Alg. 4.2 (proposal bias towards the best measurement) on (4.45)
mcmc:
  bias: {}
