# The lab software's run-time changes (thesis §6.3: "adding or removing controlled agents
# during operation"): h1 leads h2; h3 takes off from its pad at 10 s and joins; at 30 s
# h1 hands the lead to h2 and at 40 s leaves the formation and lands on its pad; h3 then
# follows h2, its place kept throughout. LTV MPC of N = 10, as in the formation.
testbed: heli
name: heli_formation_changes
description: a helicopter joins from its pad, the lead is handed on, the old leader lands; 60 s
seed: 0
duration: 60.0
start: [0.0, 0.0, 1.0, 0.0]
settle: 5.0
reference:
  kind: setpoints
  points:
    - [0.0, 0.0, 0.0, 1.0, 0.0]
    - [20.0, 0.2, 0.0, 1.1, 0.0]
    - [50.0, 0.0, 0.2, 1.0, 0.0]
controller:
  kind: ltv
  horizon: 10
formation:
  horizon: 10
  lead:
    - [30.0, h2]
  leave:
    - [40.0, h1]
  followers:
    - name: h2
      start: [0.0, 0.5, 1.0, 0.0]
      offsets:
        - [0.0, 0.0, 0.5, 0.0, 0.0]
    - name: h3
      start: [-0.6, -0.6, 0.0, 0.0]
      join: 10.0
      offsets:
        - [0.0, 0.0, -0.5, 0.0, 0.0]
