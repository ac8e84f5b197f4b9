"""Exponent estimators that are validated before they are quoted (issue 14, item 3).

The fit report quotes three exponents: the small-I exponent ``alpha`` of
``mu - mu1 ~ I^alpha`` (GSH: 2, mu(I): 1), the Bagnold exponent ``n`` of ``T_k = c v_s^n``
per volume fraction (GSH, Bagnold: 2) and the Haff cooling exponent ``m`` of
``T_k = T0 / (1 + t/tau)^m`` (GSH, Haff: 2). Each has

* an **estimator**, a least-squares fit whose one nonlinear parameter is profiled on a grid
  (the others are linear and solved exactly at each grid value: fast enough to be run a few
  hundred times per quoted number, and without local minima):

  - ``alpha``: ``mu1 + c I^alpha`` on a window chosen from the data, ``I <= WINDOW_FRACTION
    * I0`` with ``I0`` from mu(I) fitted over the full range; the whole range when the data
    do not determine ``I0`` (they do not bend). mu(I)'s local exponent is ``I0 / (I0 + I)``,
    so a window that reaches past I0 does not measure the small-I exponent (the lowest 60 %
    of the I values of a sweep to I = 0.5 with I0 = 0.3 gave 0.56 for a true 1). Its error
    is the profile-likelihood one (half the width of ``Delta chi2 <= s``; the 2 sigma
    interval is ``Delta chi2 <= 4 s``, ``s = max(1, chi2_red)``): mu1 and alpha are
    strongly correlated and the interval is skewed.
  - ``n``: ``c v_s^n`` with the given errors, as :func:`comparisons.rheology.fit_per_phi`
    fits it (the same objective, the same numbers); error from the covariance, scaled by
    ``max(1, chi2_red)``.
  - ``m``: ``ln T_k = ln T0 - m ln(1 + t/tau)``, as :func:`comparisons.cooling.fit_cooling`
    fits it; error from the covariance scaled by ``chi2_red``.

* a **validation harness** (:func:`validate`): synthetic tables of the laws at the data's
  own abscissae, errors and amplitudes (both laws for ``alpha``: mu(I) as the data's mu(I)
  fit, GSH as its ``mu1 + c2 I^2`` fit; for ``n`` and ``m`` the law's 2 and the fitted
  value), ``trials`` seeded draws each, through the whole estimator (window choice
  included). The mean bias must be within ``BIAS_MAX`` and the 2 sigma interval must hold the
  truth in at least ``COVERAGE_MIN`` of the trials (a trial without an estimate counts as
  a miss), for every law; otherwise the verdict is **cannot decide** and the report quotes
  no value (the estimate is kept, marked, for diagnosis).

* a **local exponent** against the abscissa (:func:`local_alpha`, :func:`local_power`,
  :func:`local_haff`): the law fitted in windows one decade wide, stepped by half a decade
  (adjacent rows share points), each with its error and number of points, so that a
  crossover (quasi-static to inertial) shows instead of being averaged into one number.

>>> rng = np.random.default_rng(1)
>>> I = np.geomspace(3e-3, 0.5, 16)
>>> law = mu_of_I(I, 0.38, 0.64, 0.3)           # true small-I exponent 1, I0 = 0.3
>>> est = estimate_alpha(I, law + rng.normal(0, 0.002, I.size), np.full(I.size, 0.002))
>>> bool(est.window[1] < 0.04), bool(est.lo2 <= 1 <= est.hi2)
(True, True)
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .fitting import FitError, FitResult, fit
from .gsh_laws import gsh_mu_of_I
from .models import haff, mu_of_I, power_law, small_I_power

#: a validated estimator's mean bias is at most this (in the exponent)
BIAS_MAX = 0.1
#: ... and its 2 sigma interval holds the true exponent in at least this fraction of trials
COVERAGE_MIN = 0.9
#: synthetic tables per law in the report's validation (seeded)
TRIALS = 200
#: the small-I window ends at this fraction of the fitted I0 (mu(I)'s local exponent there
#: is 1 / (1 + WINDOW_FRACTION) = 0.91; the window's mean exponent is about 0.95)
WINDOW_FRACTION = 0.1
#: fewest points for the three-parameter small-I fit (two degrees of freedom)
MIN_POINTS = 5
#: the exponents of the two laws for alpha
ALPHA_LAWS = {"mu_I": 1.0, "gsh": 2.0}
#: the profiled grids (bounds as in the fits of :mod:`.rheology` and :mod:`.cooling`)
ALPHA_GRID = np.round(np.arange(0.1, 5.0 + 1e-9, 0.01), 6)
N_GRID = np.round(np.arange(0.0, 6.0 + 1e-9, 0.005), 6)
SEED = 20171


@dataclass
class Estimate:
    """An exponent with its error (and 2 sigma interval), the window it comes from, its fit
    (or why there is none)."""

    value: float | None
    error: float | None
    window: tuple[float, float]
    n_points: int
    lo2: float = math.nan
    hi2: float = math.nan
    fit: FitResult | None = None
    note: str = ""
    extra: dict[str, Any] = field(default_factory=dict)

    def covers(self, truth: float) -> bool:
        return self.value is not None and self.lo2 <= truth <= self.hi2


@dataclass
class Verdict:
    """The harness's answer for one estimate: ``decided`` when every law passed."""

    decided: bool
    reason: str
    laws: dict[str, dict[str, Any]]

    def text(self) -> str:
        return "validated" if self.decided else f"cannot decide: {self.reason}"


# --- profiled least squares ----------------------------------------------------------------

def _linear_profile(design: np.ndarray, y: np.ndarray, w: np.ndarray):
    """Weighted least squares ``y ~ b design`` (one coefficient) for each grid value at once:
    ``design`` (G, n, 1) -> chi-square (G,) and coefficients (G, 1), in closed form."""
    syy = float(np.sum(w * y * y))
    f = design[..., 0]
    sff, sfy = (w * f * f).sum(1), (w * f * y).sum(1)
    with np.errstate(all="ignore"):
        b = sfy / sff
        chi2 = syy - b * sfy
    return np.where(np.isfinite(chi2), np.maximum(chi2, 0.0), np.inf), b[:, None]


def _profile2(f: np.ndarray, ys: np.ndarray, w: np.ndarray, nonneg: bool = True):
    """Weighted least squares ``y ~ a + b f`` for every grid row of ``f`` (G, n) and every
    table of ``ys`` (T, n) at once (closed form, matrix products): chi-square, a and b, each
    (G, T). With ``nonneg``, a grid value whose best b is negative gets the chi-square of a
    constant (b = 0)."""
    sw, sf, sff = float(w.sum()), f @ w, (f * f) @ w
    sy, syy = ys @ w, (ys * ys) @ w
    sfy = (f * w) @ ys.T
    with np.errstate(all="ignore"):
        det = (sw * sff - sf**2)[:, None]
        a = (sff[:, None] * sy[None, :] - sf[:, None] * sfy) / det
        b = (sw * sfy - sf[:, None] * sy[None, :]) / det
        chi2 = syy[None, :] - a * sy[None, :] - b * sfy
    if nonneg:
        chi2 = np.where(b < 0, (syy - sy**2 / sw)[None, :], chi2)
    return np.where(np.isfinite(chi2), np.maximum(chi2, 0.0), np.inf), a, b


def _minimum(grid: np.ndarray, chi2: np.ndarray) -> np.ndarray:
    """Each column's minimum over the grid (``chi2`` (G,) or (G, T)), refined by the parabola
    through it and its neighbours."""
    c = np.asarray(chi2, float).reshape(len(grid), -1)
    cols = np.arange(c.shape[1])
    i = np.clip(np.argmin(c, axis=0), 1, len(grid) - 2)
    x0, x1, x2 = grid[i - 1], grid[i], grid[i + 1]
    c0, c1, c2 = c[i - 1, cols], c[i, cols], c[i + 1, cols]
    with np.errstate(all="ignore"):
        num = (x1 - x0) ** 2 * (c1 - c2) - (x1 - x2) ** 2 * (c1 - c0)
        den = (x1 - x0) * (c1 - c2) - (x1 - x2) * (c1 - c0)
        best = np.clip(x1 - 0.5 * num / den, x0, x2)
    edge = np.argmin(c, axis=0)
    plain = (edge == 0) | (edge == len(grid) - 1) | ~np.isfinite(best) | (den == 0)
    best = np.where(plain, grid[edge], best)
    return best if np.ndim(chi2) == 2 else float(best[0])


def _interval(grid: np.ndarray, delta: np.ndarray, level) -> tuple[Any, Any]:
    """Where each column of the profile ``delta`` (chi2 - its minimum; (G,) or (G, T))
    first crosses ``level`` on either side of its minimum (linear interpolation; the
    grid's end where it does not)."""
    d = np.asarray(delta, float).reshape(len(grid), -1)
    level = np.broadcast_to(np.asarray(level, float), (d.shape[1],))
    cols = np.arange(d.shape[1])
    i = np.argmin(d, axis=0)
    idx = np.arange(len(grid))[:, None]
    above = d > level[None, :]
    out = []
    for side in (-1, 1):
        cand = above & ((idx < i[None, :]) if side < 0 else (idx > i[None, :]))
        if side < 0:  # the last crossing below the minimum
            k = len(grid) - 1 - np.argmax(cand[::-1], axis=0)
        else:
            k = np.argmax(cand, axis=0)
        found = cand[k, cols]
        j = np.clip(k - side, 0, len(grid) - 1)
        with np.errstate(all="ignore"):
            f = (level - d[j, cols]) / (d[k, cols] - d[j, cols])
            x = grid[j] + f * (grid[k] - grid[j])
        out.append(np.where(found, x, grid[0] if side < 0 else grid[-1]))
    if np.ndim(delta) == 1:
        return float(out[0][0]), float(out[1][0])
    return out[0], out[1]


def _i0_profiles(inertial, ys, w) -> list[dict[str, Any]]:
    """:func:`fit_mu_I_profile` for every table of ``ys`` (T, n) at once."""
    grid = np.arange(math.log10(inertial.min()) - 2, 2.0 + 1e-9, 0.02)
    frac = inertial[None, :] / (10 ** grid[:, None] + inertial[None, :])
    chi2, _, _ = _profile2(frac, ys, w)
    low = chi2.min(axis=0)
    s = np.maximum(1.0, low / max(len(inertial) - 3, 1))
    lo, hi = _interval(grid, chi2 - low[None, :], s)
    best = _minimum(grid, chi2)
    return [{"I0": float(10 ** b), "lo": float(10 ** a), "hi": float(10 ** c),
             "determined": bool(a > grid[0] and c < grid[-1])}
            for a, b, c in zip(lo, best, hi, strict=True)]


def fit_mu_I_profile(inertial, mu, mu_err) -> dict[str, Any]:
    """mu(I) over the full range, ``mu1 + Delta I / (I0 + I)`` profiled in ``log10 I0``
    (``Delta >= 0``; I0 up to 100 as in :func:`comparisons.rheology.fit_mu`):
    ``{"I0", "lo", "hi", "determined"}``, ``determined`` when the ``Delta chi2 <= s``
    interval of I0 closes inside the grid (the data bend within their range or near it)."""
    inertial = np.asarray(inertial, float)
    return _i0_profiles(inertial, np.asarray(mu, float)[None, :],
                        np.asarray(mu_err, float) ** -2)[0]


def estimate_alpha(inertial, mu, mu_err, fraction: float = WINDOW_FRACTION,
                   i_max: float | None = None, with_fit: bool = False) -> Estimate:
    """``mu1 + c I^alpha`` on ``I <= fraction * I0`` (I0 from mu(I) over the full range,
    :func:`fit_mu_I_profile`; the full range when I0 is not determined), or on ``I <= i_max``
    when given. ``value`` is None when the window holds fewer than :data:`MIN_POINTS` points
    (``note`` says so). ``with_fit`` adds the :class:`FitResult` of the window (for the fit
    tables; its alpha error is the profile one)."""
    inertial, mu, mu_err = (np.asarray(a, float) for a in (inertial, mu, mu_err))
    out = estimate_alpha_batch(inertial, mu[None, :], mu_err, fraction, i_max)[0]
    if with_fit and out.value is not None:
        sel = inertial <= out.extra["i_max"]
        out.fit = _window_fit(inertial[sel], mu[sel], mu_err[sel], out.value, out)
    return out


def estimate_alpha_batch(inertial, ys, mu_err, fraction: float = WINDOW_FRACTION,
                         i_max: float | None = None) -> list[Estimate]:
    """:func:`estimate_alpha` for every table of ``ys`` (T, n) at once (the harness's
    path; :func:`estimate_alpha` is this with one table)."""
    inertial, ys, mu_err = (np.asarray(a, float) for a in (inertial, ys, mu_err))
    w = mu_err**-2
    if i_max is None:
        i0s = [p["I0"] if p["determined"] else None for p in _i0_profiles(inertial, ys, w)]
    else:
        i0s = [None] * ys.shape[0]
    limits = [i_max if i_max is not None else (fraction * i0 if i0 is not None else math.inf)
              for i0 in i0s]
    out: list[Estimate | None] = [None] * ys.shape[0]
    groups: dict[bytes, list[int]] = {}
    for k, lim in enumerate(limits):
        groups.setdefault((inertial <= lim).tobytes(), []).append(k)
    for key, idx in groups.items():
        sel = np.frombuffer(key, dtype=bool)
        n = int(sel.sum())
        window = (float(inertial[sel].min()), float(inertial[sel].max())) if n else \
            (math.nan, math.nan)
        if n < MIN_POINTS:
            for k in idx:
                out[k] = Estimate(None, None, window, n, note=f"the window I <= "
                                  f"{limits[k]:.3g} (a tenth of the fitted I0) holds {n} "
                                  f"points, fewer than {MIN_POINTS}",
                                  extra={"I0": i0s[k], "i_max": limits[k]})
            continue
        x = inertial[sel]
        powers = (x / x.max())[None, :] ** ALPHA_GRID[:, None]
        chi2, _, _ = _profile2(powers, ys[idx][:, sel], w[sel])
        low = chi2.min(axis=0)
        s = np.maximum(1.0, low / (n - 3))
        lo1, hi1 = _interval(ALPHA_GRID, chi2 - low[None, :], s)
        lo2, hi2 = _interval(ALPHA_GRID, chi2 - low[None, :], 4 * s)
        best = _minimum(ALPHA_GRID, chi2)
        for j, k in enumerate(idx):
            note = ""
            if lo2[j] <= ALPHA_GRID[0] or hi2[j] >= ALPHA_GRID[-1]:
                note = f"the 2σ interval reaches the bound of alpha ({lo2[j]:.2g}-{hi2[j]:.2g})"
            out[k] = Estimate(float(best[j]), float(hi1[j] - lo1[j]) / 2, window, n,
                              float(lo2[j]), float(hi2[j]), note=note,
                              extra={"I0": i0s[k], "i_max": limits[k]})
    return out  # type: ignore[return-value]


def _window_fit(x, y, e, alpha, est: Estimate) -> FitResult | None:
    """The small-I fit of the window as a :class:`FitResult` (``mu1`` and ``c`` with their
    covariance errors), its alpha error replaced by the profile-likelihood one."""
    u = (x / x.max()) ** alpha
    c0 = float(np.polyfit(u, y, 1, w=1 / e)[0]) / x.max() ** alpha
    try:
        r = fit(small_I_power, x, y, e, p0=[float(y.min()) * 0.99, max(c0, 1e-9), alpha],
                names=["mu1", "c", "alpha"], bounds=([0, 0, 0.1], [3, 1e6, 5]),
                label="small_I_power", absolute_sigma="conservative")
    except FitError:
        return None
    r.report.update(window=list(est.window), alpha_profile=est.value,
                    alpha_interval_2sigma=[est.lo2, est.hi2],
                    alpha_error="profile likelihood (half the Delta chi2 <= max(1, chi2_red) "
                                "interval)")
    r.errors["alpha"] = float(est.error)
    return r


# --- the power laws: Bagnold and Haff ------------------------------------------------------

def estimate_power(x, y, yerr) -> Estimate:
    """``y = c x^n`` with the given errors (n in [0, 6]), the Bagnold fit of
    :func:`comparisons.rheology.fit_per_phi`: n profiled, c exact; its error from the
    covariance (the Jacobian at the minimum), scaled by ``max(1, chi2_red)``."""
    return estimate_power_batch(x, np.asarray(y, float)[None, :], yerr)[0]


def estimate_power_batch(x, ys, yerr) -> list[Estimate]:
    """:func:`estimate_power` for every table of ``ys`` (T, n) at once (the same errors)."""
    x, ys, w = np.asarray(x, float), np.asarray(ys, float), np.asarray(yerr, float) ** -2
    window = (float(x.min()), float(x.max()))
    n = len(x)
    if n < 3:
        return [Estimate(None, None, window, n, note=f"{n} points for 2 parameters")] * len(ys)
    lu = np.log(x / math.exp(np.mean(np.log(x))))
    f = np.exp(N_GRID[:, None] * lu[None, :])  # (G, n)
    sff, sfy = (f * f) @ w, (f * w) @ ys.T
    syy = (ys * ys) @ w
    chi2 = syy[None, :] - sfy**2 / sff[:, None]
    best = _minimum(N_GRID, chi2)
    fb = np.exp(best[:, None] * lu[None, :])  # (T, n) at each table's n
    c = (fb * ys * w).sum(1) / (fb * fb * w).sum(1)
    rss = ((ys - c[:, None] * fb) ** 2 * w).sum(1)
    # the covariance of (c, n) from the Jacobian, as scipy's least squares gives it
    j1, j2 = fb, c[:, None] * fb * lu[None, :]
    a11, a12, a22 = (w * j1 * j1).sum(1), (w * j1 * j2).sum(1), (w * j2 * j2).sum(1)
    with np.errstate(all="ignore"):
        var = a11 / (a11 * a22 - a12**2)
        err = np.sqrt(var * np.maximum(1.0, rss / (n - 2)))
    err = np.where(np.isfinite(err) & (var > 0), err, np.inf)
    return [Estimate(float(b), float(e), window, n, float(b - 2 * e), float(b + 2 * e),
                     extra={"chi2_red": float(r) / (n - 2)})
            for b, e, r in zip(best, err, rss, strict=True)]


def estimate_haff(t, T_k) -> Estimate:
    """``ln T_k = ln T0 - m ln(1 + t/tau)``, the fit of :func:`comparisons.cooling.fit_cooling`
    (uniform errors in ln T_k, covariance scaled by chi2_red): tau profiled over the same
    bounds, ln T0 and m exact; the error of m from the full covariance.

    >>> t = np.geomspace(1e-3, 1, 40); e = estimate_haff(t, haff(t, 2.0, 0.05, 2.0))
    >>> round(e.value, 4), round(e.extra["tau"], 4)
    (2.0, 0.05)
    """
    t, T_k = np.asarray(t, float), np.asarray(T_k, float)
    with np.errstate(all="ignore"):
        ok = np.isfinite(np.log(T_k))
    return estimate_haff_batch(t[ok], T_k[ok][None, :])[0]


def estimate_haff_batch(t, tks) -> list[Estimate]:
    """:func:`estimate_haff` for every curve of ``tks`` (T, n) at once (all T_k > 0)."""
    t = np.asarray(t, float)
    ys = np.log(np.asarray(tks, float))
    window = (float(t.min()), float(t.max()))
    n = len(t)
    if n < 4:
        return [Estimate(None, None, window, n, note=f"{n} points for 3 parameters")] * len(ys)
    span = max(float(t.max()), 1e-12)
    grid = np.arange(math.log(span) - 20, math.log(span) + 10 + 1e-9, 0.02)
    w = np.ones(n)
    chi2, _, _ = _profile2(-np.log1p(t[None, :] / np.exp(grid)[:, None]), ys, w,
                           nonneg=False)
    tau = np.exp(_minimum(grid, chi2))  # (T,)
    u = np.log1p(t[None, :] / tau[:, None])  # (T, n)
    su, suu = u.sum(1), (u * u).sum(1)
    sy, suy = ys.sum(1), (u * ys).sum(1)
    det = n * suu - su**2
    a = (suu * sy - su * suy) / det  # ln T0
    m = -(n * suy - su * sy) / det
    rss = ((ys - a[:, None] + m[:, None] * u) ** 2).sum(1)
    q = (t[None, :] / tau[:, None]) / (1 + t[None, :] / tau[:, None])
    # d model / d(ln T0, ln tau, m), per curve: the covariance as fit_cooling's
    jac = np.stack([np.ones_like(u), m[:, None] * q, -u], axis=2)  # (T, n, 3)
    out = []
    for k, jtj in enumerate(np.einsum("tni,tnj->tij", jac, jac)):
        try:
            cov = np.linalg.inv(jtj) * float(rss[k]) / (n - 3)
        except np.linalg.LinAlgError:
            out.append(Estimate(None, None, window, n, note="singular covariance"))
            continue
        err = math.sqrt(cov[2, 2]) if cov[2, 2] > 0 else math.inf
        mk = float(m[k])
        out.append(Estimate(mk, err, window, n, mk - 2 * err, mk + 2 * err,
                            extra={"tau": float(tau[k]), "T0": math.exp(float(a[k])),
                                   "rms_ln": math.sqrt(float(rss[k]) / (n - 3))}))
    return out


# --- the validation harness ----------------------------------------------------------------

def validate(estimator: Callable[[np.ndarray], Any], draw: Callable[[Any], np.ndarray],
             truth: float, trials: int = TRIALS, seed: int = SEED,
             batch: bool = False) -> dict[str, Any]:
    """Bias and 2 sigma coverage of ``estimator`` on ``trials`` synthetic tables
    ``draw(rng)`` whose true exponent is ``truth``: ``{"truth", "trials", "n_failed",
    "bias" (mean), "median_bias", "spread" (std), "coverage", "ok"}``. A trial whose
    estimator gives no value counts as not covering; the bias is over the others. With
    ``batch``, ``estimator`` takes all tables at once (T, n) and returns their estimates.

    >>> x = np.geomspace(1, 100, 6)
    >>> v = validate(lambda y: estimate_power(x, y, 0.05 * power_law(x, 1.0, 2.0)),
    ...              lambda rng: power_law(x, 1.0, 2.0) * (1 + 0.05 * rng.normal(size=6)),
    ...              2.0, trials=50)
    >>> v["ok"], abs(v["bias"]) < 0.05
    (True, True)
    """
    rng = np.random.default_rng(seed)
    tables = np.stack([draw(rng) for _ in range(trials)])
    estimates = estimator(tables) if batch else [estimator(y) for y in tables]
    est = np.asarray([e.value for e in estimates if e.value is not None], dtype=float)
    hit = sum(bool(e.covers(truth)) for e in estimates)
    n_ok = len(est)
    bias = float(est.mean() - truth) if n_ok else math.nan
    coverage = hit / trials
    return {"truth": float(truth), "trials": trials, "n_failed": trials - n_ok, "bias": bias,
            "median_bias": float(np.median(est) - truth) if n_ok else math.nan,
            "spread": float(est.std()) if n_ok else math.nan, "coverage": coverage,
            "ok": bool(n_ok and abs(bias) <= BIAS_MAX and coverage >= COVERAGE_MIN)}


def verdict(laws: dict[str, dict[str, Any]], what: str) -> Verdict:
    """Every law passed, or why not."""
    bad = []
    for name, v in laws.items():
        if v["ok"]:
            continue
        if v["n_failed"] == v["trials"]:
            bad.append(f"{name} (true {v['truth']:.3g}): no trial gave an estimate")
        else:
            bad.append(f"{name} (true {v['truth']:.3g}): bias {v['bias']:+.2f}, 2σ coverage "
                       f"{v['coverage']:.0%}")
    if not bad:
        return Verdict(True, "", laws)
    return Verdict(False, f"{what} fails on synthetic data at its own abscissae and errors "
                   f"({'; '.join(bad)}; needs |bias| <= {BIAS_MAX:g} and coverage >= "
                   f"{COVERAGE_MIN:.0%})", laws)


def alpha_laws(inertial, mu, mu_err) -> dict[str, tuple[float, np.ndarray]]:
    """The two laws matched to the data: mu(I) as the data's mu(I) fit, GSH as its
    ``mu1 + c2 I^2`` fit (a straight line / a parabola through the data's range when a fit
    fails). ``{name: (true small-I exponent, mu at each I)}``."""
    inertial, mu = np.asarray(inertial, float), np.asarray(mu, float)
    lo, rise, top = float(mu.min()), float(np.ptp(mu)) or 0.01, float(inertial.max())
    out = {}
    for name, model, p0, names, bounds, fallback in (
            ("mu_I", mu_of_I, [lo, float(mu.max()) + 0.1, float(np.median(inertial))],
             ["mu1", "mu2", "I0"], ([0, 0, 1e-8], [3, 5, 100]), lo + rise * inertial / top),
            ("gsh", gsh_mu_of_I, [lo, 1.0], ["mu1", "c2"], ([0, 0], [3, 1e6]),
             lo + rise * (inertial / top) ** 2)):
        try:
            r = fit(model, inertial, mu, mu_err, p0=p0, names=names, bounds=bounds,
                    absolute_sigma=False, label=name)
            clean = model(inertial, *r.params.values())
        except FitError:
            clean = fallback
        out[name] = (ALPHA_LAWS[name], clean)
    return out


def check_alpha(inertial, mu, mu_err, trials: int = TRIALS, seed: int = SEED,
                laws: dict[str, tuple[float, np.ndarray]] | None = None,
                **window: Any) -> tuple[Estimate, Verdict]:
    """The small-I exponent of the data (with its fit) and the harness's verdict: synthetic
    tables of both laws (:func:`alpha_laws`, or ``laws``) at the data's I, Gaussian noise of
    ``mu_err``, through :func:`estimate_alpha` with the same ``window`` arguments."""
    inertial, mu, mu_err = (np.asarray(a, float) for a in (inertial, mu, mu_err))
    est = estimate_alpha(inertial, mu, mu_err, with_fit=True, **window)
    laws = laws or alpha_laws(inertial, mu, mu_err)
    out = {}
    for k, (name, (truth, clean)) in enumerate(laws.items()):
        out[name] = validate(lambda ys: estimate_alpha_batch(inertial, ys, mu_err, **window),
                             lambda rng, c=clean: c + mu_err * rng.normal(size=c.size),
                             truth, trials, seed + k, batch=True)
    v = verdict(out, f"the small-I fit on {len(inertial)} points at I = "
                f"{inertial.min():.2g}-{inertial.max():.2g}")
    if v.decided and est.value is None:
        v = Verdict(False, est.note, out)
    return est, v


def check_power(x, y, yerr, law: float = 2.0, trials: int = TRIALS, seed: int = SEED,
                what: str = "T_k = c v_s^n") -> tuple[Estimate, Verdict]:
    """A power-law exponent (Bagnold) and its verdict: synthetic ``c x^n`` at the data's x and
    relative errors, n the law's and the fitted one, Gaussian noise of the given errors."""
    x, y, yerr = (np.asarray(a, float) for a in (x, y, yerr))
    est = estimate_power(x, y, yerr)
    rel = yerr / y
    truths = {"law": law} if est.value is None else {"law": law, "fitted": est.value}
    out = {}
    for k, (name, n) in enumerate(truths.items()):
        c = float(np.exp(np.mean(np.log(y) - n * np.log(x))))  # through the data's centre
        clean = power_law(x, c, n)
        out[name] = validate(lambda ys, cl=clean: estimate_power_batch(x, ys, rel * cl),
                             lambda rng, cl=clean: cl * (1 + rel * rng.normal(size=x.size)),
                             n, trials, seed + k, batch=True)
    v = verdict(out, f"{what} on {len(x)} points")
    if v.decided and est.value is None:
        v = Verdict(False, est.note, out)
    return est, v


def check_haff(t, T_k, law: float = 2.0, trials: int = TRIALS,
               seed: int = SEED) -> tuple[Estimate, Verdict]:
    """The Haff exponent and its verdict: synthetic ``T0 / (1 + t/tau)^m`` at the data's t,
    with the fitted T0 and tau, m the law's and the fitted one, log-normal noise of the fit's
    rms residual in ln T_k."""
    t, T_k = np.asarray(t, float), np.asarray(T_k, float)
    keep = np.isfinite(T_k) & (T_k > 0)
    t, T_k = t[keep], T_k[keep]
    est = estimate_haff(t, T_k)
    if est.value is None:
        return est, Verdict(False, est.note, {})
    sigma = max(est.extra["rms_ln"], 1e-4)
    out = {}
    for k, (name, m) in enumerate({"law": law, "fitted": est.value}.items()):
        clean = haff(t, est.extra["T0"], est.extra["tau"], m)
        out[name] = validate(lambda ys: estimate_haff_batch(t, ys),
                             lambda rng, cl=clean: cl * np.exp(sigma * rng.normal(size=t.size)),
                             m, trials, seed + k, batch=True)
    return est, verdict(out, f"the cooling fit on {len(t)} points")


# --- local exponents -----------------------------------------------------------------------

def windows(x, width: float = 1.0, step: float = 0.25, min_points: int = 3):
    """Windows one ``width`` (in decades) wide, each starting at a data point at least
    ``step`` decades after the previous start, with at least ``min_points`` points and not
    only points of the window before: ``(first x, last x, mask)`` per window.

    >>> [(lo, hi, int(m.sum())) for lo, hi, m in windows([1, 2, 5, 10, 20, 50, 100])]
    [(1.0, 10.0, 4), (2.0, 20.0, 4), (5.0, 50.0, 4), (10.0, 100.0, 4)]
    """
    x = np.asarray(x, float)
    starts = np.unique(x[x > 0])
    out, last, prev = [], None, -math.inf
    for lo in starts:
        if lo < prev * 10**step * (1 - 1e-9):
            continue
        prev = lo
        m = (x >= lo) & (x <= lo * 10**width * (1 + 1e-9))
        key = set(np.flatnonzero(m))
        if m.sum() >= min_points and (last is None or not key <= last):
            out.append((float(lo), float(x[m].max()), m))
            last = key
    return out


#: the note of a local exponent whose profile interval reaches the end of its grid
AT_GRID_EDGE = ("at the grid edge (alpha {lo:g}-{hi:g}): a bounded estimate, cannot decide")


def _row(lo, hi, m, value, error, note: str = "", edge: bool = False):
    """One local exponent; ``edge``: a bounded estimate (``note`` says why)."""
    return {"x_lo": float(lo), "x_hi": float(hi), "exponent": float(value),
            "error": float(error), "n_points": int(m.sum()), "edge": edge, "note": note}


def _local_alpha_one(x, y, w, mu1):
    """``c (x/x_max)^alpha`` fitted to ``y - mu1``: (alpha, its error) by the profile, and
    whether the profile's interval (or alpha itself) reaches an end of :data:`ALPHA_GRID`
    (the data bound alpha on one side only: no measurement)."""
    u = x / x.max()
    design = (u[None, :] ** ALPHA_GRID[:, None])[..., None]
    chi2, coef = _linear_profile(design, y - mu1, w)
    chi2[coef[:, 0] < 0] = float((w * (y - mu1) ** 2).sum())
    best = _minimum(ALPHA_GRID, chi2)
    s = max(1.0, float(np.min(chi2)) / max(len(x) - 2, 1))
    lo, hi = _interval(ALPHA_GRID, chi2 - np.min(chi2), s)
    return best, (hi - lo) / 2, bool(lo <= ALPHA_GRID[0] or hi >= ALPHA_GRID[-1])


def local_alpha(inertial, mu, mu_err, mu1: float, mu1_err: float = 0.0, width: float = 1.0,
                step: float = 0.25) -> list[dict[str, Any]]:
    """The local exponent of ``mu - mu1`` per window of I (at least 3 points): ``mu1 +
    c I^alpha`` with mu1 fixed (the small-I fit's), c and alpha free, alpha's error from the
    profile (given errors, scaled up by the scatter) added to the shift of alpha when mu1
    moves by its error. A window whose interval reaches an end of :data:`ALPHA_GRID` (with
    mu1 or mu1 -+ its error) is marked ``edge`` with the note :data:`AT_GRID_EDGE`: its
    value is where the grid stops, not a measurement.

    >>> I = np.geomspace(0.1, 0.19, 5)   # a window that barely bends: alpha runs to the end
    >>> r = local_alpha(I, 0.5 + 1e-3 * (I / 0.19) ** 5, np.full(5, 2e-4), 0.5)[0]
    >>> r["edge"], r["note"]
    (True, 'at the grid edge (alpha 0.1-5): a bounded estimate, cannot decide')
    """
    inertial, mu, mu_err = (np.asarray(a, float) for a in (inertial, mu, mu_err))
    rows = []
    for lo, hi, m in windows(inertial, width, step):
        x, y, w = inertial[m], mu[m], mu_err[m] ** -2
        a, err, edge = _local_alpha_one(x, y, w, mu1)
        if mu1_err > 0:
            am, _, edge_m = _local_alpha_one(x, y, w, mu1 - mu1_err)
            ap, _, edge_p = _local_alpha_one(x, y, w, mu1 + mu1_err)
            err = math.hypot(err, (ap - am) / 2)
            edge = edge or edge_m or edge_p
        note = AT_GRID_EDGE.format(lo=ALPHA_GRID[0], hi=ALPHA_GRID[-1]) if edge else ""
        rows.append(_row(lo, hi, m, a, err, note, edge=edge))
    return rows


def log_slope(x, y, yerr) -> tuple[float, float]:
    """Weighted least squares of ``ln y`` on ``ln x``: slope and its error (from the given
    errors, scaled up by the scatter when there are degrees of freedom and it is larger).

    >>> log_slope([1, 10, 100], [2, 200, 20000], [0.02, 2, 200])[0]
    2.0
    """
    lx, ly = np.log(np.asarray(x, float)), np.log(np.asarray(y, float))
    w = (np.asarray(y, float) / np.asarray(yerr, float)) ** 2
    sw, sx, sy = w.sum(), (w * lx).sum(), (w * ly).sum()
    sxx, sxy = (w * lx * lx).sum(), (w * lx * ly).sum()
    den = sw * sxx - sx**2
    slope = (sw * sxy - sx * sy) / den
    var = sw / den
    dof = len(lx) - 2
    if dof > 0:
        a = (sy - slope * sx) / sw
        var *= max(1.0, float((w * (ly - a - slope * lx) ** 2).sum()) / dof)
    return round(float(slope), 12), float(math.sqrt(var))


def local_power(x, y, yerr, width: float = 1.0, step: float = 0.25) -> list[dict[str, Any]]:
    """The local exponent of ``y ~ x^n`` per window of x: a log-log slope with its error
    (two points suffice; their slope's error is then from the given errors alone).

    >>> v = np.geomspace(0.3, 100, 8); rows = local_power(v, v**2 * (1 + v / 10), 0.01 * v**2)
    >>> rows[0]["exponent"] < 2.2 < rows[-1]["exponent"]
    True
    """
    x, y, yerr = (np.asarray(a, float) for a in (x, y, yerr))
    return [_row(lo, hi, m, *log_slope(x[m], y[m], yerr[m]))
            for lo, hi, m in windows(x, width, step, min_points=2)]


def local_haff(t, T_k, tau: float, width: float = 1.0,
               step: float = 0.25) -> list[dict[str, Any]]:
    """The local cooling exponent per window of t (at least 4 points): ``ln T_k = a - m ln(1
    + t/tau)`` with tau fixed (the global fit's), the error from the scatter in the window."""
    t, T_k = np.asarray(t, float), np.asarray(T_k, float)
    keep = (t > 0) & (T_k > 0)
    t, T_k = t[keep], T_k[keep]
    rows = []
    for lo, hi, m in windows(t, width, step, min_points=4):
        u = np.log1p(t[m] / tau)
        a = np.vstack([np.ones_like(u), -u]).T
        coef, *_ = np.linalg.lstsq(a, np.log(T_k[m]), rcond=None)
        res = np.log(T_k[m]) - a @ coef
        var = np.linalg.inv(a.T @ a)[1, 1] * float(res @ res) / (len(u) - 2)
        rows.append(_row(lo, hi, m, coef[1], math.sqrt(var)))
    return rows


# --- what the report carries -----------------------------------------------------------------

def _laws(v: Verdict) -> dict[str, dict[str, Any]]:
    return {k: {kk: d[kk] for kk in ("truth", "bias", "coverage", "trials", "n_failed")}
            for k, d in v.laws.items()}


def describe(est: Estimate, v: Verdict, key: str, laws: dict[str, float]) -> dict[str, Any]:
    """Summary entries of one exponent: ``key`` and ``key_err`` only when validated (None
    otherwise), the estimate as ``key_estimate`` either way, its window, verdict, the laws
    within its 2 sigma interval and the harness's bias and coverage per law."""
    ok = v.decided and est.value is not None
    return {key: est.value if ok else None, f"{key}_err": est.error if ok else None,
            f"{key}_estimate": est.value, f"{key}_estimate_err": est.error,
            f"{key}_interval_2sigma": [est.lo2, est.hi2] if est.value is not None else None,
            f"{key}_window": list(est.window), f"{key}_n_points": est.n_points,
            f"{key}_verdict": v.text(),
            f"{key}_within_2sigma_of": [name for name, a in laws.items() if est.covers(a)]
            if ok else None,
            f"{key}_validation": _laws(v)}


def flat(v: Verdict) -> dict[str, Any]:
    """A verdict as table columns: the verdict, and per law its bias and coverage."""
    out: dict[str, Any] = {"verdict": v.text()}
    for name, d in v.laws.items():
        out[f"bias_{name}"] = d["bias"]
        out[f"coverage_{name}"] = d["coverage"]
    return out


__all__ = ["ALPHA_LAWS", "AT_GRID_EDGE", "BIAS_MAX", "COVERAGE_MIN", "Estimate", "TRIALS",
           "Verdict", "WINDOW_FRACTION", "alpha_laws", "check_alpha", "check_haff", "check_power",
           "describe", "estimate_alpha", "estimate_alpha_batch", "estimate_haff",
           "estimate_haff_batch", "estimate_power", "estimate_power_batch",
           "fit_mu_I_profile", "flat", "local_alpha", "local_haff", "local_power",
           "log_slope", "validate", "windows"]
