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


def block_average_columns(x, min_blocks: int = 8) -> list[BlockEstimate]:
    """:func:`block_average` of every column of ``x`` (frames, columns), vectorised over the
    columns that are finite throughout (the others go one by one); the same numbers.

    >>> x = np.random.default_rng(1).normal(size=(300, 3))
    >>> block_average_columns(x)[2] == block_average(x[:, 2])
    True
    """
    x = np.asarray(x, dtype=float)
    if x.ndim != 2:
        raise ValueError(f"expected (frames, columns), got shape {x.shape}")
    n, ncol = x.shape
    finite = np.all(np.isfinite(x), axis=0)
    out: list[BlockEstimate | None] = [None] * ncol
    for j in np.flatnonzero(~finite):
        out[j] = block_average(x[:, j], min_blocks)
    cols = np.flatnonzero(finite)
    if n < 2 or not len(cols):
        return [e if e is not None else block_average(x[:, j], min_blocks)
                for j, e in enumerate(out)]
    y, size = x[:, cols], 1
    levels = []  # (se per column, its error, blocks, block size)
    while len(y) >= min(min_blocks, n):
        m = len(y)
        se = np.std(y, axis=0, ddof=1) / math.sqrt(m)
        levels.append((se, se / math.sqrt(2 * (m - 1)), m, size))
        if m < 2 * min_blocks:
            break
        half = m // 2
        y = 0.5 * (y[: 2 * half : 2] + y[1 : 2 * half : 2])
        size *= 2
    means = np.mean(x[:, cols], axis=0)
    chosen = np.full(len(cols), len(levels) - 1)   # level index per column
    pick = np.full(len(cols), -1)
    for k, (cur, nxt) in enumerate(zip(levels, levels[1:], strict=False)):
        hit = (pick < 0) & (nxt[0] - cur[0] <= cur[1])
        pick[hit] = np.where(cur[0][hit] >= nxt[0][hit], k, k + 1)
    chosen = np.where(pick >= 0, pick, chosen)
    for c, j in enumerate(cols):
        se, _, m, size = levels[chosen[c]]
        out[j] = BlockEstimate(float(means[c]), float(se[c]), m, size)
    return out


def ratio_error(a: float, a_err: float, b: float, b_err: float) -> float:
    """Standard error of ``a / b`` for independent ``a`` and ``b`` (first order)."""
    return abs(a / b) * math.hypot(a_err / a, b_err / b)
