"""Figures of the paper (:mod:`~lelib.viz.plots`: Figs. 4–15 and their kin) and arm views
(:mod:`~lelib.viz.armview`)."""
