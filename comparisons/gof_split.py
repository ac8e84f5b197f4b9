"""Goodness of fit of a transient's law whose noise may be correlated along the series.

A start-up transient rises in its first part and is flat in its last. The noise variance is
measured model-free in the flat **tail** (the second half, less a straight line), the
misfit in the **head** (the first half's residuals about the fitted law), and their ratio is
an F statistic on two disjoint stretches of the series:

``F = s_head^2 / s_tail^2``, ``s_head^2 = sum(e_head^2) / (h - k_s tau)``,
``s_tail^2 = sum(d_tail^2) / (n - h - 2 tau)``

with ``k_s`` the fitted parameters charged to this series and ``tau = (1 + r) / (1 - r)``.
Snapshot noise correlated over a few snapshots (the DEM's) makes a fit or a line take
``~tau`` times more of the variance per parameter, and each sample variance vary more than
as many independent terms: for AR(1) noise of lag-1 correlation ``r`` by
``(1 + r^2) / (1 - r^2)``, so both degrees of freedom are divided by it. ``r`` is measured in
the tails (model-free, pooled over the series of the run, taken at its upper 2-sigma value).

The white-noise test (the fit's residual variance over a lag-1 second-difference noise
estimate, :func:`comparisons.transients.goodness_of_fit`) alone, with a whiteness screen for
the rest, read mildly correlated noise (r = 0.4-0.6, which passed the screen) as misfit:
22-40 % of right fits "failed" at a nominal 0.27 % (review of 2026-12-24). The head/tail test
alone misses a misfit spread evenly over the series (it looks like correlated noise to it).
:func:`combined_verdict` therefore calls a fit inconsistent only when both fail, consistent
when the white test passes, and undecidable otherwise.

A law that misses the rise shows in the head; noise that grows with the signal (the DEM's
P fluctuations grow with P) makes the head's noise smaller than the tail's, so the test
errs towards passing.

>>> rng = np.random.default_rng(0)
>>> x = np.linspace(0, 1, 120); law = 1 - np.exp(-8 * x)
>>> y = law + 0.01 * rng.normal(size=120)
>>> g = split_goodness_of_fit([y], [law], 0)
>>> g["p"] > 0.01, 0.5 < g["F"][0] < 1.5
(True, True)
>>> bump = 0.1 * np.exp(-((x - 0.2) / 0.05) ** 2)   # an overshoot the law misses
>>> split_goodness_of_fit([y + bump], [law], 0)["p"] < 1e-6
True
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

#: fewer effective degrees of freedom than this in either stretch: the test cannot decide
MIN_EFFECTIVE_DOF = 4.0
#: the largest lag-1 tail correlation taken (beyond it the tail holds ~1 independent value)
MAX_TAIL_CORRELATION = 0.95


def _detrended(y: np.ndarray) -> np.ndarray:
    t = np.arange(len(y), dtype=float)
    return y - np.polyval(np.polyfit(t, y, 1), t)


def tail_correlation(tails: Sequence[np.ndarray]) -> float:
    """The lag-1 correlation of the tails' noise (each less a straight line), pooled over the
    tails (the series of one run share their snapshots' correlation), corrected for Kendall's
    bias ``-(1 + 3 r) / n``, raised by two of its standard errors ``sqrt((1 - r^2) / n)`` and
    clipped to ``[0,`` :data:`MAX_TAIL_CORRELATION` ``]``.

    >>> rng = np.random.default_rng(1)
    >>> 0.0 < tail_correlation([rng.normal(size=1000), rng.normal(size=1000)]) < 0.06
    True
    """
    ds = [_detrended(np.asarray(y, dtype=float)) for y in tails]
    ss = sum(float(np.dot(d, d)) for d in ds)
    n = sum(len(d) for d in ds)
    r = sum(float(np.dot(d[:-1], d[1:])) for d in ds) / ss if ss > 0 else 0.0
    r = min(max(r + (1 + 3 * r) / n, 0.0), MAX_TAIL_CORRELATION)
    # its upper 2-sigma value: an underestimated correlation counts noise as misfit (from two
    # 60-point tails of AR(1) noise at r = 0.8 the estimate scatters by 0.07)
    return min(r + 2.0 * float(np.sqrt((1.0 - r * r) / n)), MAX_TAIL_CORRELATION)


def tail_variance(y: np.ndarray, r: float) -> tuple[float, int]:
    """``(variance, points - 2)`` of a flat tail's noise about a straight line, for noise of
    lag-1 correlation ``r``: a fitted line takes ~``2 tau_int`` of correlated noise's
    variance, not 2 (:func:`correlation_length`).

    >>> v, dof = tail_variance(np.random.default_rng(1).normal(size=2000), 0.0)
    >>> round(v, 1), dof
    (1.0, 1998)
    """
    d = _detrended(np.asarray(y, dtype=float))
    return float(np.dot(d, d)) / max(len(d) - 2.0 * correlation_length(r), 1.0), len(d) - 2


def correlation_length(r: float) -> float:
    """``(1 + r) / (1 - r)``: how many snapshots of AR(1) noise count as one independent
    value for a mean (the integrated autocorrelation time)."""
    return (1 + r) / (1 - r)


def split_goodness_of_fit(series: Sequence[np.ndarray], fitted: Sequence[np.ndarray],
                          k: int, names: Sequence[str] = ("P", "sigma_s")) -> dict[str, object]:
    """The head/tail F test (module docstring) of each series against its fitted curve, ``k``
    parameters fitted to all the series together (``k / len(series)`` charged to each);
    ``p`` the smallest upper-tail probability times the number of series (Bonferroni), None
    with ``undecidable`` saying why where a stretch has too few effective degrees of freedom
    (:data:`MIN_EFFECTIVE_DOF`)."""
    from scipy.stats import f as f_dist

    k_s = k / max(len(series), 1)
    series = [np.asarray(y, dtype=float) for y in series]
    r = tail_correlation([y[len(y) // 2:] for y in series])
    F, p, dofs, corr, why = [], [], [], [], []
    for name, y, m in zip(names, series, fitted, strict=False):
        m = np.asarray(m, dtype=float)
        n = len(y)
        h = n // 2
        var_t, dof_t = tail_variance(y[h:], r)
        inflate = (1 + r * r) / (1 - r * r)
        dof_h = h - k_s
        e = y[:h] - m[:h]
        # the fit absorbs ~k_s tau_int of correlated noise's variance
        left = h - k_s * correlation_length(r)
        var_h = float(np.dot(e, e) / left) if left > 1 else float("nan")
        d1, d2 = dof_h / inflate, dof_t / inflate
        corr.append(r)
        dofs.append((float(d1), float(d2)))
        F.append(var_h / var_t if var_t > 0 else float("inf"))
        if min(d1, d2) < MIN_EFFECTIVE_DOF:
            why.append(f"{name}: {min(d1, d2):.1f} effective degrees of freedom (tail noise "
                       f"correlated, r = {r:.2f}); at least {MIN_EFFECTIVE_DOF:g} needed")
            p.append(float("nan"))
        else:
            p.append(float(f_dist.sf(F[-1], d1, d2)))
    ok = [q for q in p if np.isfinite(q)]
    out_p = None if why or not ok else min(1.0, len(series) * min(ok))
    return {"F": [float(x) for x in F], "p_series": p, "dof": dofs, "tail_correlation": corr,
            "undecidable": "; ".join(why), "p": out_p,
            "series": list(names[:len(series)]),
            "test": "F = head residual variance / tail noise variance (line removed) per "
                    "series, degrees of freedom / (1 + r^2)/(1 - r^2) for the tail's lag-1 "
                    "correlation r, upper tail, Bonferroni over the series"}


def combined_verdict(white: dict[str, object], split: dict[str, object],
                     p_fail: float) -> dict[str, object]:
    """One goodness of fit from the white-noise test (residuals over the lag-1 noise, powerful
    against any smooth misfit, but it reads correlated noise as misfit) and the head/tail
    test (valid for correlated noise, but a misfit spread evenly over the series looks like
    correlated noise to it):

    * the white test passes: consistent (its ``p``);
    * it fails and the head/tail test fails too: inconsistent (the head/tail ``p``);
    * it fails and the head/tail test passes or cannot decide: ``p`` None, ``undecidable``
      says that misfit and correlated noise cannot be told apart here.

    So a verdict of "inconsistent" needs the test that correlated noise does not fool
    (tests/test_claims.py: none of 700 right fits with AR(1) noise r = 0-0.8 is called
    inconsistent).

    >>> combined_verdict({"p": 0.5, "F": [1.0, 1.1]}, {"p": 0.4}, 0.0027)["p"]
    0.5
    >>> v = combined_verdict({"p": 1e-9, "F": [3.0, 1.0]}, {"p": 0.3, "F": [1.1, 1.0],
    ...                       "tail_correlation": [0.6, 0.6], "undecidable": ""}, 0.0027)
    >>> v["p"] is None, "cannot be told apart" in v["undecidable"]
    (True, True)
    """
    out = {**split, "white_F": white.get("F"), "white_p": white.get("p"),
           "split_F": split.get("F"), "split_p": split.get("p")}
    wp, sp = white.get("p"), split.get("p")
    if wp is not None and wp >= p_fail:
        return {**out, "F": white.get("F"), "p": wp, "undecidable": "",
                "test": "white-noise F (residual over lag-1 noise variance): consistent"}
    if sp is not None and sp < p_fail:
        return {**out, "p": sp, "undecidable": "",
                "test": "inconsistent with white noise and with correlated noise (head/tail F)"}
    r = max(split.get("tail_correlation") or [0.0])
    why = split.get("undecidable") or (
        f"head/tail F = {', '.join(f'{f:.3g}' for f in split.get('F') or [])}, p = {sp:.2g}"
        if sp is not None else "")
    return {**out, "F": white.get("F"), "p": None, "undecidable": (
        "the residuals exceed white noise (F = " + ", ".join(
            f"{f:.3g}" for f in white.get("F") or []) + f", p = {wp:.2g}) but not noise "
        f"correlated along the series (tail lag-1 correlation up to {r:.2f}; {why}): misfit "
        "and correlated snapshot noise cannot be told apart here"),
        "test": "white-noise F fails, head/tail F does not: undecidable"}
