# A field where sampling's point shows (issue 33, part 2): a strong, broad local maximum
# beside a narrower global one, both away from the edges. From most of the platform the
# field climbs to the local peak, so a greedy climber that starts there stays there
# (docs/examples/epuck_greedy_local_trap.yaml); Algorithm 3.1 is to find the global one.
# tools/local_trap.py compares them over runs (docs/reproduction/robot_mcmc.md).
extends: epuck_mcmc
name: epuck_mcmc_local_trap
description: 7 e-pucks run Algorithm 3.1 on a field with a strong local maximum beside the global one
field:
  # global: w 1.0, 0.08 / cm (C > 0.5 within 9 cm), 139 cm from the local peak;
  # local: w 0.8, 0.02 / cm (C > 0.5 within 24 cm; it pulls harder than the global one
  # from 44 cm of the global peak on, along the line between them). Peak values 1.05
  # and 0.80 (24 % lower).
  sources: [[185, 120], [60, 60]]
  weights: [1.0, 0.8]
  rates: [0.08, 0.02]
