# Thesis Fig. 4.6: mean distribution around the global maximum for NH and NH+VV, fixed
# sources, 300 x 300 bins.
testbed: mcmc
name: mcmc_fig_4_6
description: NH and NH+VV stationary distributions near the maximum (Fig. 4.6)
runs: 500
vehicles: 100
mission_time_h: 100000
checkpoints_h: [100000]
bins: 300
field: {sources: [[0, 250], [310, 450], [470, -320]]}
settings:
  - {name: NH_45, sampler: {bias: {sigma_deg: 45}}}
  - {name: NH_45_VV, sampler: {bias: {sigma_deg: 45}, variable_speed: {}}}
