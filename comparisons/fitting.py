"""Weighted nonlinear least squares with bounded parameters, standard errors from the
covariance, information criteria, and a stored report for every fit.

``fit`` uses ``scipy.optimize.least_squares`` (trust-region reflective, bounds) on the
residuals ``(y - model(x, *p)) / yerr``. The covariance is ``(J^T J)^-1``, scaled by the
reduced chi-square when the errors are only relative (``absolute_sigma=False``), or by
``max(1, chi2_red)`` with ``absolute_sigma="conservative"``: the given errors are trusted unless
the scatter shows they are too small (with few points, always scaling would make the errors
themselves noisy and under-cover: 3 degrees of freedom give ~86 % at 2 sigma). A fit that
does not converge, has fewer points than parameters or a singular covariance raises
:class:`FitError` instead of returning NaN.

>>> import numpy as np
>>> x = np.linspace(0, 1, 20); y = 2.0 + 3.0 * x
>>> r = fit(lambda x, a, b: a + b * x, x, y, np.full(20, 0.1), p0=[1, 1], names=["a", "b"])
>>> round(r.params["a"], 6), round(r.params["b"], 6)
(2.0, 3.0)
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy.optimize import least_squares


class FitError(RuntimeError):
    """A fit that cannot be trusted (no convergence, singular covariance, too few points)."""


@dataclass
class FitResult:
    model: str
    params: dict[str, float]
    errors: dict[str, float]
    n_points: int
    chi2: float
    chi2_red: float
    aic: float
    bic: float
    covariance: np.ndarray
    report: dict[str, Any] = field(default_factory=dict)
    #: ``name -> (low, high)``: profile-likelihood intervals at ``report["interval_sigma"]``
    #: (2: 95.45 %) for the parameters where the linearised ``value +- 2 error`` under-covers
    #: (:func:`profile_interval`); the others have none
    intervals: dict[str, tuple[float, float]] = field(default_factory=dict)

    def interval(self, name: str, nsigma: float = 2.0) -> tuple[float, float]:
        """The profile interval of ``name`` where there is one (at its own level), else the
        linearised ``value -+ nsigma * error``."""
        if name in self.intervals:
            return self.intervals[name]
        v, e = self.params[name], self.errors[name]
        return v - nsigma * e, v + nsigma * e

    def row(self) -> dict[str, Any]:
        """A flat table row: value and standard error of each parameter, fit statistics."""
        out: dict[str, Any] = {"model": self.model, "n_points": self.n_points,
                               "chi2_red": self.chi2_red, "aic": self.aic, "bic": self.bic}
        for k, v in self.params.items():
            out[k] = v
            out[f"{k}_err"] = self.errors[k]
            if k in self.intervals:
                out[f"{k}_lo"], out[f"{k}_hi"] = self.intervals[k]
        return out


def fit(model: Callable, x, y, yerr, p0: Sequence[float], names: Sequence[str],
        bounds: tuple[Sequence[float], Sequence[float]] | None = None,
        absolute_sigma: bool | str = True, label: str | None = None,
        max_nfev: int = 20000, ycov: np.ndarray | None = None) -> FitResult:
    """Fit ``model(x, *p)`` to ``y +- yerr``; see the module docstring.

    ``ycov``: the full covariance of ``y`` (generalised least squares; its diagonal replaces
    ``yerr**2``): the residuals are whitened by its Cholesky factor, the chi-square is
    ``r^T C^-1 r`` and the AIC/BIC carry ``ln det C - sum ln yerr^2`` (the Gaussian
    likelihood's normalisation against the diagonal errors), so that a fit whose errors were
    widened by a correlated term is compared fairly with one on ``yerr`` alone.

    >>> x = np.arange(4.0); c = np.diag([0.01] * 4) + 0.03  # a common error of 0.17
    >>> r = fit(lambda x, a: a + 0 * x, x, np.full(4, 1.0), np.full(4, 0.1), p0=[0.0],
    ...         names=["a"], ycov=c)
    >>> round(r.params["a"], 6), round(r.errors["a"], 4)   # sqrt(0.01/4 + 0.03)
    (1.0, 0.1803)
    """
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    yerr = np.asarray(yerr, dtype=float)
    ok = np.isfinite(y) & np.isfinite(yerr) & (yerr > 0)
    if x.ndim == 1:
        ok &= np.isfinite(x)
        x = x[ok]
    else:
        x = x[:, ok]
    y, yerr = y[ok], yerr[ok]
    whiten = None
    logdet = 0.0
    if ycov is not None:
        c = np.asarray(ycov, dtype=float)[np.ix_(ok, ok)]
        try:
            chol = np.linalg.cholesky(c)
        except np.linalg.LinAlgError as exc:
            raise FitError(f"{label or 'fit'}: the covariance of y is not positive "
                           "definite") from exc
        yerr = np.sqrt(np.diag(c))
        logdet = 2 * float(np.sum(np.log(np.diag(chol)))) - float(np.sum(np.log(yerr**2)))

        def whiten(r):
            return np.linalg.solve(chol, r)
    k = len(p0)
    if len(y) <= k:
        raise FitError(f"{label or 'fit'}: {len(y)} usable points for {k} parameters")
    lo, hi = bounds if bounds is not None else ([-np.inf] * k, [np.inf] * k)

    def residuals(p):
        if whiten is not None:
            return whiten(y - model(x, *p))
        return (y - model(x, *p)) / yerr

    sol = least_squares(residuals, np.asarray(p0, dtype=float), bounds=(lo, hi),
                        method="trf", x_scale="jac", max_nfev=max_nfev)
    if not sol.success:
        raise FitError(f"{label or 'fit'}: did not converge ({sol.message})")
    chi2 = float(np.sum(sol.fun**2))
    dof = len(y) - k
    jac = sol.jac
    try:
        cov = np.linalg.inv(jac.T @ jac)
    except np.linalg.LinAlgError as exc:
        raise FitError(f"{label or 'fit'}: singular covariance") from exc
    if absolute_sigma == "conservative":
        cov = cov * max(1.0, chi2 / dof)
    elif not absolute_sigma:
        cov = cov * chi2 / dof
    with np.errstate(invalid="ignore"):  # a negative variance is caught just below
        err = np.sqrt(np.diag(cov))
    if not np.all(np.isfinite(err)):
        raise FitError(f"{label or 'fit'}: undefined standard errors")
    n = len(y)
    # Gaussian likelihood with the given errors: -2 ln L = chi2 + const
    aic = chi2 + logdet + 2 * k
    bic = chi2 + logdet + k * math.log(n)
    at_bound = [nm for nm, v, a, b in zip(names, sol.x, lo, hi, strict=True)
                if np.isclose(v, a) or np.isclose(v, b)]
    report = {"message": sol.message, "nfev": int(sol.nfev), "cost": float(sol.cost),
              "residuals": [float(v) for v in sol.fun],  # (y - model) / yerr per point
              "at_bound": at_bound, "p0": list(map(float, p0)), "absolute_sigma":
              absolute_sigma}
    if ycov is not None:
        report["residuals_whitened"] = True
        report["logdet_over_diagonal"] = logdet
    return FitResult(label or getattr(model, "__name__", "model"),
                     dict(zip(names, map(float, sol.x), strict=True)),
                     dict(zip(names, map(float, err), strict=True)), n, chi2, chi2 / dof,
                     aic, bic, cov, report)


def fit_best(model: Callable, x, y, yerr, starts: Sequence[Sequence[float]],
             names: Sequence[str], label: str = "fit", **kwargs: Any) -> FitResult:
    """:func:`fit` from several starting points; the lowest chi-square wins. Raises
    :class:`FitError` naming why every start failed."""
    best, reasons = None, []
    for p0 in starts:
        try:
            r = fit(model, x, y, yerr, p0=p0, names=names, label=label, **kwargs)
        except FitError as exc:
            reasons.append(str(exc).split(": ", 1)[-1])
            continue
        if best is None or r.chi2 < best.chi2:
            best = r
    if best is None:
        raise FitError(f"{label}: no start converged ({'; '.join(sorted(set(reasons)))})")
    return best


def propagate(func: Callable[..., float], result: FitResult, names: Sequence[str],
              rel_step: float = 1e-6) -> float:
    """First-order standard error of ``func(*[result.params[n] for n in names])`` from the
    fit's covariance (central differences; ``names`` must be fitted parameters in the order
    of the covariance's rows, i.e. of the fit's ``names``).

    >>> r = FitResult("m", {"a": 1.0, "b": 2.0}, {"a": 0.1, "b": 0.2}, 5, 0, 0, 0, 0,
    ...               np.diag([0.01, 0.04]))
    >>> round(propagate(lambda a, b: a + b, r, ["a", "b"]), 9)   # sqrt(0.01 + 0.04)
    0.223606798
    """
    order = list(result.params)
    idx = [order.index(n) for n in names]
    x = np.array([result.params[n] for n in names], dtype=float)
    grad = np.zeros(len(x))
    for i in range(len(x)):
        h = rel_step * max(abs(x[i]), 1e-12)
        up, dn = x.copy(), x.copy()
        up[i] += h
        dn[i] -= h
        grad[i] = (func(*up) - func(*dn)) / (2 * h)
    cov = np.asarray(result.covariance)[np.ix_(idx, idx)]
    return float(np.sqrt(max(grad @ cov @ grad, 0.0)))


#: see :func:`profile_interval`: a rise of ``sqrt(delta chi2)`` beyond this many times the
#: target is taken for a step (bisected), not followed by regula falsi
CLIFF = 10.0


def profile_interval(model: Callable, x, y, yerr, result: FitResult, name: str,
                     bounds: tuple[Sequence[float], Sequence[float]] | None = None,
                     nsigma: float = 2.0, scale_chi2: bool = False, max_evals: int = 10,
                     tol: float = 0.02, max_nfev: int = 2000) -> tuple[float, float]:
    """Profile-likelihood interval of the fitted parameter ``name`` of ``result`` (a
    :func:`fit` of ``model`` to ``y +- yerr``): the values where the chi-square minimised over
    the other parameters exceeds its minimum by ``nsigma^2`` (by ``nsigma^2 chi2_red`` with
    ``scale_chi2``, for errors known only up to a factor). Unlike ``value +- nsigma error`` it
    follows a skewed, curved likelihood; an end that reaches a bound before the rise is the
    bound. Each end is found by a safeguarded secant on ``sqrt(delta chi2)``, which is linear
    in the parameter for a linear model (so a linear model's profile interval is its
    linearised one), from the linearised end: typically 3-5 refits of the other parameters.
    Each refit starts the others where the linearised likelihood puts them, or at the
    nearest point's optimum where that is better (e.g. where the linear shift leaves the
    model's domain); a bracket whose outer point rises above ``CLIFF * nsigma`` (a domain's
    edge or another step, where regula falsi would creep) is bisected. ``max_nfev`` limits
    each refit (one that stops there overstates the rise, a narrower interval).

    >>> xs = np.linspace(0, 1, 20); r = fit(lambda x, a, b: a + b * x, xs, 2 + 3 * xs,
    ...                                     np.full(20, 0.1), p0=[1, 1], names=["a", "b"])
    >>> lo, hi = profile_interval(lambda x, a, b: a + b * x, xs, 2 + 3 * xs, np.full(20, 0.1),
    ...                           r, "b")
    >>> round((hi - lo) / (4 * r.errors["b"]), 3)
    1.0
    """
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    yerr = np.asarray(yerr, dtype=float)
    names = [k for k in result.params][:len(result.covariance)]
    i = names.index(name)
    p_hat = np.array([result.params[k] for k in names], dtype=float)
    k = len(p_hat)
    lo_b, hi_b = (np.asarray(b, dtype=float) for b in bounds) if bounds is not None else \
        (np.full(k, -np.inf), np.full(k, np.inf))
    free = [j for j in range(k) if j != i]
    target = nsigma * np.sqrt(result.chi2_red if scale_chi2 else 1.0)
    cov = np.asarray(result.covariance, dtype=float)
    shift = cov[:, i] / cov[i, i]   # d(others)/d(this) along the linearised profile

    def rise(value: float, start: np.ndarray, fallback: np.ndarray | None = None
             ) -> tuple[float, np.ndarray]:
        p = p_hat.copy()
        p[i] = value

        def resid(q):
            p[free] = q
            return (y - model(x, *p)) / yerr

        q0 = np.clip(start[free], lo_b[free], hi_b[free])
        if fallback is not None:   # the linearised start, unless the plain one is better
            q1 = np.clip(fallback[free], lo_b[free], hi_b[free])
            if np.sum(resid(q1)**2) < np.sum(resid(q0)**2):
                q0 = q1
        sol = least_squares(resid, q0, bounds=(lo_b[free], hi_b[free]), method="trf",
                            x_scale="jac", max_nfev=max_nfev)
        full = p.copy()
        full[free] = sol.x
        return float(np.sqrt(max(2.0 * sol.cost - result.chi2, 0.0))), full

    ends = []
    for side in (-1.0, 1.0):
        edge = lo_b[i] if side < 0 else hi_b[i]
        pts = [(p_hat[i], 0.0, p_hat)]   # (value, sqrt(delta chi2), parameters there)
        value = p_hat[i] + side * target * result.errors[name]
        end = edge
        for _ in range(max_evals):
            value = float(np.clip(value, min(edge, p_hat[i]), max(edge, p_hat[i])))
            near = min(pts, key=lambda q: abs(q[0] - value))
            # start the others where the linearised likelihood puts them for this value
            z, p_at = rise(value, near[2] + shift * (value - near[0]), near[2])
            pts.append((value, z, p_at))
            if abs(z - target) < tol:
                end = value
                break
            if z < target and value == edge:
                end = edge
                break
            below = max((q for q in pts if q[1] < target), key=lambda q: side * q[0])
            above = [q for q in pts if q[1] >= target]
            if above:   # bracketed: regula falsi between the innermost point above and below
                a = min(above, key=lambda q: side * q[0])
                value = below[0] + (target - below[1]) * (a[0] - below[0]) / (a[1] - below[1]) \
                    if a[1] < CLIFF * target else 0.5 * (below[0] + a[0])
            else:       # secant from the centre (or the last two points) outwards
                b2 = sorted(pts, key=lambda q: side * q[0])[-2]
                slope = (below[1] - b2[1]) / (below[0] - b2[0]) if below[0] != b2[0] else 0.0
                step = (target - below[1]) / slope if slope > 0 else \
                    side * target * result.errors[name]
                value = below[0] + np.clip(step, -4 * abs(below[0] - p_hat[i]) - 1e-300,
                                           4 * abs(below[0] - p_hat[i]) + 1e-300) \
                    if abs(below[0] - p_hat[i]) > 0 else below[0] + step
            end = value
        ends.append(float(end))
    return ends[0], ends[1]
