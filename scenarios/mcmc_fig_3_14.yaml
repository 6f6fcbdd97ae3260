# Thesis Figs. 3.14 and 3.18: convergence (TVD) and optimisation (κ at ξ = 90 %) under
# process noise r_D in {0, 6, 15, 30} m without measurement noise, and measurement noise
# σ_sens in {0, 0.1, 0.25, 0.5} without process noise; random sources.
testbed: mcmc
name: mcmc_fig_3_14
description: Alg. 3.1, process and measurement noise varied (Figs. 3.14, 3.18)
runs: 500
vehicles: 5
mission_time_h: 5000
settings:
  - {name: rD_0, sampler: {r_d: 0.0}, sensor_sigma: 0.0}
  - {name: rD_6, sampler: {r_d: 6.0}, sensor_sigma: 0.0}
  - {name: rD_15, sampler: {r_d: 15.0}, sensor_sigma: 0.0}
  - {name: rD_30, sampler: {r_d: 30.0}, sensor_sigma: 0.0}
  - {name: sigma_0.1, sampler: {r_d: 0.0}, sensor_sigma: 0.1}
  - {name: sigma_0.25, sampler: {r_d: 0.0}, sensor_sigma: 0.25}
  - {name: sigma_0.5, sampler: {r_d: 0.0}, sensor_sigma: 0.5}
