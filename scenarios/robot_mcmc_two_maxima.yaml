# Two equal maxima (issue 33, part 1): 11 bed runs of epuck_mcmc_two_maxima beside 200
# point-vehicle twin runs, as robot_mcmc_fig_4_14.
#   ./tools/rcsim sweep robot_mcmc_two_maxima
extends: robot_mcmc_fig_4_14
name: robot_mcmc_two_maxima
description: "Two equal sources, g2 = 0.30: 11 bed runs beside 200 twin runs"
scenario: epuck_mcmc_two_maxima
