# Thesis Fig. 4.10: communication of the best measurement (Alg. 4.4) against NH alone
# (Alg. 4.2), σ_bias = 45°, for different numbers of vehicles; Algorithm 3.1 for reference.
testbed: mcmc
name: mcmc_fig_4_10
description: Alg. 4.4 (sharing) against Alg. 4.2 for 5, 10 and 100 vehicles (Fig. 4.10)
runs: 500
vehicles: 5
mission_time_h: 5000
settings:
  - {name: alg_3.1_V5}
  - {name: NH_V5, sampler: {bias: {sigma_deg: 45}}}
  - {name: NH_share_V5, sampler: {bias: {sigma_deg: 45}, share_best: true}}
  - {name: NH_V10, vehicles: 10, sampler: {bias: {sigma_deg: 45}}}
  - {name: NH_share_V10, vehicles: 10, sampler: {bias: {sigma_deg: 45}, share_best: true}}
  - {name: NH_V100, vehicles: 100, sampler: {bias: {sigma_deg: 45}}}
  - {name: NH_share_V100, vehicles: 100, sampler: {bias: {sigma_deg: 45}, share_best: true}}
