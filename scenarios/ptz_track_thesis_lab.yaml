# Table 5.2 as the thesis ran it, in our reading (docs/auropas.md, "Under lab"): the path
# fed as set points through Alg. 5.2's transition, the rigs and the PC under `lab`
# (scenarios/profiles/auropas_lab.yaml: the X -> Z look-up, the rigs' calibration error,
# backlash, the encoders' jitter and drops, the video path). tools/ptz_ablation.py runs
# all three paths over seeds, term by term.
extends: ptz_track_straight
name: ptz_track_thesis_lab
description: PTZ tracking of a straight path fed as set points, rigs under lab (Table 5.2)
realism: lab
track:
  path: straight
  feed: setpoints
