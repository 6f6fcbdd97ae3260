"""Camera perception shared by the robot bed and AuRoPaS: the pinhole model, blob detection."""
