# Thesis Fig. 3.11: the stationary distribution of Algorithm 3.1 with fixed sources.
testbed: mcmc
name: mcmc_fig_3_11
description: Alg. 3.1, fixed sources, 200 runs x 100 vehicles x 100 000 h (Fig. 3.11)
runs: 200
vehicles: 100
mission_time_h: 100000
checkpoints_h: [1, 10, 100, 1000, 10000, 100000]
tvd_to_mean: true
field: {sources: [[0, 250], [310, 450], [470, -320]]}
