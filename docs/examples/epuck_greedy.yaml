# Worked example (docs/controllers.md): the greedy climber of greedy_planner.py in place of
# Algorithm 3.1 on epuck_mcmc's seven robots and field (4.45); everything else, camera and
# all, is the shipped scenario. The path resolves against the working directory.
extends: epuck_mcmc
name: epuck_greedy
description: 7 e-pucks climb (4.45) greedily (a user's planner, docs/examples/)
planner:
  python: docs/examples/greedy_planner.py:GreedyClimb
  params: {step: 0.20, clearance: 0.20}
