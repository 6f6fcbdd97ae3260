# Algorithm 3.1 on the AUV case study (thesis §3.4.1): disc R = 1000 m, three Gaussian
# sources drawn uniformly on X per run, v̄ = 1.5 m/s, T = 20 s, σ_sens = 0.05. The
# settings vary the process noise as in Fig. 3.18 (r_D = 0, 3, 15, 30 m). The defaults of
# rcsim/study.py hold the case study's values; this file names what the study varies.
testbed: mcmc
name: auv_basic
description: Algorithm 3.1, AUV case study, process noise r_D in {0, 3, 15, 30} m (Fig. 3.18)
seed: 0
runs: 500
vehicles: 5
mission_time_h: 5000
settings:
  - {name: rD_0, sampler: {r_d: 0.0}}
  - {name: rD_3, sampler: {r_d: 3.0}}
  - {name: rD_15, sampler: {r_d: 15.0}}
  - {name: rD_30, sampler: {r_d: 30.0}}
