"""Granular workbench: LIGGGHTS simple-shear and tapping runs from scene files, their
steady-state summaries, and (in sibling packages) the GSH model and the fits."""

__version__ = "0.1.0"
