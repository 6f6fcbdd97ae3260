"""The robot test bed (thesis §4.5): the closed loop (bed.py), a field to search with
Algorithm 3.1 on the robots (field.py), the metrics (metrics.py), the recording
(recording.py)."""
