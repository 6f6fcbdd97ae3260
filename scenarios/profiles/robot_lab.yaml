# The robot bed's `lab` profile (`realism: lab`): the imperfections of the thesis' hardware
# (§4.5.1), each from a stated source or a stated guess. It lies beneath a scenario's own
# values: a scenario that sets a field overrides it here. docs/robot_bed.md shows what it
# does to Fig. 4.12 beside `ideal`.
camera:
  # The C920 mode the lab most likely used: 640 x 480, uncompressed YUYV at up to 30 fps —
  # OpenCV's default capture size under DirectShow (Windows 7, C++, 2013), the mode that
  # needs no MJPEG decoding on the PC, and all seven markers' blob detection in a few ms.
  # The 4:3 mode keeps the 16:9 modes' vertical field of view (43.3 deg) and crops the
  # width: its 2.67 x 1.98 m footprint covers the 2.4 x 1.75 m search space.
  width: 640
  height: 480
  stream: yuyv            # 4:2:2: chroma at half the horizontal resolution
  # Hung 2.5 m above the centre: the lab's extrinsic calibration leaves a guessed ~5 mm and
  # ~0.2 deg of the true mount; the calibration (below) keeps the nominal values.
  mount:
    offset_m: [0.004, -0.003, 0.006]
    rpy_deg: [0.15, -0.1, 0.3]
  # The C920's lens at 640 x 480: published OpenCV calibrations of it give k1 = 0.05–0.15,
  # k2 = -0.1 to -0.4 (a guess inside them); the lab's checkerboard estimate ~15 % off.
  distortion: [0.10, -0.25]
  calibration:
    distortion: [0.085, -0.21]
    fovy_deg: 43.1        # the estimate's focal length ~0.5 % off
  # An edge spreads over ~2 px in a webcam's frame (its lens and the Bayer demosaicing:
  # MTF50 near 0.3 cycles/px): a Gaussian point spread of σ = 0.7 px, a guess.
  blur_px: 0.7
  vignetting: 0.3         # a webcam's corners ~30 % darker (cos^4 fall-off of a wide lens)
  noise_dn: 3.0           # read noise of a small sensor under indoor light, 8-bit DN
  # Motion blur (exposure_s) is left off: at the walk's 6.4 cm/s (13 cm/s at most) a 30-ms
  # exposure smears a marker by 2-4 mm, under one 4.2-mm pixel, and it costs a second render.
  # USB webcam to OpenCV: the driver's buffers hold 2–3 frames at 30 fps: ~80 ms, ± a frame.
  latency_s: 0.08
  latency_jitter_s: 0.015
  drop_probability: 0.01  # a frame lost or late now and then
scene:
  # The lab's fluorescent ceiling panels, not an evenly lit table (models/platform).
  lighting: ceiling
wheels:
  # The e-puck's O-ring tyres (GCtronic): the wheel radius to ~0.2 mm of 20.5 mm, the
  # contact points' spacing to ~0.8 mm of 53 mm (tyre width and wear); the onboard
  # odometry keeps the nominal values. Slip: the table's coating under fast arcs, a guess.
  radius_std: 0.01
  axle_std: 0.015
  slip_std: 0.03
stepper:
  # A stepper's pull-out torque at running speed is some 60-80 % of its holding torque:
  # 0.7 x the model's 0.02 N·m servo limit (models/epuck, itself a guess). It is reached
  # only in the hardest accelerations (the rotor's inertia through the 50:1 gear), where
  # a wheel loses 4 steps at a time; the odometry does not know.
  pullout_torque: 0.014
bluetooth:
  # The e-puck's LMX9820A serial port profile: 20–60 ms a message, now and then lost.
  latency_s: 0.04
  latency_jitter_s: 0.01
  drop_probability: 0.005
detector:
  # The lab tunes its thresholds to its camera: YUYV's half-resolution chroma and the
  # point spread bleed the disc's blue into the ~4-px dot, which the ideal camera's 70
  # lost in 4 % of the frames.
  dark_max: 90
  # Under the ceiling panels and the lens' vignetting the marker's blue falls to ~100 in
  # the search space's corners (~200 under the middle), below the evenly lit bed's 110 and
  # near the dot's 90. The lab's detector keys on hue, not level (the thesis' two colours
  # "against ambient lighting", §4.5.1): blue down to 70 but at least 40 above red and
  # green (the shell's grey side, seen obliquely, is as dark as a dim marker), and a dot
  # pixel darker than half its own marker's blue.
  blue_lower: [0, 0, 70]
  blue_margin: 40
  dark_fraction: 0.5
random_walk:
  # Robots deviate from their planned paths here (reference error p95 4.7 cm against the
  # ideal bed's 0.9 cm): the walk's clearance must hold the 7-cm diameter plus both robots'
  # deviation, 7 + 2 x 4.5 = 16 cm. With the ideal bed's 12 cm, 20 robots touched 6 times
  # in 30 min (seeds 0 and 1); with 16 cm, none (seed 0).
  clearance: 0.16
compute:
  # The lab PCs' time for each role (compute.lab, rcsim/config/base.py, with its source):
  # a result takes effect at its consumer's first frame after it is ready.
  model: lab
mcmc:
  # The bound the design keeps a robot within of its Dubins path (the clearance allows for
  # it twice: controllers/epuck/mcmc_planner.separation), from the hardware's figure: the
  # thesis' reference error, 1.7 cm mean on the random walk (Fig. 4.12), as a Rayleigh
  # distance (sigma = 1.7 / sqrt(pi / 2) = 1.36 cm) that none of a 30-min run's 7 x 500
  # period ends exceeds with 95 % probability: sigma sqrt(2 ln(3500 / 0.05)) = 6.4 cm.
  # The summary counts the period ends beyond it (separation.tracking_beyond_bound).
  tracking_bound: 0.064
