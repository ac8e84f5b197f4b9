"""1-D profiles against a *fitted* material (:mod:`comparisons.profiles` with a
:class:`~comparisons.fitted_material.FittedMaterial`; issue 14, item 6).

What the material enters. The shape of ``T_k(y)`` fixes the boundary-layer length
``ell = xi_T / sqrt|1 - r|`` with no material (:func:`~comparisons.profiles.fit_shape`), and
``v_x(y)`` follows from that shape and the wall speed alone. The material gives
``r = pi_s / pi_c`` (eq. 27 at the run's density, scaled to its P), which turns ``ell`` into
``xi_T``, and it gives ``phi(y)`` (eq. 27 solved bin by bin at the uniform P).

A fitted material leaves coefficients undetermined, and each gets a placeholder
(:mod:`comparisons.fitted_material`). As in the predictions (:mod:`comparisons.predict_eval`),
every material-dependent number here is evaluated again with each placeholder moved to its
alternatives (:meth:`FittedMaterial.variants`):

* ``xi_T`` counts as *not determined* when a variant moves it by more than ``SENSITIVITY`` of
  its own standard error, or by more than ``ELASTICITY`` of the log-change
  (:func:`comparisons.predict_eval._moves`, the predictions' rule). The shape fixes
  ``q = (1 - r) / xi_T^2``, so at fixed shape ``xi_T' = xi_T sqrt|1 - r'| / sqrt|1 - r|``
  exactly. A variant that flips the sign of ``1 - r`` leaves no ``xi_T`` and counts as a
  move. Its error is the shape fit's. The material's error on ``r`` is not propagated: with
  ``r`` fixed, ``xi_T`` is a length of this run, not a material prediction;
* ``phi(y)`` is predicted only where no variant moves it
  (:func:`~comparisons.predict_eval.evaluate`). Its z-scores combine the DEM error with the
  material's predictive error.

The row names the coefficients a quantity depends on, and the runs that would determine
them.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from typing import Any

import numpy as np

from .fitted_material import FittedMaterial
from .fitting import FitResult
from .predict_eval import (
    FAILURES,
    LINEAR,
    PREDICTED,
    Observed,
    Prediction,
    _moves,
    evaluate,
)
from .profiles import ProfileComparison, ShearProfile, compare_profile, predict_phi, stress_ratio

#: the quantity name of the phi(y) prediction
PHI_Y = "phi(y)"


@dataclass
class FittedProfile:
    """A :class:`~comparisons.profiles.ProfileComparison` made with the full material of a
    fitted one, and what the undetermined coefficients leave of it. ``xi_depends`` names the
    coefficients that move ``xi_T``; ``phi`` is the ``phi(y)`` prediction (status, reason,
    z-scores with the predictive error)."""

    comparison: ProfileComparison
    material: str
    xi_depends: list[str]
    xi_needs: str
    phi: Prediction

    def row(self) -> dict[str, Any]:
        """:meth:`ProfileComparison.row`, with ``material``, ``xi_T_status`` and ``phi_status``.
        A ``xi_T`` that depends on an undetermined coefficient is given as NaN (and so is the
        placeholder material's ``r``), with the reason in ``xi_T_error``. A ``phi(y)`` that
        is not predicted has NaN z-scores, with the reason in ``phi_reason``."""
        out = self.comparison.row()
        out["material"] = self.material
        has_xi = isinstance(self.comparison.xi_fit, FitResult)
        out["xi_T_depends_on"] = ", ".join(self.xi_depends)
        if self.xi_depends:
            for k in ("xi_T_m", "xi_T_err_m", "xi_T_d", "xi_T_err_d", "r"):
                out[k] = math.nan
            out["xi_T_status"] = "not determined"
            placeholder = "" if has_xi else \
                f" (with the placeholders: {self.comparison.xi_fit})"
            out["xi_T_error"] = (f"depends on what the material does not determine "
                                 f"({', '.join(self.xi_depends)}) through r = pi_s/pi_c; "
                                 f"needs {self.xi_needs}{placeholder}")
        else:
            out["xi_T_status"] = "determined" if has_xi else "not determined"
        out["phi_status"] = self.phi.status
        out["phi_reason"] = self.phi.reason
        out["phi_depends_on"] = ", ".join(depends_on(self.phi.reason))
        z = self.phi.z
        if z is None:
            out.update(z_rms_phi=math.nan, z_max_phi=math.nan, phi_rms_abs=math.nan)
        else:
            z = z[np.isfinite(z)]
            out.update(z_rms_phi=float(np.sqrt(np.mean(z**2))) if len(z) else math.nan,
                       z_max_phi=float(np.max(np.abs(z))) if len(z) else math.nan,
                       n_phi=int(len(z)))
        if self.phi.error_method:
            out["phi_error_method"] = self.phi.error_method
        return out


def densities(p: ShearProfile) -> list[float]:
    """The densities (kg/m^3) the comparison visits: the run's mean and every bin's."""
    phis = [float(np.nanmin(p.phi)), float(np.nanmax(p.phi))]
    mean = p.meta.get("phi_mean")
    return [p.rho_p * x for x in [*phis, *([float(mean)] if mean is not None else [])]]


def _xi_of(p: ShearProfile, material, rho: float, xi: float, r: float) -> float:
    """``xi_T`` at the shape that fixed ``xi`` with ``r``, for ``material``'s ``r``."""
    r_alt = stress_ratio(material, rho, p.P, p.sigma_s, p.shear_rate)
    if (1.0 - r_alt) * (1.0 - r) <= 0:
        return math.nan  # the other branch: no xi_T at this shape
    return xi * math.sqrt(abs(1.0 - r_alt) / abs(1.0 - r))


def xi_dependence(p: ShearProfile, fm: FittedMaterial, c: ProfileComparison,
                  rhos: list[float]) -> list[str]:
    """The undetermined coefficients whose alternatives move ``c``'s ``xi_T`` (module
    docstring). Where the placeholder material gave no ``xi_T`` (a shape curving the other way
    than its ``1 - r``), those that move ``r`` itself (relatively, as the predictions' rule) or
    flip the sign of ``1 - r``: the failure is then the placeholders', not the data's."""
    if c.r is None:
        return []
    rho = p.meta.get("phi_mean", float(np.mean(p.phi))) * p.rho_p
    has_xi = isinstance(c.xi_fit, FitResult)
    if has_xi:
        base, err = c.xi_fit.params["xi_T"], c.xi_fit.errors["xi_T"]
    else:
        base, err = c.r, math.inf
    names: list[str] = []
    for name, scale in fm.variants():
        m = None
        try:
            m = fm.material(rhos, scale)
            alt = (_xi_of(p, m, rho, base, c.r) if has_xi
                   else stress_ratio(m, rho, p.P, p.sigma_s, p.shear_rate))
        except FAILURES:
            alt = math.nan
        flipped = not has_xi and math.isfinite(alt) and (1.0 - alt) * (1.0 - c.r) <= 0
        step = abs(math.log(max(scale.values())))
        moved = flipped or not math.isfinite(alt) or _moves(np.array([alt]), np.array([base]),
                                                             np.array([err]), step)
        if moved and name not in names:
            names.append(name)
    return names


#: the names in predict_eval's reason "depends on what the material does not determine (...)"
_DEPENDS = re.compile(r"does not determine \(([^)]*)\)")


def depends_on(reason: str) -> list[str]:
    """The coefficient names of a prediction's "not predicted" reason.

    >>> depends_on("depends on what the material does not determine (a, R_T); needs a: ...")
    ['a', 'R_T']
    """
    m = _DEPENDS.search(reason or "")
    return [n.strip() for n in m.group(1).split(",")] if m else []


def compare_fitted(p: ShearProfile, fm: FittedMaterial, errors: str = LINEAR) -> FittedProfile:
    """The 1-D comparison of ``p`` with the fitted material ``fm`` (module docstring):
    the full material's :func:`~comparisons.profiles.compare_profile`, ``xi_T``'s dependence
    on the undetermined coefficients, ``phi(y)`` through :func:`~comparisons.predict_eval.evaluate`
    (``errors``: its predictive-error method)."""
    rhos = densities(p)
    c = compare_profile(p, fm.material(rhos))
    q = c.shape_fit.params["s"] / (0.5 * p.L) ** 2
    obs = Observed(PHI_Y, "1", "packing fraction of each bin between the wall layers",
                   np.asarray(p.phi, float), np.asarray(p.phi_err, float),
                   np.asarray(p.y, float), "y_m")
    phi = evaluate(fm, rhos, lambda m: {PHI_Y: predict_phi(p, q, m)}, [obs], p.run_id,
                   "plane shear profile", errors)[0]
    if phi.status == PREDICTED:
        c.phi_pred, c.z_phi = phi.gsh, phi.z
    else:
        c.phi_pred = np.full(len(p.y), np.nan)
        c.z_phi = np.full(len(p.y), np.nan)
    deps = xi_dependence(p, fm, c, rhos)
    needs = "; ".join(f"{n}: {fm.need(n)}" for n in deps)
    return FittedProfile(c, fm.path, deps, needs, phi)


__all__ = ["PHI_Y", "FittedProfile", "compare_fitted", "densities", "depends_on",
           "xi_dependence"]
