# The mCX2's attitude dynamics that no identification of ours gives, as priors for
# tools/calibrate_heli.py (ABC-PMC, rcsim/calibration.py). The one published lineage: the
# CoaX's identified parameters (Skybotix / ETH Zurich; Schafroth et al. 2010; public in
# mfaessle/coax-control, system_identification/parameter.m), a 302-g coaxial helicopter
# with a stabiliser bar, scaled to the 28-g mCX2 by Froude similarity: lengths as the cube
# root of mass (28/302)^(1/3) = 0.452, times as its square root (0.672), so rates by 1.49.
parameters:
  flybar_frequency:  # rad/s: the disc's attitude response to the cyclic (plant.flybar_frequency)
    dist: lognormal
    # The CoaX's lower-rotor following time Tf_lo = 0.08 s (12.5 rad/s) x 1.49 = 18.6 rad/s;
    # sigma 0.35 of the log: 9-37 rad/s at 2 sigma (the unscaled CoaX's 12.5 and the
    # model file's guess of 25 both inside)
    args: [18.6, 0.35]
    range: [5.0, 80.0]
    source: "CoaX Tf_lo = 0.08 s (mfaessle/coax-control parameter.m), Froude-scaled by mass"
  cyclic_phase:  # rad: the disc's push turned from the axis asked (plant.cyclic_phase)
    dist: halfnormal
    # The CoaX's lower-rotor phase lag zeta_mlo * Omega + zeta_blo = -0.001282 * 234 +
    # 0.0094 = -0.29 rad at its hover's Omega (from its thrust factors); a phase is
    # dimensionless, unscaled; its sign is the mirror image, the magnitude the prior's scale
    args: [0.29, 0.0]
    range: [0.0, 0.8]
    source: "CoaX zeta_mlo, zeta_blo at hover (parameter.m), unscaled"
  backward_ratio:  # the backward cyclic's gain over the forward's (plant.gain_bx_backward / gain_bx)
    dist: uniform
    # The thesis blames a forward/backward asymmetry for x's error being twice y's
    # (§6.5.4) and gives no number; up to 40 % weaker, none stronger (a guess)
    args: [0.6, 1.0]
    range: [0.5, 1.0]
    source: "thesis §6.5.4 names the asymmetry, no figure: a stated range"
  force_std:  # N: the room's turbulence on the airframe (disturbance.force_std)
    dist: lognormal
    # The lab profile's 3.9 mN from the induced power dissipated in the curtained room
    # (scenarios/profiles/heli_lab.yaml), sigma 0.5 of the log (its integral scale and the
    # curtains' leak are guesses)
    args: [0.0039, 0.5]
    range: [0.0, 0.05]
    source: "heli_lab.yaml's own-wake turbulence, its inputs' guesses as the spread"
  vertical_ratio:  # the room's vertical force over its horizontal (disturbance.vertical_ratio)
    dist: lognormal
    # Two effects pull opposite ways, so the prior is centred on isotropy and wide: near a
    # floor and walls the vertical fluctuation is about half the horizontal (neutral surface
    # layer, sigma_w / sigma_u = 1.25 / 2.4, Panofsky and Dutton 1984), while a rotor's
    # heave damping (blade-element momentum theory, ~1-3 1/s for the mCX2's rotors) couples a
    # vertical gust more strongly than (6.5)'s drag |k_x| = 0.5 1/s a horizontal one.
    # sigma 0.6 of the log: 0.3-3.3 at 2 sigma
    args: [1.0, 0.6]
    range: [0.1, 5.0]
    source: "surface-layer turbulence (Panofsky and Dutton 1984) against heave damping: a stated range"
  correlation_time:  # s: how long the room's air keeps its push (disturbance.correlation_time)
    dist: lognormal
    # The lab profile's L / u' = 3.6 s at an integral scale L = 1 m and the dissipation
    # epsilon = 0.021 W/kg of heli_lab.yaml: tau = L^(2/3) epsilon^(-1/3). L between a wake's
    # width (0.3 m) and the room's (3 m) gives 1.6-7.5 s, epsilon within x/÷ 3 a further
    # x/÷ 1.4; sigma 0.5 of the log: 1.3-9.8 s at 2 sigma. Drawn apart from force_std
    # (which holds epsilon's and L's spread too): the link u' = (epsilon L)^(1/3) is left
    # to the data.
    args: [3.6, 0.5]
    range: [0.2, 30.0]
    source: "heli_lab.yaml's integral scale and dissipation, their guesses as the spread"
