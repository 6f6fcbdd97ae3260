# The central source at the thesis' g2 = 0.51 (issue 33, part 1): the miss, on the bed.
#   ./tools/rcsim sweep robot_mcmc_central_thesis_g2
extends: robot_mcmc_fig_4_14
name: robot_mcmc_central_thesis_g2
description: "One central source, the thesis' g2 = 0.51: 11 bed runs beside 200 twin runs"
scenario: epuck_mcmc_central_thesis_g2
