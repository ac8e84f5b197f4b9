"""Coarse-graining kernels in one dimension (MercuryCG style): Gaussian (cut at 3w and
renormalised), Lucy, Heaviside. Each has a density ``phi(s)`` (integral 1) and its
cumulative ``Phi(s)``, used for the line integral of contact terms along branch vectors.

>>> k = Kernel("lucy", 1.0)
>>> float(k.cdf(k.cutoff)), float(k.cdf(0.0))
(1.0, 0.5)
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.special import erf

KINDS = ("gaussian", "lucy", "heaviside")
_ERF3 = math.erf(3 / math.sqrt(2))


@dataclass(frozen=True)
class Kernel:
    """``kind`` with width ``w`` (m): Gaussian standard deviation (cut at 3w), Lucy cutoff
    radius, Heaviside full bin width."""

    kind: str
    w: float

    def __post_init__(self):
        if self.kind not in KINDS:
            raise ValueError(f"kernel {self.kind!r}; allowed: {', '.join(KINDS)}")
        if not self.w > 0:
            raise ValueError(f"kernel width {self.w!r}; allowed value > 0")

    @property
    def cutoff(self) -> float:
        return {"gaussian": 3 * self.w, "lucy": self.w, "heaviside": self.w / 2}[self.kind]

    def weight(self, s) -> np.ndarray:
        s = np.asarray(s, dtype=float)
        out = np.zeros_like(s)
        inside = np.abs(s) < self.cutoff  # evaluate only inside the support
        x = s[inside]
        if self.kind == "gaussian":
            out[inside] = np.exp(-0.5 * (x / self.w) ** 2) / (math.sqrt(2 * math.pi) * self.w
                                                              * _ERF3)
        elif self.kind == "lucy":
            r = np.abs(x) / self.w
            out[inside] = 5.0 / (4.0 * self.w) * (1 + 3 * r) * (1 - r) ** 3
        else:
            out[inside] = 1.0 / self.w
        return out

    def cdf(self, s) -> np.ndarray:
        s = np.clip(np.asarray(s, dtype=float), -self.cutoff, self.cutoff)
        if self.kind == "gaussian":
            return 0.5 + 0.5 * erf(s / (math.sqrt(2) * self.w)) / _ERF3
        if self.kind == "lucy":
            r = np.abs(s) / self.w
            half = 1.25 * (r - 2 * r**3 + 2 * r**4 - 0.6 * r**5)  # int_0^r of the density
            return 0.5 + np.sign(s) * half
        return s / self.w + 0.5

    def segment(self, s_i, s_j) -> np.ndarray:
        """``int_0^1 phi(s_i + t (s_j - s_i)) dt``: the kernel averaged along the straight
        branch from a point at offset ``s_i`` to one at ``s_j`` (offsets = y - y_particle)."""
        s_i = np.asarray(s_i, dtype=float)
        s_j = np.asarray(s_j, dtype=float)
        d = s_j - s_i
        small = np.abs(d) < 1e-12 * self.w
        out = (self.cdf(s_j) - self.cdf(s_i)) / np.where(small, 1.0, d)
        if small.any():  # a branch (nearly) perpendicular to the resolved axis
            out[small] = self.weight(0.5 * (s_i + s_j)[small])
        return out
