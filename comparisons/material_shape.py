"""The shape of ``b(rho)`` (eq. 2b-5: ``b = b1/rho + b0 (1 - rho/rho_cp)^a``) from steady shear
at several densities.

At each eq.-27 density the pressure's rate term ``e_p = g_p f^2`` and GSH's steady
``T_k = c_T v_s^2``, ``c_T = b f^2 / 3``, give ``e_p / c_T = 3 g_p / b = -(3/2) rho^2 d ln b /
d rho`` (:func:`comparisons.gsh_laws.ep_over_cT`): ``f``, and with it the gauge, cancels, so
the ratio across densities fixes the shape of ``b`` -- ``a`` and ``s``, the ratio of the
``b0`` term to the ``b1`` term at ``rho_ref`` -- and ``b(rho_ref) = b_ref = eta1 / (R_T
rho_ref)`` its scale (:func:`comparisons.gsh_laws.shape_b`). ``rho_cp`` comes from the
tapping.

A density counts only where both of its laws describe their data (their chi-square at
p >= P_FAIL): a ``c_T`` from a ``T_k`` that does not grow as ``v_s^2`` is no GSH coefficient.
Three such densities are needed (two parameters, one degree of freedom); the fit of the
shape must itself pass its chi-square. Errors: the fit's covariance (conservative: scaled by
``max(1, chi2_red)``) and ``b_ref``'s, propagated to first order; each coefficient is then
judged by :func:`comparisons.material_params.resolved`. Coverage on synthetic sweeps made
by ``gsh_model``: tests/test_material_shape.py.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from scipy.stats import chi2 as chi2_dist

from .fitting import FitError, fit_best
from .gsh_laws import ep_over_cT, shape_b
from .material_params import (
    DETERMINED,
    NOT_DETERMINED,
    Parameter,
    finite,
    join_notes,
    linearised,
    resolved,
)
from .thresholds import P_FAIL

NEEDS_SPLIT = ("steady shear at lower densities, where the b1 / rho term of b(rho) weighs "
               "more, or nearer rho_cp")
UNITS = {"b0": "Pa s^2 m^3/kg", "b1": "Pa s^2 m^6/kg^2", "a": ""}
NEED = ("steady shear at >= 3 densities where eq. 27 and T_k = c_T v_s^2 both describe the "
        "data (the shape of b(rho), eq. 2b-5: e_p / c_T = -(3/2) rho^2 d ln b / d rho)")


def usable_rows(eq27: list[dict[str, Any]]) -> tuple[list[dict[str, Any]], list[str]]:
    """The eq.-27 rows with ``e_p`` and ``c_T`` and their errors whose pressure and ``T_k``
    laws both pass their chi-square, and why each other row does not count.

    >>> ok, why = usable_rows([{"phi": 0.6, "e_p": 2.0, "e_p_err": 0.1, "c_T": 1e-4,
    ...                         "c_T_err": 1e-5, "chi2_T_k_gsh": 300.0, "dof_T_k_gsh": 3}])
    >>> ok, why[0]
    ([], 'phi 0.6: T_k = c_T v_s^2 does not describe its data (chi^2/dof = 300/3)')
    """
    ok, why = [], []
    for r in eq27:
        if not all(finite(r.get(k)) and r[k] > 0 for k in ("e_p", "e_p_err", "c_T", "c_T_err")):
            why.append(f"phi {r['phi']:.4g}: no e_p or c_T with an error")
            continue
        bad = [law for law, key in (("eq. 27 for P", "pressure"),
                                    ("T_k = c_T v_s^2", "T_k_gsh"))
               if finite(r.get(f"chi2_{key}")) and r.get(f"dof_{key}")
               and chi2_dist.sf(r[f"chi2_{key}"], r[f"dof_{key}"]) < P_FAIL]
        if bad:
            key = "pressure" if bad[0].startswith("eq") else "T_k_gsh"
            why.append(f"phi {r['phi']:.4g}: {bad[0]} does not describe its data (chi^2/dof = "
                       f"{r[f'chi2_{key}']:.3g}/{r[f'dof_{key}']:g})")
            continue
        ok.append(r)
    return ok, why


def _not(reason: str) -> dict[str, Parameter]:
    return {n: Parameter(n, NOT_DETERMINED, UNITS[n], note=reason) for n in ("b0", "b1", "a")}


def b_shape_rows(eq27: list[dict[str, Any]], rho_cp: Parameter, b_ref: Parameter | None,
                 rho_ref: float | None, dens: float | None) -> dict[str, Parameter]:
    """``b0``, ``b1``, ``a`` (module docstring); ``a`` needs no gauge, ``b0`` and ``b1`` need
    ``b_ref`` (``eta1`` and ``R_T`` determined)."""
    if not dens or not rho_ref:
        return _not(join_notes(NEED, "and the grain density and the gauge rho_ref"))
    rows, why = usable_rows(eq27)
    if rho_cp.status != DETERMINED:
        return _not(join_notes(NEED, "and rho_cp (tapping runs the GSH compaction law "
                                     "describes)", "; ".join(why)))
    cp = rho_cp.value
    rows = [r for r in rows if r["phi"] * dens < cp]
    if len(rows) < 3:
        return _not(join_notes(f"{NEED}; {len(rows)} such density(ies) below rho_cp",
                               "; ".join(why)))
    rho = np.array([r["phi"] * dens for r in rows])
    y = np.array([r["e_p"] / r["c_T"] for r in rows])
    err = y * np.hypot([r["e_p_err"] / r["e_p"] for r in rows],
                       [r["c_T_err"] / r["c_T"] for r in rows])

    def model(x, log_s, a):
        return ep_over_cT(x, math.exp(log_s), a, cp, rho_ref)

    # start from the best of a coarse grid (a least-squares run per start cost 0.16 s in all,
    # and the predictive errors refit the material per Monte Carlo draw)
    grid = [(ls, a) for ls in np.linspace(math.log(1e-4), math.log(1e4), 17)
            for a in np.linspace(0.05, 0.95, 10)]
    cost = [float(np.sum(((model(rho, ls, a) - y) / err) ** 2)) for ls, a in grid]
    order = np.argsort(cost)
    starts = [list(grid[i]) for i in order[:2]]
    try:
        fit = fit_best(model, rho, y, err, starts=starts, names=["log_s", "a"],
                       bounds=([math.log(1e-4), 1e-3], [math.log(1e4), 0.999]),
                       absolute_sigma="conservative", label="b(rho) shape: e_p/c_T")
    except FitError as exc:
        return _not(join_notes(f"{NEED}; the shape fit failed ({exc})", "; ".join(why)))
    dof = fit.n_points - 2
    p = float(chi2_dist.sf(fit.chi2, dof))
    obs = (f"steady shear at {len(rows)} densities (phi " + ", ".join(
        f"{r['phi']:.4g}" for r in rows) + "): e_p / c_T = -(3/2) rho^2 d ln b / d rho, with "
        f"rho_cp = {cp:.6g} kg/m^3 from tapping")
    left = "; ".join(why)
    if p < P_FAIL:
        return _not(join_notes(f"eq. 2b-5's b(rho) does not describe e_p / c_T across the "
                               f"densities (chi^2/dof = {fit.chi2:.3g}/{dof}, p = {p:.2g})",
                               left))
    fit_note = join_notes(f"shape fit chi^2/dof = {fit.chi2:.3g}/{dof} (p = {p:.2g}); s = "
                          f"{math.exp(fit.params['log_s']):.4g} (b0 term / b1 term at rho_ref)",
                          left)
    out = {"a": resolved(linearised(Parameter(
        "a", DETERMINED, "", fit.params["a"], fit.errors["a"], observable=obs, note=fit_note)))}
    if b_ref is None or b_ref.status not in (DETERMINED, "derived") or not b_ref.value:
        for n in ("b0", "b1"):
            out[n] = Parameter(n, NOT_DETERMINED, UNITS[n], note=join_notes(
                "its scale b(rho_ref) = b_ref = eta1 / (R_T rho_ref) needs eta1 and R_T at "
                "rho_ref", fit_note))
        return out
    cov = np.asarray(fit.covariance)
    q = np.array([fit.params["log_s"], fit.params["a"]])

    def coeffs(v):
        return np.array(shape_b(b_ref.value, math.exp(v[0]), v[1], cp, rho_ref))

    base = coeffs(q)
    jac = np.zeros((2, 2))
    for j in range(2):
        h = 1e-6 * max(abs(q[j]), 1.0)
        up, dn = q.copy(), q.copy()
        up[j] += h
        dn[j] -= h
        jac[:, j] = (coeffs(up) - coeffs(dn)) / (2 * h)
    var = np.diag(jac @ cov @ jac.T) + (base * b_ref.error / b_ref.value) ** 2
    for i, n in enumerate(("b0", "b1")):
        out[n] = resolved(linearised(Parameter(
            n, DETERMINED, UNITS[n], float(base[i]), float(math.sqrt(var[i])),
            observable=obs + ", scaled by b_ref", note=join_notes(
                "errors: the shape fit's covariance and b_ref's (independent)", fit_note))))
    # b0 and b1 split b_ref between them (by s): one without the other would leave the gauge
    # b(rho_ref) = b_ref to a placeholder of the other, so both or neither
    unresolved = [n for n in ("b0", "b1") if out[n].status != DETERMINED]
    if unresolved:
        text = "; ".join(f"{n} = {float(base[i]):.3g} +- {math.sqrt(var[i]):.2g}"
                         for i, n in enumerate(("b0", "b1")))
        for n in ("b0", "b1"):
            out[n] = Parameter(n, NOT_DETERMINED, UNITS[n], observable=obs, note=join_notes(
                f"the data do not resolve how b_ref splits between the b0 and b1 terms "
                f"({text}; {', '.join(unresolved)} beyond half its value); both or neither",
                NEEDS_SPLIT, fit_note))
    return out


__all__ = ["NEED", "b_shape_rows", "usable_rows"]
