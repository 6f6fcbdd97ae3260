"""RCopterX (thesis Ch. 6): the flight room's loop (bed.py), one helicopter's parts
(craft.py), what a scenario asks to fly (spec.py), a formation's changes (changes.py),
the horizon study (horizon.py), the recording (recording.py)."""
