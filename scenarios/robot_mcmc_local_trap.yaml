# A field where sampling's point shows (issue 33, part 2): 11 bed runs of
# epuck_mcmc_local_trap (Algorithm 3.1, g2 = 0.51) beside 200 point-vehicle twin runs, as
# robot_mcmc_fig_4_14. The greedy climber's bed runs: rcsim sweep
# docs/examples/epuck_greedy_local_trap.yaml --runs 11 (docs/reproduction/robot_mcmc.md).
#   ./tools/rcsim sweep robot_mcmc_local_trap
extends: robot_mcmc_fig_4_14
name: robot_mcmc_local_trap
description: "A strong local maximum beside the global one: 11 bed runs beside 200 twin runs"
scenario: epuck_mcmc_local_trap
