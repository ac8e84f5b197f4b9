"""Weighted means of repeated measurements of one coefficient (several transients,
cessations or Gammas of a sweep), for the fitted material (:mod:`comparisons.material_fit`).

The mean is the inverse-variance weighted one. Its error ``1 / sqrt(sum w)`` holds only where
the values scatter as their errors say; where they scatter more (``chi^2 / dof > 1``: the runs
disagree, e.g. DEM runs whose fits trade one parameter against another, or a material
coefficient that is not quite constant), the error is multiplied by the Birge ratio
``sqrt(chi^2 / dof)`` (Birge 1932; the Particle Data Group's scale factor ``S``), never by
less than 1. ``dof = n - 1``; one value is its own mean.

>>> m = wmean([1.0, 1.4], [0.1, 0.1])   # chi^2 = 2^2 + 2^2, 1 degree of freedom
>>> round(m.value, 12), round(m.chi2_dof, 9), round(m.error, 9)   # 0.1 / sqrt(2) * sqrt(8)
(1.2, 8.0, 0.2)
>>> m.note("runs")
'weighted mean of 2 runs, chi^2/dof = 8: error scaled by the Birge ratio sqrt(chi^2/dof) = 2.83'
>>> wmean([1.0, 1.05], [0.1, 0.1]).scaled
False
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class WeightedMean:
    """``value`` and ``error`` (Birge-scaled where ``chi2_dof > 1``) of ``n`` values;
    ``chi2_dof``: None for one value."""

    value: float
    error: float
    n: int
    chi2_dof: float | None

    @property
    def birge(self) -> float:
        """The factor applied to the error: ``max(1, sqrt(chi^2 / dof))``."""
        return max(1.0, math.sqrt(self.chi2_dof)) if self.chi2_dof is not None else 1.0

    @property
    def scaled(self) -> bool:
        return self.birge > 1.0

    def note(self, what: str = "runs") -> str:
        """How the mean was made, for a table's note (empty for one value)."""
        if self.chi2_dof is None:
            return ""
        text = f"weighted mean of {self.n} {what}, chi^2/dof = {self.chi2_dof:.3g}"
        if self.scaled:
            return text + (": error scaled by the Birge ratio sqrt(chi^2/dof) = "
                           f"{self.birge:.3g}")
        return text + " (<= 1: error not scaled)"


def wmean(values, errors) -> WeightedMean:
    """The inverse-variance weighted mean of ``values`` (errors ``errors``, all positive),
    its error scaled by the Birge ratio where the values scatter more than their errors
    (module docstring)."""
    v, e = np.asarray(values, dtype=float), np.asarray(errors, dtype=float)
    w = 1.0 / e**2
    mean = float(np.sum(w * v) / np.sum(w))
    error = float(1.0 / np.sqrt(np.sum(w)))
    if len(v) < 2:
        return WeightedMean(mean, error, len(v), None)
    chi2_dof = float(np.sum(w * (v - mean) ** 2) / (len(v) - 1))
    return WeightedMean(mean, error * max(1.0, math.sqrt(chi2_dof)), len(v), chi2_dof)


__all__ = ["WeightedMean", "wmean"]
