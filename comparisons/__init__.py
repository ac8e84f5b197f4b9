"""Fits of GSH and the mu(I) rheology to DEM results: models, weighted fits with standard
errors and information criteria, model selection."""

from .fitting import FitError, FitResult, fit
from .selection import compare

__all__ = ["FitError", "FitResult", "fit", "compare"]
