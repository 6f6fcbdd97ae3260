# heli_hover_lti with its flight controller in a process of its own, over Zenoh
# (docs/controllers.md, "A controller in its own process"). Start the controller first:
#   rcsim controller serve controllers.heli.flight:MPCFlight --role flight_controller
extends: heli_hover_lti
name: heli_hover_remote
description: heli_hover_lti, its MPC served by `rcsim controller serve` (lockstep)
remote:
  flight_controller:
    connect: tcp/127.0.0.1:7447
