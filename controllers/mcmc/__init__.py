"""The thesis' MCMC samplers (Chapters 3–4) as a library: one robot's planner, or a
vectorised Monte Carlo engine over runs × vehicles that reproduces the numerical studies."""
