# Figs. 4.14-4.15 on the imperfect bed (issue 33, part 3): robot_mcmc_fig_4_14's 11 runs
# of epuck_mcmc under `realism: lab` (scenarios/profiles/robot_lab.yaml: the C920's mode,
# lens, latency and noise, the ceiling's light, unequal wheels and slip, the stepper's
# pull-out, the Bluetooth link, the lab PC's compute time, the clearance widened by the
# stated tracking bound), beside the same point-vehicle twin. The thesis says the two
# distributions differ "only minor[ly]" (§4.5.3); docs/reproduction/robot_mcmc.md says
# whether that holds here.
#   ./tools/rcsim sweep robot_mcmc_fig_4_14_lab
extends: robot_mcmc_fig_4_14
name: robot_mcmc_fig_4_14_lab
description: "Figs. 4.14-4.15 under lab: 11 bed runs of epuck_mcmc beside 200 twin runs"
realism: lab
