"""The thesis' MCMC samplers (Chapters 3–4) as a library: one robot's planner, or a
vectorised Monte Carlo engine over runs × vehicles that reproduces the numerical studies."""

from pathlib import Path

from controllers.common.jit_cache import drop_stale

# The compiled loops inline code across modules (vmcmc.py takes kernel.py's step and
# local_regression.py's regression): numba's cache sees changes to a function's own file
# only, so the package's cache is dropped whenever any of its modules changed.
drop_stale(Path(__file__).parent)
