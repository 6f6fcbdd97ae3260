# A maximum at the middle of a side (issue 33, part 1): 11 bed runs of epuck_mcmc_side
# beside 200 point-vehicle twin runs, as robot_mcmc_fig_4_14.
#   ./tools/rcsim sweep robot_mcmc_side
extends: robot_mcmc_fig_4_14
name: robot_mcmc_side
description: "One source at the middle of a side, g2 = 0.30: 11 bed runs beside 200 twin runs"
scenario: epuck_mcmc_side
