# Thesis Figs. 3.16 and 3.17: success rates for different numbers of vehicles and times.
testbed: mcmc
name: mcmc_fig_3_16
description: Alg. 3.1, number of vehicles varied, success rate over time (Figs. 3.16, 3.17)
runs: 500
mission_time_h: 1000
checkpoints_h: [0.1, 1, 5, 10, 100, 1000]
settings:
  - {name: V_1, vehicles: 1}
  - {name: V_2, vehicles: 2}
  - {name: V_5, vehicles: 5}
  - {name: V_10, vehicles: 10}
  - {name: V_20, vehicles: 20}
  - {name: V_50, vehicles: 50}
  - {name: V_100, vehicles: 100}
  - {name: V_200, vehicles: 200}
