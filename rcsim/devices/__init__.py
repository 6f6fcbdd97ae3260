"""Plant-side emulation of the hardware the controllers talk to."""
