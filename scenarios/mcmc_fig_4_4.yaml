# Thesis Figs. 4.4 and 4.5: proposal bias NH (Alg. 4.2) for σ_bias in {15, 45, 90, 180}°,
# and NH+VV; Algorithm 3.1 for reference.
testbed: mcmc
name: mcmc_fig_4_4
description: Alg. 4.2 (NH) σ_bias varied, NH+VV, against Alg. 3.1 (Figs. 4.4, 4.5)
runs: 500
vehicles: 5
mission_time_h: 5000
settings:
  - {name: alg_3.1}
  - {name: NH_15, sampler: {bias: {sigma_deg: 15}}}
  - {name: NH_45, sampler: {bias: {sigma_deg: 45}}}
  - {name: NH_90, sampler: {bias: {sigma_deg: 90}}}
  - {name: NH_180, sampler: {bias: {sigma_deg: 180}}}
  - {name: NH_45_VV, sampler: {bias: {sigma_deg: 45}, variable_speed: {}}}
