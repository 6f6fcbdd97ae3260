"""The e-puck robot stack of the thesis' §4.5: perception on the PC, navigation onboard."""
