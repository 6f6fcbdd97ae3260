# Thesis §5.3.2 / Table 5.2: both rigs lead their image centres along an edged ground path
# at 3 cm/s under the pan-tilt MPC; errors from the encoders (deg) and of the true image
# centre on the ground (cm), the thesis' laser pointer. One evader parked in a corner.
extends: ptz_patrol_rlp
name: ptz_track_edged
description: PTZ tracking of an edged ground path (Table 5.2)
duration: 55.0
strategy: track
track:
  path: edged
robots:
  count: 1
  start: [[1.1, 0.8, 0.0]]
evaders:
  waypoints: [[1.1, 0.8, 1.0], [1.0, 0.8, 1.0]]
