# The thesis' open question (§5.4.3): evaders that see where the cameras look and know
# the RLP's targets keep out of the watched views. Against RLP here; against SLP in
# ptz_patrol_smart_evader_slp: the thesis expects the SLP to be harder to evade.
extends: ptz_patrol_rlp
name: ptz_patrol_smart_evader
description: smart evaders (keep out of the watched views) against RLP, 900 s
evaders:
  smart: true
