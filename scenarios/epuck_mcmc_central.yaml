# One source of (4.45)'s strongest kind at the search space's centre (issue 33, part 1),
# with the acceptance's threshold g2 set by the rule of docs/reproduction/robot_mcmc.md:
# the field's value one step (v̄T = 20 cm) from its maximum, e^(-0.06 x 20) = 0.30, so a
# chain crossing the peak redraws its heading about twice inside it. The thesis' 0.51
# (epuck_mcmc) puts {C >= g2} within 11 cm of the source, half a step: the twin's median κ
# after 30 min is then 0.29 against 0.08 here (tools/acceptance_threshold.py).
extends: epuck_mcmc
name: epuck_mcmc_central
description: 7 e-pucks run Algorithm 3.1 on one source at the centre, g2 by the one-step rule
field:
  sources: [[120, 87.5]]
  weights: [1.0]
  rates: [0.06]
mcmc:
  g2: 0.30
