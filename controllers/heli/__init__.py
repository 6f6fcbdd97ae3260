"""RCopterX helicopter control (thesis Ch. 6): model, linearisation, MPC, estimation."""
