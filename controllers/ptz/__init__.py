"""AuRoPaS camera control (thesis Ch. 5): PTZ geometry, coverage, guidance maps, patrols
(SLP, RLP, static) and the pan-tilt MPC."""
