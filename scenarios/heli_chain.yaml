# A five-helicopter chain (issue 11): each follower keeps its offset from the one before
# it, not from the leader, so a move of h1 runs down the chain one link at a time; each
# leader's plan reaches its follower over the lab's network (formation.link).
testbed: heli
name: heli_chain
description: five mCX2s in a chain, each following the one before it (6.41), 60 s
seed: 0
duration: 60.0
start: [-0.6, -0.6, 1.0, 0.0]
reference:
  kind: setpoints
  points:
    - [0.0, -0.6, -0.6, 1.0, 0.0]
    - [15.0, -0.5, -0.6, 1.1, 0.0]
    - [30.0, -0.6, -0.5, 1.0, 0.0]
    - [45.0, -0.6, -0.6, 1.0, 0.0]
controller:
  kind: lti
  horizon: 18
formation:
  horizon: 10
  link:
    latency_s: 0.01       # the lab's Ethernet to the PC that plans the next helicopter
  followers:
    - {name: h2, leader: h1, start: [-0.3, -0.3, 1.0, 0.0], offsets: [[0.0, 0.3, 0.3, 0.0, 0.0]]}
    - {name: h3, leader: h2, start: [0.0, 0.0, 1.0, 0.0], offsets: [[0.0, 0.3, 0.3, 0.0, 0.0]]}
    - {name: h4, leader: h3, start: [0.3, 0.3, 1.0, 0.0], offsets: [[0.0, 0.3, 0.3, 0.0, 0.0]]}
    - {name: h5, leader: h4, start: [0.6, 0.6, 1.0, 0.0], offsets: [[0.0, 0.3, 0.3, 0.0, 0.0]]}
