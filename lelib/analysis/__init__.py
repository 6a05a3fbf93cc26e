"""Sections 3–4 of the paper: trajectories (:mod:`~lelib.analysis.trajectory`), coefficient
histories, drive forces and ablations (:mod:`~lelib.analysis.ablation`), the extremum analysis
of the coefficients (:mod:`~lelib.analysis.extrema`) and forward dynamics
(:mod:`~lelib.analysis.simulation`)."""
