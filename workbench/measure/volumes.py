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


def sphere_bins_total(center, radius, edges) -> np.ndarray:
    """``sphere_bins_volume(...).sum(axis=0)`` without the dense (spheres x bins) array: the
    volume below each edge is the full volume of the spheres wholly below it (a sorted
    cumulative sum) plus the caps of those it cuts (:func:`workbench.cg.support.support_pairs`).

    >>> rng = np.random.default_rng(0)
    >>> c, r, e = rng.random(50), rng.uniform(0.01, 0.2, 50), np.linspace(-0.1, 1.1, 13)
    >>> bool(np.allclose(sphere_bins_total(c, r, e), sphere_bins_volume(c, r, e).sum(axis=0),
    ...                  rtol=1e-12, atol=1e-15))
    True
    """
    from workbench.cg.support import support_pairs

    c = np.asarray(center, dtype=float)
    r = np.asarray(radius, dtype=float)
    e = np.asarray(edges, dtype=float)
    full = 4.0 / 3.0 * np.pi * r**3
    top = c + r
    order = np.argsort(top)
    below = np.concatenate([[0.0], np.cumsum(full[order])])[
        np.searchsorted(top[order], e, side="right")]
    edge, sphere, s, _ = support_pairs(e, c, r, period=None)
    inside = np.abs(s) < r[sphere]  # the edge cuts the sphere
    rr = r[sphere][inside]
    ss = s[inside]
    cap = np.pi * (rr * rr * ss - ss**3 / 3 + 2 * rr**3 / 3)
    below = below + np.bincount(edge[inside], weights=cap, minlength=len(e))
    return np.diff(below)
