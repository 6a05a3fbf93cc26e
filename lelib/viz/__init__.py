"""Figures of the paper (:mod:`~lelib.viz.plots`: Figs. 4–15 and their kin), arm views
(:mod:`~lelib.viz.armview`) and the live figure the explorers draw on
(:mod:`~lelib.viz.live`: an interactive ipympl canvas refreshed by blitting)."""
