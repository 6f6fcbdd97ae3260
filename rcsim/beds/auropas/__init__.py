"""AuRoPaS (thesis Ch. 5): the robot bed with the PTZ rigs (bed.py), the patrol maps
(maps.py), the recording (recording.py)."""
