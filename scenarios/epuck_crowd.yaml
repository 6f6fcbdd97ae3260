# A crowd on the robot bed (issue "robot bed faithful enough"): 20 e-pucks random-walking
# for 30 min with the lab's imperfections. What it checks: no run aborts, no robot-robot
# contact (the clearance is kept on swept sets), no identity swap; a robot that still
# leaves the table is taken off and the others go on. `rcsim sweep epuck_crowd --runs 10`
# runs it over ten seeds.
extends: epuck_random_walk
name: epuck_crowd
description: 20 e-pucks random-walking for 30 min, the lab's imperfections (crowd check)
duration: 1800.0
robots:
  count: 20
  start: random
