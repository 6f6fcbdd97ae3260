# AuRoPaS' rigs under `realism: lab` (issue 34, part 3), over the robot bed's lab profile
# (robot_lab.yaml: the evaders, the global eye, the PC's compute): what the thesis' two
# Videotec Ulisse Compact rigs (§5.3.2) do that their calibrated model does not. Each
# value has its source, or is a stated guess with the range it could take; a rig's pose
# errors are drawn once a run from the seed. docs/auropas.md's ablation shows what each
# does to Table 5.2.
rig_errors:
  # §5.3.2: "The main source of errors is the quantization of the mapping X -> Z given by
  # the pinhole camera projection model ... [it] allows to use a look-up table for the
  # FOV". Its resolution is not given. The one grid the thesis names on Z is the patrol
  # grid of §5.4.2 (60 x 45: a cell here is 0.9-1.1 deg of pan, 0.5-0.6 deg of tilt);
  # Table 5.2's max (0.64-0.72 deg, against the set-point box's 0.58) leaves room for
  # a cell of a few tenths of a degree at most, which a 60 x 45 table is not
  # (docs/auropas.md, the ablation). The range: from the patrol grid to 8 times finer
  # (about the ground grid's 5 mm seen from 4 m), drawn log-uniformly a run and a rig.
  lookup: true
  lookup_refine: [1.0, 8.0]
  # The rigs' extrinsics come from the calibration of [Raimondo et al., 2010] on images of
  # known ground points. A guess of what it leaves: the base to ~1 cm in x, y and H (range
  # 0.5-2 cm), pan zero's heading to ~0.2 deg (0.1-0.5), the mast's level to ~0.1 deg
  # (0.05-0.3), the tilt encoder's zero to ~0.2 deg (0.1-0.5).
  base_std_m: 0.01
  yaw_std_deg: 0.2
  level_std_deg: 0.1
  tilt_zero_std_deg: 0.2
  # A CCTV head's worm gears: a play of 0.05-0.2 deg a guess; 0.1 deg on each axis. The
  # encoders read the motors, the view turns with the gears' output.
  backlash_deg: [0.1, 0.1]
encoder:
  # The read-out request leaves on the Windows 7 PC's timer, whose default tick is
  # 15.6 ms: the encoders are latched uniformly within a tick, sigma = 15.6 / sqrt(12).
  latency_jitter: 0.0045
  # §5.3.2: at T_m = 250 ms against the ~160 ms a conflict-free exchange needs, a read-out
  # is seldom lost: 0.5 %, a guess (0.1-2 %).
  drop_probability: 0.005
ptz_image:
  # The Ulisse Compact's analog (PAL) zoom block through a frame grabber: "S/N > 50 dB",
  # the figure of such blocks' datasheets, is a noise of 255 x 10^(-50/20) = 0.8 DN; the
  # composite signal's ~5 MHz bandwidth spreads an edge over ~1.4 px of a 720-px line,
  # 0.3 px (sigma) of the 320-px frame. No compression on that path (stream: rgb); an IP
  # video server's would be stream: mjpeg.
  blur_px: 0.3
  noise_dn: 0.8
