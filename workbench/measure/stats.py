"""Block averaging of correlated time series (Flyvbjerg & Petersen, J. Chem. Phys. 91, 461,
1989).

The series is repeatedly halved into blocks of twice the length. The standard error of the
mean grows with the block length until the blocks are longer than the correlation time, then
stays flat; the first level whose successor is not larger by more than one standard error of
the estimate is taken (the plateau). ``n_blocks`` is the number of blocks at that level, i.e.
roughly the number of independent samples.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class BlockEstimate:
    mean: float
    err: float
    n_blocks: int
    block_size: int

    def as_dict(self, name: str) -> dict[str, float | int]:
        return {name: self.mean, f"{name}_err": self.err}


def block_average(x, min_blocks: int = 8) -> BlockEstimate:
    """Mean and correlation-aware standard error of the series ``x``.

    For independent samples the error is the plain ``std / sqrt(n)``:

    >>> rng = np.random.default_rng(0)
    >>> est = block_average(rng.normal(size=4096))
    >>> abs(est.mean) < 3 * est.err, 0.01 < est.err < 0.02
    (True, True)
    """
    x = np.asarray(x, dtype=float)
    x = x[np.isfinite(x)]
    n = len(x)
    if n == 0:
        return BlockEstimate(math.nan, math.nan, 0, 0)
    if n < 2:
        return BlockEstimate(float(x[0]), math.nan, 1, 1)
    levels: list[tuple[float, float, int, int]] = []
    y, size = x, 1
    while len(y) >= min(min_blocks, n):
        m = len(y)
        se = float(np.std(y, ddof=1) / math.sqrt(m))
        levels.append((se, se / math.sqrt(2 * (m - 1)), m, size))
        if m < 2 * min_blocks:
            break
        half = m // 2
        y = 0.5 * (y[: 2 * half : 2] + y[1 : 2 * half : 2])
        size *= 2
    chosen = levels[-1]
    for cur, nxt in zip(levels, levels[1:], strict=False):
        if nxt[0] - cur[0] <= cur[1]:
            chosen = cur if cur[0] >= nxt[0] else nxt
            break
    se, _, m, size = chosen
    return BlockEstimate(float(np.mean(x)), se, m, size)


def ratio_error(a: float, a_err: float, b: float, b_err: float) -> float:
    """Standard error of ``a / b`` for independent ``a`` and ``b`` (first order)."""
    return abs(a / b) * math.hypot(a_err / a, b_err / b)
