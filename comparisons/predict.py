"""Predictions of DEM runs from a fitted material: ``gsh_model`` evaluated or integrated on
each run's own protocol (tables as :mod:`comparisons.columns` documents them; no job
directories here), every quantity with its predictive error and z, or *not predicted* and
why (:mod:`comparisons.predict_eval`).

Per run (SI; ``rho = phi rho_p`` in kg/m^3 from the run's measured phi; ``v_s = |v*_ij| =
gamma_dot / sqrt(2)`` from its measured bulk rate):

* steady shear (``results``): ``P`` (Pa; constant-volume runs), ``mu_s = sigma_s / P``
  (``sigma_s = |sigma*_ij|``, the paper's convention; the mu(I) literature's ``tau/P`` is
  ``mu_s / sqrt(2)``), ``T_k`` (m^2/s^2) from eq. 27 and the critical state
  (:func:`gsh_model.critical_state`); ``phi`` for a pressure-controlled run (``control ==
  "pressure"``): the density at which eq. 27 holds the measured P at the measured rate;
* start-up transient (``transients``): ``P``, ``sigma_s`` and ``sigma_s / P`` along the bulk
  strain ``eps_s = v_s t`` (eq. 3b-6 through gsh_model, :func:`transient_model`) at the
  run's rate and density, ``Delta_0`` from the run's pressure at the start of shear;
* cessation (``cessation``): ``T_k(t)`` and ``T_k(t) / T_k(steady)`` after the walls stop,
  integrated from the steady state at the run's rate (``protocols.cessation``);
* tapping: not predicted (:data:`TAPPING_REASON`).

A DEM value without a standard error (missing, zero) is compared without a z
(:mod:`comparisons.predict_unscored`).

``T_k`` from ``T_g``: GSH identifies ``w_T = rho b T_g^2 / 2`` with the kinetic energy, so
``T_k = b(rho) T_g^2 / 3`` (:func:`gsh_model.thermo.kinetic_temperature`). The prefactor is
the material's: in the fit's gauge ``b(rho_ref) = eta1 / (R_T rho_ref)``, and in steady shear
``T_g = f v_s`` with ``f^2 = eta1 / (R_T b rho)``, so ``T_k = eta1 v_s^2 / (3 R_T rho)``
whatever the (undetermined) shape of ``b(rho)``: ``c_T = eta1 / (3 R_T rho)`` is the fitted
prefactor (``material_fit``'s ``check_c_T`` compares it with the steady runs of the fit).
That holds when ``eta1`` and ``R_T`` are both fixed at ``rho_ref``; the fitted material takes
``R_T`` at the cessation run's density, so its ``T_k`` carries ``f(rho_ces)/f(rho_ref)``
(known limitation, see the README).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pandas as pd
from scipy.optimize import brentq

from gsh_model import critical_state, protocols, simulate_homogeneous
from gsh_model.material import DomainError
from gsh_model.thermo import kinetic_temperature

from .fitted_material import FittedMaterial
from .gsh_laws import stresses_3b6
from .predict_eval import (
    LINEAR,
    MONTE_CARLO,
    NOT_PREDICTED,
    Observed,
    Prediction,
    PredictionError,
    evaluate,
)
from .predict_unscored import cleaned, unscored
from .transients import _noise, _strain_scale

TAPPING_REASON = (
    "GSH compaction (eqs. gc5, DRelax, TE) advances by the dose per tap kappa = lambda1 T_e "
    "t_e, and T_e t_e is set by the tap (Gamma), not by a material coefficient: the fit "
    "gives kappa per Gamma (comparisons/compaction.py) and no law kappa(Gamma), so phi(taps) "
    "at another Gamma is not predicted")
#: the predictive error per protocol (:func:`comparisons.predict_eval.evaluate`): Monte Carlo
#: for all three, since none is costly. Measured per run on the synthetic runs of
#: tests/test_predict.py (8 primaries, 4 undetermined coefficients), linearised / Monte
#: Carlo: steady 4 / 14 ms, start-up 4 / 10 ms (closed form), cessation 0.35 / 1.1 s (an
#: integration takes 9 ms); the material fit per draw (0.3 ms) is made once per material
#: (:mod:`comparisons.fitted_inputs`). A sweep with long cessation runs may set "cessation"
#: to LINEAR
ERRORS = {"steady": MONTE_CARLO, "start-up": MONTE_CARLO, "cessation": MONTE_CARLO}
SIGMA_S_P = ("mu_s = sigma_s/P, sigma_s = |sigma*_ij| (mu = tau/P equals mu_s/sqrt(2) in GSH "
             "simple shear, not in the DEM, whose normal stresses differ)")


def steady_model(rho: float, v_s: float, pressure: float | None = None,
                 rho_p: float | None = None):
    """``model(material)`` for steady shear at ``rho`` (kg/m^3), ``v_s`` (1/s); with
    ``pressure`` (Pa) also ``phi`` at which eq. 27 holds it (needs ``rho_p``).

    ``T_k`` is ``eta1 v_s^2 / (3 R_T rho)`` (the module docstring's closed form):

    >>> from gsh_model import Material
    >>> m = Material.default()
    >>> out = steady_model(1500.0, 10.0)(m)
    >>> round(float(out["T_k"]) / (m.eta1 * 10.0**2 / (3 * m.R_T * 1500.0)), 12)
    1.0
    """
    def model(m) -> dict[str, Any]:
        cs = critical_state(m, rho)
        out = {"P": cs.P(v_s), "sigma_s": cs.sigma_s(v_s), "mu_s": cs.mu(v_s),
               "T_k": kinetic_temperature(m.b(rho), cs.T_g(v_s))}
        if pressure is not None:
            out["phi"] = density_at_pressure(m, pressure, v_s) / rho_p
        return out
    return model


def density_at_pressure(m, pressure: float, v_s: float) -> float:
    """The density (kg/m^3) at which eq. 27, ``P_c(rho) + e_p(rho) v_s^2``, equals
    ``pressure`` (Pa) inside the material's window; :class:`DomainError` if none does."""
    lo, hi = m.rho_bar, m.rho_cp
    a, b = lo + 1e-9 * (hi - lo), hi - 1e-9 * (hi - lo)

    def excess(rho):
        return float(critical_state(m, rho).P(v_s)) - pressure

    if excess(a) * excess(b) > 0:
        raise DomainError(f"no density in ({lo:.6g}, {hi:.6g}) kg/m^3 carries P = "
                          f"{pressure:.6g} Pa at v_s = {v_s:.4g} 1/s")
    return brentq(excess, a, b, xtol=1e-12 * hi)


def transient_model(rho: float, v_s: float, eps_s: np.ndarray, P0: float):
    """``model(material)`` for shear from rest at ``rho`` (kg/m^3), ``v_s`` (1/s): ``P``,
    ``sigma_s`` (Pa) and ``mu_s`` at the bulk strains ``eps_s`` (``v_s t``). Eq. 3b-6 through
    gsh_model (:func:`comparisons.gsh_laws.stresses_3b6`, the law the transients are fitted
    with) with the material's ``B(rho)``, ``B/A``, ``Delta_c``, ``L = lam f``, ``L1 = lam1 f``
    and ``u_c = 1/L``; ``Delta_0`` from ``P0 = B Delta_0^1.5`` (the run's pressure at the
    start of shear, ``u_s = 0``: :func:`predict_transient` takes its last snapshot at ``eps_s
    <= 0``, else its first, which starts the curve one snapshot late: on the synthetic
    start-ups of tests/test_predict.py 7 % low at the first point, 4 % at the sixth); plus
    the rate terms of eq. 27, ``e_p v_s^2`` and ``e_s v_s^2``, with ``T_g = f v_s`` from the
    start as eq. 3b-6 assumes. (The closed form does not stop where ``u_s / Delta`` leaves
    the convex region, as :func:`gsh_model.simulate_homogeneous` does;
    :mod:`comparisons.claims` reports the material's ``u_c / Delta_c`` against the limit
    ``sqrt(2 B/A)``.)

    Far along the strain it reaches the critical state's ``sigma_s / P`` (eq. 27):

    >>> from gsh_model import Material
    >>> m = Material.default()
    >>> out = transient_model(1500.0, 1.0, np.array([1e-3, 50.0]), 100.0)(m)
    >>> round(float(out["mu_s"][-1] / critical_state(m, 1500.0).mu(1.0)), 9)
    1.0
    """
    eps = np.asarray(eps_s, dtype=float)

    def model(m) -> dict[str, Any]:
        cs = critical_state(m, rho)
        B = m.B(rho)
        d0 = (max(P0, 0.0) / B) ** (2.0 / 3.0)
        P, S = stresses_3b6(eps, B, m.B_over_A, cs.Delta_c, d0, m.coeff("lam", rho) * cs.f,
                            m.coeff("lam1", rho) * cs.f)
        P, S = P + cs.e_p * v_s**2, S + cs.e_s * v_s**2
        return {"P": P, "sigma_s": S, "mu_s": S / P}
    return model


def cessation_model(rho: float, v_s0: float, t_s: np.ndarray):
    """``model(material)`` for the walls stopping at steady shear ``v_s0``: ``T_k(t)``
    (m^2/s^2) and ``T_k / T_k(steady)`` at the times ``t_s`` (s since the stop)."""
    t = np.asarray(t_s, dtype=float)

    def model(m) -> dict[str, Any]:
        cs = critical_state(m, rho)
        res = simulate_homogeneous(m, protocols.cessation(), float(t[-1]),
                                   {"T_g": cs.f * v_s0, "u_s": cs.u_c, "Delta": cs.Delta_c,
                                    "rho": rho}, rtol=1e-8, t_eval=t)
        if res.status != "finished" or len(res.t) != len(t):
            raise PredictionError(f"cessation integration: {res.status} ({res.message})")
        b = m.b(rho)
        tk = kinetic_temperature(b, res.T_g)
        return {"T_k": tk, "T_k_ratio": tk / kinetic_temperature(b, cs.T_g(v_s0))}
    return model


def _evaluate(fm: FittedMaterial, rhos: list[float], model, observed: list[Observed],
              run_id: str, protocol: str, errors: str) -> list[Prediction]:
    """:func:`~comparisons.predict_eval.evaluate` (predictive errors by ``errors``), with a
    DEM value that has no error compared without a z (:mod:`comparisons.predict_unscored`)."""
    preds = evaluate(fm, rhos, model, [cleaned(o) for o in observed], run_id, protocol,
                     errors=errors)
    return [unscored(p) for p in preds]


def _rho(fm: FittedMaterial, row: pd.Series) -> float:
    rho_p = fm.rho_p or float(row["rho_p"])
    return float(row["phi"]) * rho_p


def predict_steady(fm: FittedMaterial, row: pd.Series) -> list[Prediction]:
    """The steady quantities of one results row (module docstring)."""
    rho, v_s = _rho(fm, row), float(row["shear_rate_measured"]) / math.sqrt(2.0)
    pressure = row.get("control") == "pressure"
    obs = [Observed("mu_s", "", SIGMA_S_P, np.array([row["mu_s"]]), np.array([row["mu_s_err"]])),
           Observed("T_k", "m^2/s^2", "velocity variance per unit mass",
                    np.array([row["T_k"]]), np.array([row["T_k_err"]]))]
    if pressure:
        obs.append(Observed("phi", "", "central-slab volume fraction, at the measured P",
                            np.array([row["phi"]]), np.array([row["phi_err"]])))
    else:
        obs.insert(0, Observed("P", "Pa", "tr(sigma)/3, compression positive",
                               np.array([row["P"]]), np.array([row["P_err"]])))
    model = steady_model(rho, v_s, float(row["P"]) if pressure else None,
                         fm.rho_p or float(row["rho_p"]))
    return _evaluate(fm, [rho], model, obs, str(row["run_id"]),
                     "steady shear at pressure" if pressure else "steady shear",
                     errors=ERRORS["steady"])


def predict_transient(fm: FittedMaterial, g: pd.DataFrame,
                      results: pd.DataFrame | None) -> list[Prediction]:
    """``P``, ``sigma_s``, ``mu_s`` along one run's start-up (rows of ``transients``)."""
    g = g.sort_values("strain")
    run_id = str(g["run_id"].iloc[0])
    scale, _ = _strain_scale(run_id, results)
    eps = g["strain"].to_numpy(dtype=float) * scale
    keep = eps > 0
    # Delta_0 from the pressure at the start of shear: the last snapshot at eps_s <= 0 (u_s =
    # 0 there, as the closed form starts), else the first one sheared
    rest = g["P"].to_numpy(float)[~keep]
    eps, P, S = eps[keep], g["P"].to_numpy(float)[keep], g["sigma_s"].to_numpy(float)[keep]
    if len(eps) < 5:
        return []
    P0 = float(rest[-1]) if len(rest) and np.isfinite(rest[-1]) else float(P[0])
    # the bulk v_s = gamma_dot_measured / sqrt(2) (the transients' shear_rate_measured is the
    # bulk rate; ``scale`` converts the nominal strain, it is not a rate factor)
    v_s = float(g["shear_rate_measured"].iloc[0]) / math.sqrt(2.0)
    phi = float(g["phi"].iloc[0])
    rho_p = fm.rho_p or (float(results.loc[results["run_id"] == run_id, "rho_p"].iloc[0])
                         if results is not None and "rho_p" in results else 2500.0)
    rho = phi * rho_p
    eP, eS = _noise(P), _noise(S)
    mu = S / P
    obs = [Observed("P", "Pa", "tr(sigma)/3 of the slab", P, np.full(len(P), eP), eps, "eps_s"),
           Observed("sigma_s", "Pa", "|sigma*_ij|", S, np.full(len(S), eS), eps, "eps_s"),
           Observed("mu_s", "", SIGMA_S_P, mu, np.abs(mu) * np.hypot(eS / S, eP / P), eps,
                    "eps_s")]
    return _evaluate(fm, [rho], transient_model(rho, v_s, eps, P0), obs, run_id,
                     "start-up transient", errors=ERRORS["start-up"])


def predict_cessation(fm: FittedMaterial, g: pd.DataFrame,
                      results: pd.DataFrame | None) -> list[Prediction]:
    """``T_k(t)`` and ``T_k(t) / T_k(steady)`` of one cessation run."""
    g = g.sort_values("t_s")
    g = g[np.isfinite(g["T_k"]) & (g["T_k"] > 0) & (g["t_s"] >= 0)]
    if len(g) < 5:
        return []
    run_id = str(g["run_id"].iloc[0])
    t, tk = g["t_s"].to_numpy(float), g["T_k"].to_numpy(float)
    v_s0 = float(g["shear_rate_measured"].iloc[0]) / math.sqrt(2.0)
    steady = results[results["run_id"] == run_id] if results is not None else pd.DataFrame()
    rho_p = fm.rho_p or (float(steady["rho_p"].iloc[0]) if len(steady) else 2500.0)
    rho = float(g["phi"].iloc[0]) * rho_p
    rel = _noise(np.log(tk))  # the scatter of ln T_k about a smooth curve
    if len(steady):
        tk_ss, tk_ss_rel = float(steady["T_k"].iloc[0]), float(
            steady["T_k_err"].iloc[0] / steady["T_k"].iloc[0])
        ratio_note = "T_k(t) / T_k of the run's steady window"
    else:
        tk_ss, tk_ss_rel, ratio_note = tk[0], rel, "T_k(t) / T_k(first snapshot)"
    obs = [Observed("T_k", "m^2/s^2", "velocity variance per unit mass", tk, tk * rel, t, "t_s"),
           Observed("T_k_ratio", "", ratio_note, tk / tk_ss,
                    tk / tk_ss * math.hypot(rel, tk_ss_rel), t, "t_s")]
    preds = _evaluate(fm, [rho], cessation_model(rho, v_s0, t), obs, run_id, "cessation",
                      errors=ERRORS["cessation"])
    for p in preds:  # the steady T_k's error is in every point of the ratio (claims_stats)
        if p.quantity == "T_k_ratio":
            p.info["common_rel_err"] = tk_ss_rel
    return preds


def predict_tapping(g: pd.DataFrame) -> list[Prediction]:
    """One *not predicted* row per tapping run (:data:`TAPPING_REASON`)."""
    g = g.sort_values("tap")
    run_id = str(g["run_id"].iloc[0])
    return [Prediction(run_id, f"tapping Gamma={float(g['gamma'].iloc[0]):g}", "phi", "",
                       "bulk packing fraction after each tap", NOT_PREDICTED, TAPPING_REASON,
                       x=g["tap"].to_numpy(float), x_name="tap")]


def predict_tables(fm: FittedMaterial, tables: dict[str, pd.DataFrame | None],
                   fitted_ids: set[str] | None = None) -> list[Prediction]:
    """Every run of ``tables`` (``results``, ``transients``, ``cessation``, ``tapping``)
    predicted from ``fm``; ``fitted_ids``: the runs the material was fitted on (their rows are
    marked ``in_fit``: not held out)."""
    results = tables.get("results")
    out: list[Prediction] = []
    if results is not None:
        for _, row in results.iterrows():
            out += predict_steady(fm, row)
    for name, func in (("transients", predict_transient), ("cessation", predict_cessation)):
        t = tables.get(name)
        if t is not None and len(t):
            for _, g in t.groupby("run_id", sort=False):
                out += func(fm, g, results)
    if tables.get("tapping") is not None:
        for _, g in tables["tapping"].groupby("run_id", sort=False):
            out += predict_tapping(g)
    for p in out:
        p.info["in_fit"] = bool(fitted_ids and p.run_id in fitted_ids)
    return out


__all__ = ["ERRORS", "LINEAR", "MONTE_CARLO", "SIGMA_S_P", "TAPPING_REASON", "cessation_model",
           "density_at_pressure", "predict_cessation", "predict_steady", "predict_tables",
           "predict_tapping", "predict_transient", "steady_model", "transient_model"]
