"""The tests behind the claims' verdicts (:mod:`comparisons.claims`): a chi-square of a set
of residuals with their covariance, its degrees of freedom and p-value, failing at
:data:`P_FAIL`.

* :func:`predictions_chi2`: held-out predictions (:class:`~comparisons.predict_eval.
  Prediction`) against the DEM, with the joint covariance of the GSH values: every point of
  every run predicted from one material shares its coefficients, so ``C = diag(DEM err^2) +
  D D^T`` with ``D`` the deviations each prediction keeps (``gsh_dev``: per coefficient, or
  per Monte-Carlo sample, the same draws for every run). Degrees of freedom: the points
  (nothing was fitted to them).
* :func:`law_chi2`: a law fitted on the fitted runs against held-out points, ``C =
  diag(DEM err^2) + J Cov J^T`` (``J`` the law's derivatives by its fitted parameters).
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

HOLDS, FAILS, UNDECIDED, TOO_LITTLE = "holds", "fails", "undecided", "too little data"
#: a test fails at p below this: 0.0027, the two-sided tail of a normal beyond 3 sigma (a
#: single z fails at |z| > 3, a chi-square at the same tail probability)
P_FAIL = 0.0027
#: an AIC difference beyond this is decisive (Burnham & Anderson: essentially no support for
#: the worse law); below it the two laws tie
AIC_DECISIVE = 10.0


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
    point (the note says so)."""
    ok = [p for p in preds if p.status == PREDICTED]
    if not ok:
        return None
    labels = sorted({k for p in ok for k in (p.gsh_dev or {})})
    rows, var, dev, independent = [], [], [], 0
    for p in ok:
        r = np.asarray(p.dem - p.gsh, dtype=float)
        v = np.asarray(p.dem_err, dtype=float) ** 2
        d = np.zeros((len(r), len(labels)))
        if p.gsh_dev is not None:
            for j, k in enumerate(labels):
                if k in p.gsh_dev:
                    d[:, j] = p.gsh_dev[k]
        else:
            v = v + np.asarray(p.gsh_err, dtype=float) ** 2
            independent += 1
        rows.append(r)
        var.append(v)
        dev.append(d)
    note = f"the GSH errors of {independent} prediction(s) taken as independent" \
        if independent else ""
    d = np.vstack(dev)
    return _quadratic(np.concatenate(rows), np.diag(np.concatenate(var)) + d @ d.T, note)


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
    r = np.asarray(y, dtype=float) - np.asarray(func(x, *p), dtype=float)
    return _quadratic(r, np.diag(np.asarray(ye, dtype=float) ** 2) + jac @ np.asarray(
        fitres.covariance) @ jac.T)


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


__all__ = ["AIC_DECISIVE", "FAILS", "HOLDS", "P_FAIL", "TOO_LITTLE", "UNDECIDED", "Chi2",
           "aic_prefers", "claim", "constancy_chi2", "law_chi2", "pm", "predictions_chi2",
           "z_chi2"]
