"""Kernel support: the (grid point, item) pairs a compact kernel connects, found without a dense
(points x items) array, so that a profile costs O(items x points within the cutoff).

For each item with centre ``c`` and reach ``r`` (the kernel cutoff, plus half the branch
extent for a contact), the grid points in ``[c - r, c + r]`` are found by ``searchsorted`` on
the sorted grid; along a periodic axis also those in the images shifted by ``+-L``. Each pair
carries the offset ``s = grid - c`` of that image, which equals the minimum-image offset of
:meth:`Coordinates.offsets` whenever ``r < L / 2``; :func:`support_pairs` returns None beyond
that (the caller then falls back to the dense computation).

>>> g = np.linspace(0.0, 1.0, 11)
>>> p, i, s, ptr = support_pairs(g, np.array([0.5]), np.array([0.15]), period=None)
>>> p.tolist(), np.round(s, 12).tolist()
([4, 5, 6], [-0.1, 0.0, 0.1])
>>> p, i, s, ptr = support_pairs(g, np.array([0.02]), np.array([0.05]), period=1.0)
>>> p.tolist(), np.round(s, 12).tolist()   # point 10 (at 1.0) is the image of point 0
([10, 0], [-0.02, -0.02])
"""

from __future__ import annotations

import numpy as np


def _ranges(grid: np.ndarray, centre: np.ndarray, reach: np.ndarray
            ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Pairs sorted by item: ``(point, item, indptr)``, item ``k`` owning the pairs
    ``indptr[k]:indptr[k + 1]``."""
    lo = np.searchsorted(grid, centre - reach, side="left")
    hi = np.searchsorted(grid, centre + reach, side="right")
    counts = np.maximum(hi - lo, 0)
    indptr = np.zeros(len(centre) + 1, dtype=np.int64)
    np.cumsum(counts, out=indptr[1:])
    # point index: lo of the item plus 0, 1, ... within its run
    point = np.arange(indptr[-1]) - np.repeat(indptr[:-1] - lo, counts)
    return point, np.repeat(np.arange(len(centre)), counts), indptr


def support_pairs(grid: np.ndarray, centre: np.ndarray, reach: np.ndarray,
                  period: float | None
                  ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray] | None:
    """``(point, item, offset, indptr)`` of every grid point within ``reach`` of an item's
    centre (grid sorted ascending), sorted by item: item ``k`` owns the pairs
    ``indptr[k]:indptr[k + 1]`` (the column pointers of a sparse CSC matrix). ``period``: the
    length of a periodic axis, or None. Returns None when a reach is not below half the
    period (pairs with two images)."""
    centre = np.asarray(centre, dtype=float)
    reach = np.broadcast_to(np.asarray(reach, dtype=float), centre.shape)
    if period is None:
        point, item, indptr = _ranges(grid, centre, reach)
        return point, item, grid[point] - centre[item], indptr
    if len(reach) and float(np.max(reach)) >= 0.5 * period:
        return None
    centre = centre - period * np.floor((centre - grid[0]) / period)  # into [g0, g0 + L)
    # the grid's periodic images around [g0, g0 + L), searched in one sorted array
    images = range(-1, int(np.ceil((grid[-1] - grid[0]) / period)) + 1)
    ext = np.concatenate([grid + k * period for k in images])
    index = np.tile(np.arange(len(grid)), len(images))
    order = np.argsort(ext, kind="stable")
    ext, index = ext[order], index[order]
    point, item, indptr = _ranges(ext, centre, reach)
    return index[point], item, ext[point] - centre[item], indptr
