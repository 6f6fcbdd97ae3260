# epuck_mcmc with variable velocity (Alg. 4.1): each robot's speed is proposed in
# [u1_min, v̄] = [2.6, 5.6] cm/s before its heading, slow where the field is high.
extends: epuck_mcmc
name: epuck_mcmc_vv
description: 7 e-pucks run Alg. 4.1 (variable velocity within the wheel limits) on (4.45)
mcmc:
  variable_speed: {}
