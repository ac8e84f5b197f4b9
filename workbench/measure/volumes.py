"""Exact volumes of spheres cut by planes, for packing fractions of slabs and bins."""

from __future__ import annotations

import numpy as np


def sphere_slab_volume(center, radius, lo: float, hi: float) -> np.ndarray:
    """Volume of each sphere inside the slab ``lo <= s <= hi`` along one axis.

    ``V = pi [r^2 s - s^3/3]`` evaluated between the cut heights relative to the centre,
    clipped to ``[-r, r]``. A sphere wholly inside gives ``4/3 pi r^3``:

    >>> round(float(sphere_slab_volume([0.0], [1.0], -5, 5)[0] / (4 / 3 * np.pi)), 12)
    1.0
    >>> round(float(sphere_slab_volume([0.0], [1.0], 0, 5)[0] / (2 / 3 * np.pi)), 12)  # a half
    1.0
    """
    c = np.asarray(center, dtype=float)
    r = np.asarray(radius, dtype=float)
    a = np.clip(lo - c, -r, r)
    b = np.clip(hi - c, -r, r)
    return np.pi * ((r * r * b - b**3 / 3) - (r * r * a - a**3 / 3))


def sphere_bins_volume(center, radius, edges) -> np.ndarray:
    """Volume of every sphere in every bin: ``(n_spheres, n_bins)`` from bin ``edges``."""
    c = np.asarray(center, dtype=float)[:, None]
    r = np.asarray(radius, dtype=float)[:, None]
    e = np.asarray(edges, dtype=float)[None, :]
    s = np.clip(e - c, -r, r)
    prim = r * r * s - s**3 / 3
    return np.pi * np.diff(prim, axis=1)
