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
* for the predictive error, the *primary* quantities the material is made of -- each fit's
  own results (a transient's ``B``, ``Delta_c``, ``lambda f`` jointly, by the 3b-6 fit's
  covariance; the tapping's ``phi_cp``, ``phi_lp``; a cessation's ``tau``; ``e_s``), from
  which the material fit derives ``B0``, ``Delta_c``, ``lam`` ... per draw
  (:mod:`comparisons.fitted_inputs`; moving the coefficients apart made the error of the
  steady ``P`` 24 % where ``B`` at that density is known to 3 %, the z rms of held-out runs
  0.01) -- either (``errors=LINEAR``) twice per primary, moved by -+ one standard error:
  ``sigma_GSH = sqrt(sum_k ((g(c_k + e_k) - g(c_k - e_k)) / 2)^2)`` (linearised); or
  (``errors=MONTE_CARLO``) once per sample of the primaries drawn from their normal errors
  (:data:`MC_SAMPLES` evaluated samples, a generator seeded with :data:`MC_SEED`; a draw
  that the fit or the Material's own checks refuse is rejected and replaced, one the model
  cannot evaluate counts as failed and is replaced too, both counted in the row):
  ``sigma_GSH`` is the samples' standard deviation. The linearised error understates the
  spread of a prediction that is not linear in the coefficients over their errors: where a
  fitted value lands near an extremum (``mu1`` of ``u_c / Delta_c`` near the convexity
  limit) the central differences nearly cancel (2-sigma coverage 85 % against 99 % for
  Monte Carlo, ``tests/test_predict_mc.py``).

Then ``z = (DEM - GSH) / hypot(DEM error, sigma_GSH)`` per point. For a time series the
prediction error is common to all points (one material), so the per-point ``z`` are
correlated; the row gives their rms and largest ``|z|`` as a measure, not a chi-square test.
Each prediction keeps the deviations its error is made of (``gsh_dev``: per primary, or
per Monte-Carlo sample, the same draws for every run), so that a chi-square over several
points and runs can use their joint covariance (:mod:`comparisons.claims_stats`), and says
which method gave its error (``error_method``).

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

from gsh_model.material import MaterialError

from .fitted_material import FittedMaterial

#: an undetermined coefficient matters for a quantity when halving or doubling it moves the
#: prediction by more than this fraction of the DEM error at some point
SENSITIVITY = 0.1
#: ... or when it moves the prediction by more than this fraction of the relative change of
#: the coefficient (``|d ln q| > ELASTICITY |d ln c|``): a placeholder that sits where the
#: quantity is small (e.g. ``lam`` far above any fitted value, making ``mu_s`` ~ 1e-4) still
#: controls it, however little it moves in absolute terms
ELASTICITY = 0.05
#: for the x0.01 / x100 variants (:data:`comparisons.fitted_material.WIDE_FACTORS`) the
#: absolute criterion is a move beyond the DEM error itself: they exist to find a term a
#: placeholder silenced (the relative criterion finds it), not the 0.1-sigma drift that any
#: coefficient moved a hundredfold may cause (R_T x0.01 moves mu_s at the gauge density by
#: 0.2 DEM errors through the T_g pressure, b(rho_ref) = eta1 / (R_T rho_ref))
WIDE_SENSITIVITY = 1.0
PREDICTED, NOT_PREDICTED = "predicted", "not predicted"
#: ``values_at`` of a series' row: its GSH/DEM values and z are those of its last point
LAST_POINT = "last point"
#: the two ways to a predictive error (module docstring)
LINEAR, MONTE_CARLO = "linearised", "monte carlo"
#: samples of the determined coefficients per Monte-Carlo error: the relative error of a
#: sample standard deviation is ``1/sqrt(2 (n - 1))``, 9 % at 64
MC_SAMPLES = 64
#: the seed of the Monte-Carlo generator; every evaluation draws the same samples (common
#: random numbers: the predictions of several runs share them, so their joint covariance is
#: the samples' covariance)
MC_SEED = 2017
#: the least fraction of :data:`MC_SAMPLES` that must be evaluated for a Monte-Carlo error,
#: and of the valid materials drawn that the model must evaluate (failed draws are replaced,
#: but a model failing on more than a quarter would leave a truncated spread); below either
#: the linearised error is used and the row says why
MC_MIN_USABLE = 0.75
#: draws per wanted sample at most: a draw the Material's checks reject (e.g. ``rho_lp`` above
#: ``rho_cp`` where ``rho_lp`` is barely determined) is replaced by the next one, sampling the
#: normal errors truncated to valid materials
MC_MAX_DRAWS = 8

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
    #: how ``gsh_err`` was made (:data:`LINEAR` or :data:`MONTE_CARLO`, with its counts)
    error_method: str = ""
    #: the deviations ``gsh_err`` is made of: per label (a coefficient, or a Monte-Carlo
    #: sample), one array like ``gsh``; ``gsh_err^2`` is the sum of their squares, the
    #: covariance of two points (of one run or of several) the sum of their products
    gsh_dev: dict[str, np.ndarray] | None = None

    @property
    def z(self) -> np.ndarray | None:
        if self.status != PREDICTED:
            return None
        return (self.dem - self.gsh) / np.hypot(self.dem_err, self.gsh_err)

    @property
    def is_series(self) -> bool:
        return self.x is not None

    def row(self) -> dict[str, Any]:
        """A flat table row. A series: ``n_points``, the abscissa's name ``x_name``, its last
        point's GSH/DEM values and z with that point's abscissa ``x`` and ``values_at = "last
        point"``, and the rms and max |z| over every point (the points themselves:
        ``series.csv``)."""
        out: dict[str, Any] = {"run_id": self.run_id, "protocol": self.protocol,
                               "quantity": self.quantity, "units": self.units,
                               "convention": self.convention, "status": self.status,
                               "reason": self.reason, **self.info}
        if self.error_method:
            out["error_method"] = self.error_method
        z = self.z
        if self.is_series:
            out.update(n_points=len(self.x), x_name=self.x_name)
            if z is not None:
                out.update(x=float(self.x[-1]), values_at=LAST_POINT)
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


def _moves(alt: np.ndarray, base: np.ndarray, dem_err: np.ndarray, step: float,
           sensitivity: float | None = None) -> bool:
    """Whether a variant moved the prediction: by more than ``sensitivity`` (default
    :data:`SENSITIVITY`) of the DEM error, or (relatively) by more than :data:`ELASTICITY` of
    the coefficient's log-change ``step``.

    >>> b = np.array([5e-5]); e = np.array([0.004])
    >>> _moves(2 * b, b, e, np.log(2)), _moves(b * (1 + 1e-4), b, e, np.log(2))
    (True, False)
    """
    absolute = np.abs(alt - base) > (SENSITIVITY if sensitivity is None else sensitivity) \
        * dem_err
    with np.errstate(divide="ignore", invalid="ignore"):
        relative = np.abs(np.log(np.abs(alt) / np.abs(base))) > ELASTICITY * step
    relative = relative & np.isfinite(np.log(np.abs(base)))
    return bool(np.any(absolute | relative))


Errors = tuple[dict[str, np.ndarray], dict[str, dict[str, np.ndarray]], str]


def _linear(fm: FittedMaterial, rhos: list[float], model: Model, base: dict[str, np.ndarray],
            quantities: list[str]) -> Errors:
    """Variance and deviations per quantity from -+ one standard error of each primary
    quantity (:meth:`~comparisons.fitted_material.FittedMaterial.inputs`; a one-sided
    difference where one side cannot be evaluated; infinite where neither can)."""
    inputs = fm.inputs()
    var = {q: np.zeros_like(base[q]) for q in quantities}
    dev: dict[str, dict[str, np.ndarray]] = {q: {} for q in quantities}

    def at(name: str, sign: float):
        moved = inputs.at({name: sign})
        if moved is None:
            raise PredictionError(f"the fit refuses {name} moved by {sign:+g} sigma")
        return moved.material(rhos)

    for name in inputs.labels:
        up = _safe(model, lambda name=name: at(name, +1.0))
        dn = _safe(model, lambda name=name: at(name, -1.0))
        for q in quantities:
            if isinstance(up, str) and isinstance(dn, str):
                var[q] = var[q] + np.inf
                continue
            if isinstance(up, str) or isinstance(dn, str):  # one-sided
                other = dn if isinstance(up, str) else up
                d = other[q] - base[q]
            else:
                d = (up[q] - dn[q]) / 2.0
            dev[q][name] = d
            var[q] = var[q] + d**2
    return var, dev, (f"{LINEAR}: -+1 sigma central differences of {inputs.what}, taken as "
                      "independent")


def _monte_carlo(fm: FittedMaterial, rhos: list[float], model: Model,
                 base: dict[str, np.ndarray], quantities: list[str], n_samples: int,
                 seed: int) -> Errors | str:
    """Variance (the samples' variance) and deviations per quantity from ``n_samples``
    evaluated draws of the primary quantities from their independent normal errors
    (:meth:`~comparisons.fitted_material.FittedMaterial.inputs`). A draw the fit or the
    Material's checks refuse is rejected and the next one taken (sampling the normal errors
    truncated to valid materials); one the model cannot evaluate counts as failed and is
    replaced too; neither counts as a sample. At most :data:`MC_MAX_DRAWS` times
    ``n_samples`` draws. The reason why not where fewer than :data:`MC_MIN_USABLE` of
    ``n_samples`` were evaluated, or where more than ``1 - MC_MIN_USABLE`` of the valid
    materials could not be evaluated (the spread would be that of the part of the
    coefficients' range the model leaves out)."""
    inputs = fm.inputs()
    names = inputs.labels
    draws = np.random.default_rng(seed).standard_normal((MC_MAX_DRAWS * n_samples,
                                                         len(names)))
    samples: dict[str, list[np.ndarray]] = {q: [] for q in quantities}
    labels, used, rejected, failed = [], 0, 0, 0
    for k, row in enumerate(draws):
        if len(labels) == n_samples:
            break
        used += 1
        moved = inputs.at(dict(zip(names, row, strict=True)))
        try:
            if moved is None:
                raise MaterialError("the fit refuses the draw")
            material = moved.material(rhos)
        except MaterialError:
            rejected += 1
            continue
        out = _safe(model, lambda material=material: material)
        if isinstance(out, str) or not all(np.all(np.isfinite(out[q])) and
                                           out[q].shape == base[q].shape for q in quantities):
            failed += 1
            continue
        labels.append(f"mc{k}")
        for q in quantities:
            samples[q].append(out[q])
    n = len(labels)
    counts = (f"{n} evaluated samples of {inputs.what} (seed {seed}; {used} draws: "
              f"{rejected} rejected by the material's checks, {failed} not evaluable)")
    if n < max(MC_MIN_USABLE * n_samples, 2) or failed > (1 - MC_MIN_USABLE) * (n + failed):
        return f"{MONTE_CARLO} not usable: {counts}"
    var, dev = {}, {}
    for q in quantities:
        a = np.array(samples[q])
        d = (a - a.mean(axis=0)) / np.sqrt(len(a) - 1)
        var[q] = np.sum(d**2, axis=0)
        dev[q] = dict(zip(labels, d, strict=True))
    return var, dev, f"{MONTE_CARLO}: sample sd of {counts}"


def evaluate(fm: FittedMaterial, rhos: list[float], model: Model, observed: list[Observed],
             run_id: str = "", protocol: str = "", errors: str = LINEAR,
             n_samples: int = MC_SAMPLES, seed: int = MC_SEED) -> list[Prediction]:
    """Every quantity of ``observed`` predicted by ``model`` (module docstring); ``rhos``: the
    densities (kg/m^3) the model visits, which the placeholder window must hold; ``errors``:
    :data:`LINEAR` or :data:`MONTE_CARLO` (``n_samples`` draws, generator seeded with
    ``seed``; the linearised error where too few samples are usable, and the row says so)."""
    if errors not in (LINEAR, MONTE_CARLO):
        raise ValueError(f"errors = {errors!r}: {LINEAR!r} or {MONTE_CARLO!r}")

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
        # the x0.01 / x100 variants (fitted_material.WIDE) look for a term a placeholder
        # silenced, which moves the quantity by a factor; a move within the DEM error there
        # is a weak dependence, as any coefficient moved a hundredfold may show
        wide = step > np.log(10.0)
        for o in observed:
            moved = isinstance(alt, str) or _moves(alt[o.quantity], base[o.quantity],
                                                   o.dem_err, step,
                                                   WIDE_SENSITIVITY if wide else None)
            if moved and name not in sensitive[o.quantity]:
                sensitive[o.quantity].append(name)
    quantities = [o.quantity for o in observed]
    res = _monte_carlo(fm, rhos, model, base, quantities, n_samples, seed) \
        if errors == MONTE_CARLO and fm.inputs().labels else None
    if res is None or isinstance(res, str):
        var, dev, method = _linear(fm, rhos, model, base, quantities)
        if isinstance(res, str):
            method = f"{method} ({res})"
    else:
        var, dev, method = res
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
                            gsh_err=np.sqrt(var[o.quantity]), error_method=method,
                            gsh_dev=dev[o.quantity]))
    return out


__all__ = ["FAILURES", "LINEAR", "MC_SAMPLES", "MC_SEED", "MONTE_CARLO", "NOT_PREDICTED",
           "PREDICTED", "SENSITIVITY", "Observed", "Prediction", "PredictionError", "evaluate"]
