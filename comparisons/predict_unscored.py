"""DEM values without an error: compared with GSH, without a z.

A held-out run's tables may give a quantity without its standard error (NaN, or 0 or less
where the block average could not make one: too short a window, a column left empty). A z
divides by that error, so it would be infinite or meaningless; such a quantity is instead
**compared without a z**: status :data:`NO_DEM_ERROR`, the GSH value with its predictive
error beside the DEM value, ``z`` (``z_rms``, ``z_max``) empty, and the reason saying which
error is missing. Whether the material determines it is judged as for any quantity (with the
DEM error missing only the relative criterion of :func:`comparisons.predict_eval._moves`
counts), so a quantity the material does not determine stays *not predicted*. The verdicts
(:mod:`comparisons.claims`) count only predicted rows' z: a row without a DEM error is listed
there among the rows not predicted, with this reason, and a held-out run lacking the error of
``P``, ``sigma_s`` or ``mu`` is left out of the eq.-27 and mu(I) comparisons
(:func:`scored_rows`), which weigh by it.
"""

from __future__ import annotations

from dataclasses import fields, replace
from typing import Any

import numpy as np
import pandas as pd

from .predict_eval import LAST_POINT, PREDICTED, Observed, Prediction

NO_DEM_ERROR = "no DEM error"
#: the results columns whose errors the held-out verdicts weigh by (comparisons.claims)
VERDICT_ERRORS = ("P", "sigma_s", "mu")


def missing(err: np.ndarray | None) -> np.ndarray:
    """Where an error is missing: not finite, or not above 0.

    >>> missing(np.array([0.1, 0.0, np.nan, -1.0, np.inf])).tolist()
    [False, True, True, True, True]
    """
    e = np.atleast_1d(np.asarray(err, dtype=float))
    with np.errstate(invalid="ignore"):
        return ~(np.isfinite(e) & (e > 0))


def cleaned(o: Observed) -> Observed:
    """``o`` with its missing errors as NaN (a 0 would make every variant 'move' it)."""
    bad = missing(o.dem_err)
    if not bad.any():
        return o
    return replace(o, dem_err=np.where(bad, np.nan, np.asarray(o.dem_err, dtype=float)))


class Unscored(Prediction):
    """A prediction compared without a z (module docstring): its row has the GSH and DEM
    values (a series: the last point) and leaves ``z`` empty."""

    def row(self) -> dict[str, Any]:
        out = super().row()
        i = -1 if self.is_series else 0
        out.update(gsh=float(self.gsh[i]), gsh_err=float(self.gsh_err[i]),
                   dem=float(self.dem[i]), dem_err=float(self.dem_err[i]))
        if self.is_series:
            out.update(x=float(self.x[i]), values_at=LAST_POINT)
        return out


def unscored(p: Prediction) -> Prediction:
    """``p`` as :class:`Unscored` when it is predicted and its DEM error is missing at some
    point; else ``p``."""
    if p.status != PREDICTED or p.dem_err is None:
        return p
    bad = missing(p.dem_err)
    if not bad.any():
        return p
    where = (f" at {int(bad.sum())} of {bad.size} points" if p.is_series else "")
    reason = (f"no DEM error: the DEM gives no standard error for {p.quantity}{where} "
              "(missing, zero or not finite), so GSH and DEM are compared without a z; not "
              "counted in the verdicts")
    values = {f.name: getattr(p, f.name) for f in fields(p)}
    values.update(status=NO_DEM_ERROR, reason=reason, info=dict(p.info))
    return Unscored(**values)


def scored_rows(results: pd.DataFrame | None) -> pd.DataFrame | None:
    """The rows of a results table with an error for every column of
    :data:`VERDICT_ERRORS` (those the held-out verdicts weigh by).

    >>> t = pd.DataFrame({"run_id": ["a", "b"], "P_err": [1.0, 0.0], "sigma_s_err": 1.0,
    ...                   "mu_err": 0.1})
    >>> scored_rows(t)["run_id"].tolist()
    ['a']
    """
    if results is None:
        return None
    ok = np.ones(len(results), dtype=bool)
    for col in VERDICT_ERRORS:
        if f"{col}_err" in results:
            ok &= ~missing(results[f"{col}_err"].to_numpy(float))
    return results[ok]


__all__ = ["NO_DEM_ERROR", "Unscored", "cleaned", "missing", "scored_rows", "unscored"]
