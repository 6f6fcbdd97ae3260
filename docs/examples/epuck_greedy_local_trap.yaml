# Worked example (docs/reproduction/robot_mcmc.md, issue 33 part 2): the greedy climber of
# greedy_planner.py on the field with a strong local maximum beside the global one.
extends: epuck_mcmc_local_trap
name: epuck_greedy_local_trap
description: 7 e-pucks climb greedily on a field with a strong local maximum (a user's planner)
planner:
  python: docs/examples/greedy_planner.py:GreedyClimb
  params: {step: 0.20, clearance: 0.20}
