# epuck_mcmc_nh with communication (Alg. 4.4): every robot is offered the group's best
# current measurement as its memory, and biases its headings towards it.
extends: epuck_mcmc_nh
name: epuck_mcmc_share
description: 7 e-pucks run Alg. 4.4 (shared best measurement, NH) on (4.45)
mcmc:
  share_best: true
