# Thesis Fig. 3.12: stationary distributions for g2 in {0, 0.3, 0.7} (g1 = 300) and
# g1 in {0, 3, 30} (g2 = 0.15), fixed sources.
testbed: mcmc
name: mcmc_fig_3_12
description: Alg. 3.1, fixed sources, g1 and g2 varied (Fig. 3.12)
runs: 200
vehicles: 100
mission_time_h: 10000
checkpoints_h: [10000]
field: {sources: [[0, 250], [310, 450], [470, -320]]}
settings:
  - {name: g2_0, sampler: {g2: 0.0}}
  - {name: g2_0.3, sampler: {g2: 0.3}}
  - {name: g2_0.7, sampler: {g2: 0.7}}
  - {name: g1_0, sampler: {g1: 0.0}}
  - {name: g1_3, sampler: {g1: 3.0}}
  - {name: g1_30, sampler: {g1: 30.0}}
