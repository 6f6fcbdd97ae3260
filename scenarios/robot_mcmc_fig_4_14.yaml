# Figs. 4.14-4.15: Algorithm 3.1 on the robot bed (epuck_mcmc, 7 robots, 30 min, poses from
# the camera) for the thesis' 11 runs, beside its point-vehicle twin (same sampler, field,
# rectangle and 24 x 17 histogram, r_D = 5 cm) through the MCMC engine. One command:
#   ./tools/rcsim sweep robot_mcmc_fig_4_14 [--runs 22] [--engine ray --address ...]
# Bed runs go to a worker per core (or Ray) and resume from what is on disk.
testbed: robot_mcmc
name: robot_mcmc_fig_4_14
description: "Figs. 4.14-4.15: 11 bed runs of epuck_mcmc beside 200 point-vehicle twin runs"
scenario: epuck_mcmc
seed: 0
runs: 11                # the thesis' hardware runs
twin_runs: 200
twin_long_steps: 4218   # Fig. 4.14 left: 7 robots x 4218 steps = 29 526 samples
minutes: [5, 10, 20, 30]
