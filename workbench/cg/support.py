"""Kernel support: the (grid point, item) pairs a compact kernel connects, found without a dense
(points x items) array, so that a profile costs O(items x points within the cutoff).

For each item with centre ``c`` and reach ``r`` (the kernel cutoff, plus half the branch
extent for a contact), the grid points in ``[c - r, c + r]`` are found by ``searchsorted`` on
the sorted grid; along a periodic axis also those in the images shifted by ``+-L``. Each pair
carries the offset ``s = grid - c`` of that image, which equals the minimum-image offset of
:meth:`Coordinates.offsets` whenever ``r < L / 2``; :func:`support_pairs` returns None beyond
that (the caller then falls back to the dense computation).

>>> g = np.linspace(0.0, 1.0, 11)
>>> p, i, s = support_pairs(g, np.array([0.5]), np.array([0.15]), period=None)
>>> p.tolist(), np.round(s, 12).tolist()
([4, 5, 6], [-0.1, 0.0, 0.1])
>>> p, i, s = support_pairs(g, np.array([0.02]), np.array([0.05]), period=1.0)
>>> p.tolist(), np.round(s, 12).tolist()         # the image at 1.02 reaches the point 1.0
([0, 10], [-0.02, -0.02])
"""

from __future__ import annotations

import numpy as np


def _ranges(grid: np.ndarray, centre: np.ndarray, reach: np.ndarray
            ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    lo = np.searchsorted(grid, centre - reach, side="left")
    hi = np.searchsorted(grid, centre + reach, side="right")
    counts = np.maximum(hi - lo, 0)
    item = np.repeat(np.arange(len(centre)), counts)
    # point index: lo of the item plus 0, 1, ... within its run
    starts = np.cumsum(counts) - counts
    point = np.repeat(lo, counts) + np.arange(counts.sum()) - np.repeat(starts, counts)
    return point, item, grid[point] - centre[item]


def support_pairs(grid: np.ndarray, centre: np.ndarray, reach: np.ndarray,
                  period: float | None) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
    """``(point, item, offset)`` of every grid point within ``reach`` of an item's centre
    (grid sorted ascending). ``period``: the length of a periodic axis, or None. Returns None
    when a reach is not below half the period (pairs with two images)."""
    centre = np.asarray(centre, dtype=float)
    reach = np.broadcast_to(np.asarray(reach, dtype=float), centre.shape)
    if period is None:
        return _ranges(grid, centre, reach)
    if len(reach) and float(np.max(reach)) >= 0.5 * period:
        return None
    centre = centre - period * np.floor((centre - grid[0]) / period)  # into [g0, g0 + L)
    images = range(-1, int(np.ceil((grid[-1] - grid[0]) / period)) + 1)
    parts = [_ranges(grid, centre + k * period, reach) for k in images]
    return tuple(np.concatenate([p[k] for p in parts]) for k in range(3))
