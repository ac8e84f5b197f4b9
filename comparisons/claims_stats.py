"""The tests behind the claims' verdicts (:mod:`comparisons.claims`): a chi-square of a set
of residuals with their covariance, its degrees of freedom and p-value, failing at
:data:`P_FAIL`.

* :func:`predictions_chi2`: held-out predictions (:class:`~comparisons.predict_eval.
  Prediction`) against the DEM, with the joint covariance of the GSH values: every point of
  every run predicted from one material shares its coefficients, so ``C = diag(DEM err^2) +
  D D^T`` with ``D`` the deviations each prediction keeps (``gsh_dev``: per coefficient, or
  per Monte-Carlo sample, the same draws for every run). A series whose DEM values share one
  normalisation (``T_k(t) / T_k(steady)``: the steady ``T_k``'s error is in every point) says
  so by ``info[COMMON_REL_ERR]``, the relative error of that normalisation (included in its
  ``dem_err``): that part of the error is one fully correlated column, ``c * gsh`` (the
  values under test, not the DEM's, which would bias the test low where the DEM lies low),
  and only the rest, ``dem_err^2 - (c dem)^2``, is independent per point. Degrees of
  freedom: the points (nothing was fitted to them).
* :func:`law_chi2`: a law fitted on the fitted runs against held-out points, ``C =
  diag(DEM err^2) + J Cov J^T`` (``J`` the law's derivatives by its fitted parameters);
  :func:`laws_chi2` the same for several laws at once, with the full covariance of the DEM
  values (P and sigma_s of one run are correlated) and of the laws' parameters (their
  cross-covariance from correlated fitted runs: :func:`fit_cross_covariance`).
* :func:`constancy_chi2`: whether values with errors are one value (weighted mean; ``n - 1``
  degrees of freedom); :func:`z_chi2`: independent z-scores against 0 (``n``).

>>> c = z_chi2([1.0, -2.0, 2.0])
>>> c.dof, round(c.chi2, 3), c.fails, c.text()
(3, 9.0, False, 'chi2/dof = 9/3 (p = 0.029)')
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.stats import chi2 as chi2_dist

from .predict_eval import PREDICTED, Prediction
from .thresholds import P_FAIL  # re-exported (__all__ below): the claims read it here

HOLDS, FAILS, UNDECIDED, TOO_LITTLE = "holds", "fails", "undecided", "too little data"
#: an AIC difference beyond this is decisive (Burnham & Anderson: essentially no support for
#: the worse law); below it the two laws tie
AIC_DECISIVE = 10.0
#: the key of ``Prediction.info`` that gives the relative error common to every DEM point of
#: a series (its normalisation; module docstring)
COMMON_REL_ERR = "common_rel_err"


def aic_prefers(aic_model: float, aic_peer: float) -> str:
    """``"model"``, ``"peer"`` or ``"tie"`` by :data:`AIC_DECISIVE`.

    >>> aic_prefers(47.6, 15.8), aic_prefers(4.5, 127.7), aic_prefers(14.5, 15.3)
    ('peer', 'model', 'tie')
    """
    d = aic_model - aic_peer
    return "peer" if d > AIC_DECISIVE else ("model" if d < -AIC_DECISIVE else "tie")


def claim(name: str, status: str, verdict: str, missing: str = "") -> dict[str, str]:
    """One verdict (:mod:`comparisons.claims`)."""
    return {"claim": name, "status": status, "verdict": verdict, "missing": missing}


def pm(v: float | None, e: float | None, d: int = 3) -> str:
    """``v +- e`` (``-`` for no value)."""
    if v is None or not np.isfinite(v):
        return "-"
    return f"{v:.{d}g} +- {e:.2g}" if e is not None and np.isfinite(e) else f"{v:.{d}g}"


@dataclass
class Chi2:
    """A chi-square ``chi2`` with ``dof`` degrees of freedom; ``note`` qualifies it (e.g.
    errors taken as independent)."""

    chi2: float
    dof: int
    note: str = ""

    @property
    def p(self) -> float:
        """The upper tail probability."""
        return float(chi2_dist.sf(self.chi2, self.dof))

    @property
    def fails(self) -> bool:
        """``p < P_FAIL``."""
        return self.p < P_FAIL

    def text(self) -> str:
        """``chi2/dof = ... (p = ...)``."""
        note = f"; {self.note}" if self.note else ""
        p = f"p = {self.p:.2g}" if self.p > 0 else "p < 1e-300"
        return f"chi2/dof = {self.chi2:.3g}/{self.dof} ({p}{note})"


def _quadratic(r: np.ndarray, cov: np.ndarray, note: str = "") -> Chi2:
    """``r^T cov^-1 r`` with ``len(r)`` degrees of freedom; a singular ``cov`` (a point with
    no error at all) by its pseudo-inverse, with its rank as the degrees of freedom."""
    try:
        return Chi2(float(r @ np.linalg.solve(cov, r)), len(r), note)
    except np.linalg.LinAlgError:
        rank = int(np.linalg.matrix_rank(cov, hermitian=True))
        return Chi2(float(r @ np.linalg.pinv(cov, hermitian=True) @ r), rank,
                    "; ".join(x for x in (note, "singular covariance: pseudo-inverse") if x))


def predictions_chi2(preds: Sequence[Prediction]) -> Chi2 | None:
    """The chi-square of the predicted points of ``preds`` (module docstring); None when none
    is predicted. A prediction without deviations counts its ``gsh_err`` as independent per
    point (the note says so).

    Twenty points with one common normalisation error of 5 % (and 1.03 % each besides), all
    3 % high: one 0.6 sigma fluctuation of the normalisation, chi2 = 20 (3/1.03)^2 / (1 + 20
    (5/1.03)^2) = 0.359, not 20 (0.03/0.0525)^2 = 6.5 (each point off alone):

    >>> from comparisons.predict_eval import PREDICTED, Prediction
    >>> p = Prediction("c", "cessation", "T_k_ratio", "", "", PREDICTED, gsh=np.ones(20),
    ...                gsh_err=np.zeros(20), dem=np.full(20, 1.03),
    ...                dem_err=np.full(20, 1.03 * np.hypot(0.01, 0.05)), x=np.arange(20.0),
    ...                info={COMMON_REL_ERR: 0.05})
    >>> c = predictions_chi2([p]); round(c.chi2, 3), c.dof
    (0.359, 20)
    """
    ok = [p for p in preds if p.status == PREDICTED]
    if not ok:
        return None
    labels = sorted({k for p in ok for k in (p.gsh_dev or {})})
    common = [p for p in ok if (p.info or {}).get(COMMON_REL_ERR)]
    column = {id(p): len(labels) + j for j, p in enumerate(common)}
    rows, var, dev, independent = [], [], [], 0
    for p in ok:
        r = np.asarray(p.dem - p.gsh, dtype=float)
        v = np.asarray(p.dem_err, dtype=float) ** 2
        d = np.zeros((len(r), len(labels) + len(common)))
        if p.gsh_dev is not None:
            for j, k in enumerate(labels):
                if k in p.gsh_dev:
                    d[:, j] = p.gsh_dev[k]
        else:
            v = v + np.asarray(p.gsh_err, dtype=float) ** 2
            independent += 1
        if id(p) in column:  # the normalisation: one column, the rest independent per point
            c = float(p.info[COMMON_REL_ERR])
            v = np.maximum(v - (c * np.asarray(p.dem, dtype=float)) ** 2, 0.0)
            d[:, column[id(p)]] = c * np.asarray(p.gsh, dtype=float)
        rows.append(r)
        var.append(v)
        dev.append(d)
    notes = [f"the GSH errors of {independent} prediction(s) taken as independent"
             if independent else "",
             f"the normalisation error common to the points of {len(common)} series "
             f"({', '.join(f'{p.info[COMMON_REL_ERR]:.2g}' for p in common)} relative) as "
             "one correlated term" if common else ""]
    d = np.vstack(dev)
    return _quadratic(np.concatenate(rows), np.diag(np.concatenate(var)) + d @ d.T,
                      "; ".join(n for n in notes if n))


def _jacobian(fitres: Any, func: Callable, x: np.ndarray, rel_step: float = 1e-6
              ) -> tuple[np.ndarray, np.ndarray]:
    """The fitted parameters of ``fitres`` (in the order of its covariance) and the
    derivatives of ``func(x, *params)`` by them (central differences)."""
    names = list(fitres.params)[:len(fitres.covariance)]
    p = np.array([fitres.params[n] for n in names], dtype=float)
    x = np.asarray(x, dtype=float)
    jac = np.zeros((len(x), len(p)))
    for i in range(len(p)):
        h = rel_step * max(abs(p[i]), 1e-12)
        up, dn = p.copy(), p.copy()
        up[i] += h
        dn[i] -= h
        jac[:, i] = (np.asarray(func(x, *up)) - np.asarray(func(x, *dn))) / (2 * h)
    return p, jac


def law_chi2(fitres: Any, func: Callable, x: np.ndarray, y: np.ndarray, ye: np.ndarray,
             rel_step: float = 1e-6) -> Chi2:
    """The chi-square of ``y +- ye`` at ``x`` against ``func(x, *params)`` of the fit
    ``fitres`` (a :class:`~comparisons.fitting.FitResult`; its parameters in the order of its
    covariance) with the fit's covariance propagated (module docstring).

    >>> from comparisons.fitting import FitResult
    >>> r = FitResult("m", {"a": 1.0}, {"a": 0.1}, 5, 0, 0, 0, 0, np.diag([0.01]))
    >>> c = law_chi2(r, lambda x, a: a + 0 * x, np.zeros(2), np.array([1.1, 1.1]),
    ...              np.array([0.1, 0.1]))   # one common offset of 1 sigma: chi2 = 2/3
    >>> round(c.chi2, 6), c.dof
    (0.666667, 2)
    """
    return laws_chi2([(fitres, func, x)], y, np.diag(np.asarray(ye, dtype=float) ** 2),
                     rel_step=rel_step)


def laws_chi2(laws: Sequence[tuple[Any, Callable, np.ndarray]], y: np.ndarray,
              dem_cov: np.ndarray, param_cov: np.ndarray | None = None,
              rel_step: float = 1e-6) -> Chi2:
    """The chi-square of the stacked values ``y`` (covariance ``dem_cov``) against the laws
    ``(fitres, func, x)`` at their ``x`` in turn, ``C = dem_cov + J param_cov J^T`` (``J``
    block-diagonal); ``param_cov``: the joint covariance of all the laws' parameters
    (default: each fit's own, the fits independent).

    P and sigma_s of one run 3 sigma high together, their errors correlated by 0.9 (exact
    laws): chi2 = 9 * 2 / 1.9, not 18:

    >>> from comparisons.fitting import FitResult
    >>> r = FitResult("m", {"a": 1.0}, {"a": 0.0}, 5, 0, 0, 0, 0, np.zeros((1, 1)))
    >>> law = lambda x, a: a + 0 * x
    >>> c = laws_chi2([(r, law, [0.0]), (r, law, [0.0])], np.array([1.3, 1.3]),
    ...               np.array([[0.01, 0.009], [0.009, 0.01]]))
    >>> round(c.chi2, 4), c.dof
    (9.4737, 2)
    """
    r, jacs = [], []
    for fitres, func, x in laws:
        p, jac = _jacobian(fitres, func, x, rel_step)
        r.append(-np.asarray(func(np.asarray(x, dtype=float), *p), dtype=float))
        jacs.append(jac)
    res = np.asarray(y, dtype=float) + np.concatenate(r)
    jac = np.zeros((len(res), sum(j.shape[1] for j in jacs)))
    i = k = 0
    for j in jacs:
        jac[i:i + j.shape[0], k:k + j.shape[1]] = j
        i, k = i + j.shape[0], k + j.shape[1]
    if param_cov is None:
        param_cov = np.zeros((k, k))
        k = 0
        for fitres, _, _ in laws:
            n = len(fitres.covariance)
            param_cov[k:k + n, k:k + n] = np.asarray(fitres.covariance, dtype=float)
            k += n
    return _quadratic(res, np.asarray(dem_cov, dtype=float) + jac @ param_cov @ jac.T)


def fit_cross_covariance(fit_a: Any, func_a: Callable, err_a: np.ndarray, fit_b: Any,
                         func_b: Callable, err_b: np.ndarray, x: np.ndarray,
                         rho: np.ndarray) -> np.ndarray:
    """The covariance of the parameters of two weighted least-squares fits on the same
    points ``x`` (errors ``err_a``, ``err_b``) whose values are correlated by ``rho`` per
    point: ``A_a diag(rho err_a err_b) A_b^T`` with ``A = (J^T W J)^-1 J^T W`` (linearised at
    the fitted parameters), scaled as each fit scaled its covariance (the ratio of its
    covariance to ``(J^T W J)^-1``).

    Two fits of a constant to the same 4 points, correlated by 0.9: the two means' covariance
    is 0.9 times their variance:

    >>> from comparisons.fitting import FitResult
    >>> r = FitResult("m", {"a": 1.0}, {"a": 0.05}, 4, 0, 0, 0, 0, np.diag([0.0025]))
    >>> law = lambda x, a: a + 0 * x
    >>> e = np.full(4, 0.1)
    >>> round(float(fit_cross_covariance(r, law, e, r, law, e, np.zeros(4), 0.9)[0, 0]), 8)
    0.00225
    """
    def design(fitres, func, err):
        _, jac = _jacobian(fitres, func, x)
        w = np.asarray(err, dtype=float) ** -2
        inv = np.linalg.pinv(jac.T @ (w[:, None] * jac))
        cov = np.asarray(fitres.covariance, dtype=float)
        scale = float(np.mean(np.diag(cov) / np.diag(inv))) if np.all(np.diag(inv) > 0) \
            else 1.0
        return inv @ jac.T * w[None, :], scale

    a, sa = design(fit_a, func_a, err_a)
    b, sb = design(fit_b, func_b, err_b)
    cross = np.broadcast_to(np.asarray(rho, dtype=float), np.shape(x)) * np.asarray(
        err_a, dtype=float) * np.asarray(err_b, dtype=float)
    return np.sqrt(sa * sb) * (a * cross[None, :]) @ b.T


def constancy_chi2(values: Sequence[float], errors: Sequence[float]) -> tuple[Chi2, float,
                                                                              float]:
    """Whether ``values +- errors`` are one value: the chi-square about their weighted mean
    (``n - 1`` degrees of freedom), the mean and its error."""
    x, e = np.asarray(values, dtype=float), np.asarray(errors, dtype=float)
    w = 1.0 / e**2
    mean = float(np.sum(w * x) / np.sum(w))
    return Chi2(float(np.sum(w * (x - mean) ** 2)), len(x) - 1), mean, float(
        np.sqrt(1.0 / np.sum(w)))


def z_chi2(z: Sequence[float]) -> Chi2:
    """Independent z-scores against 0: ``sum z^2`` with ``n`` degrees of freedom."""
    z = np.asarray(z, dtype=float)
    return Chi2(float(np.sum(z**2)), len(z))


__all__ = ["AIC_DECISIVE", "COMMON_REL_ERR", "FAILS", "HOLDS", "P_FAIL", "TOO_LITTLE",
           "UNDECIDED", "Chi2", "aic_prefers", "claim", "constancy_chi2", "fit_cross_covariance",
           "law_chi2", "laws_chi2", "pm", "predictions_chi2", "z_chi2"]
