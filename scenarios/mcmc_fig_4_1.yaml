# Thesis Figs. 4.1 and 4.2: variable velocity (Alg. 4.1) against Algorithm 3.1, and its
# parameters σ_v in {0.05, 0.1, 0.5, 1} and β = c in {0.1, 0.5, 0.9, 1}.
# (σ_v = 0 and c = 0 of Fig. 4.2 are the degenerate constant-speed cases, left out.)
testbed: mcmc
name: mcmc_fig_4_1
description: Alg. 4.1 (VV) against Alg. 3.1, σ_v and β varied (Figs. 4.1, 4.2)
runs: 500
vehicles: 5
mission_time_h: 5000
settings:
  - {name: alg_3.1}
  - {name: VV, sampler: {variable_speed: {}}}
  - {name: VV_sigma_0.1, sampler: {variable_speed: {sigma: 0.1}}}
  - {name: VV_sigma_0.5, sampler: {variable_speed: {sigma: 0.5}}}
  - {name: VV_sigma_1, sampler: {variable_speed: {sigma: 1.0}}}
  - {name: VV_c_0.1, sampler: {variable_speed: {accept: 0.1}}}
  - {name: VV_c_0.5, sampler: {variable_speed: {accept: 0.5}}}
  - {name: VV_c_1, sampler: {variable_speed: {accept: 1.0}}}
