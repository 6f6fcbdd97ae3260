# Thesis Figs. 4.8–4.10: virtual MCMC (Alg. 4.3) with one shared regression (§4.3.4):
# VMCMC-VV, VMCMC-NH, VMCMC-NH-VV, 100 runs x 5 vehicles x 200 h, on the tiled regression
# (sampler.virtual.exact: true runs the dense reference, ~250x slower).
testbed: mcmc
name: mcmc_fig_4_8
description: VMCMC-VV, VMCMC-NH, VMCMC-NH-VV (Figs. 4.8-4.10)
runs: 100
vehicles: 5
mission_time_h: 200
checkpoints_h: [1, 5, 10, 20, 40, 50, 100, 200]  # 40 h: §4.3.3 reads VV and VMCMC-VV there
settings:
  - {name: VMCMC-VV, sampler: {virtual: {}, variable_speed: {}}}
  - {name: VMCMC-NH, sampler: {virtual: {}, bias: {sigma_deg: 45}, share_best: true}}
  - {name: VMCMC-NH-VV, sampler: {virtual: {}, bias: {sigma_deg: 45}, share_best: true,
                                  variable_speed: {}}}
