"""Evaluate a GSH prediction with its predictive error and its sensitivity to what the
material does not determine.

A *model* is a function ``model(material) -> {quantity: array}`` (a run's protocol
integrated or evaluated by ``gsh_model``). :func:`evaluate` calls it

* once on the full material of :class:`~comparisons.fitted_material.FittedMaterial`
  (fitted values, placeholders for the rest): the GSH value;
* once per undetermined coefficient and alternative (x0.5, x2;
  :meth:`~comparisons.fitted_material.FittedMaterial.variants`): a quantity that moves by
  more than :data:`SENSITIVITY` of the DEM error at any point is **not predicted**, and the
  row names the coefficient(s) and the run that would determine them;
* twice per determined coefficient, moved by -+ one standard error: the predictive error,
  ``sigma_GSH = sqrt(sum_k ((g(c_k + e_k) - g(c_k - e_k)) / 2)^2)`` (linearised, the
  coefficients' errors taken as independent, as the identifiability table gives them).

Then ``z = (DEM - GSH) / hypot(DEM error, sigma_GSH)`` per point. For a time series the
prediction error is common to all points (one material), so the per-point ``z`` are
correlated; the row gives their rms and largest ``|z|`` as a measure, not a chi-square test.

>>> import numpy as np
>>> from comparisons.fitted_material import FittedMaterial
>>> fm = FittedMaterial.from_values({"eta1": 0.3, "R_T": 5.0}, {"eta1": 0.03, "R_T": 0.5},
...                                 rho_p=2500.0, rho_ref=1500.0)
>>> obs = [Observed("c", "", "", np.array([0.02]), np.array([0.001]))]
>>> p = evaluate(fm, [1500.0], lambda m: {"c": np.array([m.eta1 / m.R_T / 3])}, obs)[0]
>>> p.status, round(float(p.gsh[0]), 6), round(float(p.gsh_err[0]), 6)  # hypot(0.002, 0.00201)
('predicted', 0.02, 0.002843)
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .fitted_material import FittedMaterial

#: an undetermined coefficient matters for a quantity when halving or doubling it moves the
#: prediction by more than this fraction of the DEM error at some point
SENSITIVITY = 0.1
#: ... or when it moves the prediction by more than this fraction of the relative change of
#: the coefficient (``|d ln q| > ELASTICITY |d ln c|``): a placeholder that sits where the
#: quantity is small (e.g. ``lam`` far above any fitted value, making ``mu_s`` ~ 1e-4) still
#: controls it, however little it moves in absolute terms
ELASTICITY = 0.05
PREDICTED, NOT_PREDICTED = "predicted", "not predicted"

Model = Callable[[Any], dict[str, np.ndarray]]


class PredictionError(RuntimeError):
    """The model could not be evaluated (an integration that did not finish, a density
    outside the window)."""


#: what a failed evaluation may raise (gsh_model's DomainError and MaterialError are
#: ValueErrors)
FAILURES = (ValueError, ArithmeticError, RuntimeError)


@dataclass
class Observed:
    """A DEM quantity of one run: values and standard errors (SI; ``units`` and
    ``convention`` say which), with the abscissa of a series (``x``, ``x_name``)."""

    quantity: str
    units: str
    convention: str
    dem: np.ndarray
    dem_err: np.ndarray
    x: np.ndarray | None = None
    x_name: str = ""


@dataclass
class Prediction:
    """One quantity of one run: GSH value and error, DEM value and error, z; or ``status``
    not predicted with the ``reason``."""

    run_id: str
    protocol: str
    quantity: str
    units: str
    convention: str
    status: str
    reason: str = ""
    gsh: np.ndarray | None = None
    gsh_err: np.ndarray | None = None
    dem: np.ndarray | None = None
    dem_err: np.ndarray | None = None
    x: np.ndarray | None = None
    x_name: str = ""
    info: dict[str, Any] = field(default_factory=dict)

    @property
    def z(self) -> np.ndarray | None:
        if self.status != PREDICTED:
            return None
        return (self.dem - self.gsh) / np.hypot(self.dem_err, self.gsh_err)

    @property
    def is_series(self) -> bool:
        return self.x is not None

    def row(self) -> dict[str, Any]:
        """A flat table row (a series: its first and last GSH/DEM values, rms and max |z|)."""
        out: dict[str, Any] = {"run_id": self.run_id, "protocol": self.protocol,
                               "quantity": self.quantity, "units": self.units,
                               "convention": self.convention, "status": self.status,
                               "reason": self.reason, **self.info}
        z = self.z
        if self.is_series:
            out.update(n_points=len(self.x), x=self.x_name)
            if z is not None:
                out.update(gsh=float(self.gsh[-1]), gsh_err=float(self.gsh_err[-1]),
                           dem=float(self.dem[-1]), dem_err=float(self.dem_err[-1]),
                           z=float(z[-1]), z_rms=float(np.sqrt(np.mean(z**2))),
                           z_max=float(np.max(np.abs(z))))
        elif z is not None:
            out.update(gsh=float(self.gsh[0]), gsh_err=float(self.gsh_err[0]),
                       dem=float(self.dem[0]), dem_err=float(self.dem_err[0]), z=float(z[0]))
        elif self.dem is not None:
            out.update(dem=float(self.dem[0]), dem_err=float(self.dem_err[0]))
        return out


def _safe(model: Model, material_factory: Callable[[], Any]) -> dict[str, np.ndarray] | str:
    try:
        out = model(material_factory())
    except FAILURES as exc:
        return f"{type(exc).__name__}: {exc}"
    return {k: np.atleast_1d(np.asarray(v, dtype=float)) for k, v in out.items()}


def _moves(alt: np.ndarray, base: np.ndarray, dem_err: np.ndarray, step: float) -> bool:
    """Whether a variant moved the prediction: by more than :data:`SENSITIVITY` of the DEM
    error, or (relatively) by more than :data:`ELASTICITY` of the coefficient's log-change
    ``step``.

    >>> b = np.array([5e-5]); e = np.array([0.004])
    >>> _moves(2 * b, b, e, np.log(2)), _moves(b * (1 + 1e-4), b, e, np.log(2))
    (True, False)
    """
    absolute = np.abs(alt - base) > SENSITIVITY * dem_err
    with np.errstate(divide="ignore", invalid="ignore"):
        relative = np.abs(np.log(np.abs(alt) / np.abs(base))) > ELASTICITY * step
    relative = relative & np.isfinite(np.log(np.abs(base)))
    return bool(np.any(absolute | relative))


def evaluate(fm: FittedMaterial, rhos: list[float], model: Model, observed: list[Observed],
             run_id: str = "", protocol: str = "") -> list[Prediction]:
    """Every quantity of ``observed`` predicted by ``model`` (module docstring); ``rhos``: the
    densities (kg/m^3) the model visits, which the placeholder window must hold."""
    def pred(o: Observed, status: str, reason: str = "", **kw) -> Prediction:
        return Prediction(run_id, protocol, o.quantity, o.units, o.convention, status,
                          reason, dem=o.dem, dem_err=o.dem_err, x=o.x, x_name=o.x_name, **kw)

    base = _safe(model, lambda: fm.material(rhos))
    if isinstance(base, str):
        return [pred(o, NOT_PREDICTED, f"the model cannot be evaluated with the fitted "
                     f"material ({base})") for o in observed]
    sensitive: dict[str, list[str]] = {o.quantity: [] for o in observed}
    for name, scale in fm.variants():
        alt = _safe(model, lambda scale=scale: fm.material(rhos, scale))
        step = abs(np.log(max(scale.values())) if scale else 0.0) or np.log(2.0)
        for o in observed:
            moved = isinstance(alt, str) or _moves(alt[o.quantity], base[o.quantity],
                                                   o.dem_err, step)
            if moved and name not in sensitive[o.quantity]:
                sensitive[o.quantity].append(name)
    var = {o.quantity: np.zeros_like(base[o.quantity]) for o in observed}
    for name in fm.determined:
        up = _safe(model, lambda name=name: fm.shifted(name, +1.0).material(rhos))
        dn = _safe(model, lambda name=name: fm.shifted(name, -1.0).material(rhos))
        for o in observed:
            q = o.quantity
            if isinstance(up, str) and isinstance(dn, str):
                var[q] = var[q] + np.inf
                continue
            if isinstance(up, str) or isinstance(dn, str):  # one-sided
                other = dn if isinstance(up, str) else up
                var[q] = var[q] + (other[q] - base[q]) ** 2
            else:
                var[q] = var[q] + ((up[q] - dn[q]) / 2.0) ** 2
    out = []
    for o in observed:
        names = sensitive[o.quantity]
        if names:
            needs = "; ".join(f"{n}: {fm.need(n)}" for n in names)
            out.append(pred(o, NOT_PREDICTED, "depends on what the material does not "
                            f"determine ({', '.join(names)}); needs {needs}"))
        elif not np.all(np.isfinite(var[o.quantity])):
            out.append(pred(o, NOT_PREDICTED, "the model cannot be evaluated one standard "
                            "error away from the fitted coefficients (no predictive error)"))
        else:
            out.append(pred(o, PREDICTED, gsh=base[o.quantity],
                            gsh_err=np.sqrt(var[o.quantity])))
    return out


__all__ = ["FAILURES", "NOT_PREDICTED", "PREDICTED", "SENSITIVITY", "Observed", "Prediction",
           "PredictionError", "evaluate"]
