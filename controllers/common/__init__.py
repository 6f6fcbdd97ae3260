"""What every controller shares: angles, the QP solve-or-fallback, the role interfaces."""
