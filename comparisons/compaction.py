"""Compaction by tapping: ``phi(n)`` per run (one Gamma) with two laws.

* Inverse-log (Knight et al., PRE 51, 3957, 1995): ``phi_f - dphi / (1 + B ln(1 + n/tau))``.
* GSH (``gsh_model.compaction``; eqs. gc5, DRelax, TE): ``Delta`` relaxes at the rest pressure
  of the layer, ``d Delta / dn = -kappa Delta / (1 + |A|/phi)``, ``phi`` follows from
  ``B(phi) Delta^1.5 = P``. Fitted: ``phi_bar`` (hence ``phi_lp``), ``phi_cp``, ``phi0`` and
  ``log10 kappa`` (the
  dose per tap ``lambda1 T_e t_e``). Fixed: ``P / B0`` with ``P`` the weight of half the column
  over the base area (mid-depth pressure, Pa) and ``B0`` taken as the grains' Young's modulus
  (an assumption: GSH's ``B0`` for these grains is not known independently).

``phi`` is the bulk packing fraction after each tap (tap 0 = the settled column). Both laws
get the same per-point error, estimated model-free from the scatter of successive taps
(``std(diff(phi)) / sqrt(2)`` over the second half of the series), so their chi-square, AIC
and BIC compare.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from .fitting import FitError, FitResult, fit, fit_best, profile_interval, propagate
from .gsh_laws import compaction_phi, phi_bar_of, phi_lp_of
from .models import inverse_log_compaction
from .selection import compare


def scatter_error(phi: np.ndarray) -> float:
    """Model-free noise level of a compaction series (at least 1e-5)."""
    tail = np.asarray(phi, dtype=float)[len(phi) // 2:]
    return max(float(np.std(np.diff(tail), ddof=1) / np.sqrt(2)) if len(tail) > 2 else 0.0,
               1e-5)


def fit_inverse_log(n, phi, err, label="inverse_log") -> FitResult:
    phi = np.asarray(phi, dtype=float)
    p0 = [float(phi.max()) + 0.005, float(phi.max() - phi[0]) + 0.005, 1.0, 1.0]
    return fit(inverse_log_compaction, n, phi, err, p0=p0, names=["phi_f", "dphi", "B", "tau"],
               bounds=([0.3, 0, 1e-3, 1e-3], [0.75, 0.5, 1e3, 1e3]), absolute_sigma=True,
               label=label)


#: the parameters of the GSH compaction fit that get a 2-sigma profile-likelihood interval:
#: those whose linearised intervals under-cover (see :func:`fit_gsh_compaction`)
PROFILED = ("phi_bar", "phi_lp", "phi_cp", "log10_kappa")


def _reparametrised(best: FitResult, names: list[str], forward) -> FitResult:
    """``best`` in the parameters ``q = forward(p)`` (``p`` the fitted parameters, in the
    order of the covariance): values ``q(p_hat)``, covariance ``J C J^T`` with ``J = dq/dp``
    (central differences), the same chi-square; so that a profile in ``q`` starts from its
    linearised end."""
    p = np.array(list(best.params.values())[:len(best.covariance)], dtype=float)
    q = np.asarray(forward(p), dtype=float)
    jac = np.zeros((len(q), len(p)))
    for j in range(len(p)):
        h = 1e-7 * max(abs(p[j]), 1.0)
        up, dn = p.copy(), p.copy()
        up[j] += h
        dn[j] -= h
        jac[:, j] = (np.asarray(forward(up)) - np.asarray(forward(dn))) / (2 * h)
    cov = jac @ np.asarray(best.covariance) @ jac.T
    return FitResult(best.model, dict(zip(names, map(float, q), strict=True)),
                     dict(zip(names, map(float, np.sqrt(np.diag(cov))), strict=True)),
                     best.n_points, best.chi2, best.chi2_red, best.aic, best.bic, cov,
                     dict(best.report))


def fit_gsh_compaction(n, phi, err, p_over_b0: float, label="gsh_compaction",
                       max_nfev: int = 400, intervals: bool = True) -> FitResult:
    """GSH compaction fit (see the module docstring); raises FitError on failure.

    ``B`` depends on ``phi_lp`` only through ``phi_bar`` (eq. 2b-4,
    :func:`gsh_model.compaction.phi_bar`); the fitted parameter is
    ``log_span = ln(phi_cp - phi_bar)`` (its errors are closer to Gaussian than those of
    ``phi_bar``); ``phi_bar`` and ``phi_lp`` (:func:`gsh_model.compaction.phi_lp_of`) are
    derived, their (linearised) errors propagated with the covariance.

    With ``intervals``, 2-sigma profile-likelihood intervals of :data:`PROFILED` in
    ``result.intervals`` (``report["interval_sigma"] = 2``): that of ``log10_kappa`` on the
    fitted model; those of the derived ``phi_bar`` and ``phi_lp`` on the same law
    re-parametrised in ``(phi_bar, phi_cp, phi0, log10_kappa)`` and
    ``(phi_lp, phi_cp, phi0, log10_kappa)``, from the fit transformed by the Jacobian of the
    change of variables (:func:`_reparametrised`), within the fit's bounds (``phi_bar`` from
    ``phi_cp - 0.74``, the largest span, to the largest ``phi0``) and its domain
    ``phi_bar < phi0 < phi_cp``; an end that reaches a bound is the bound (the data often
    leave ``phi_bar`` unbounded below). Each costs 3-10 refits of the other three parameters.
    Synthetic tests (``tests/test_fits_gsh.py``: data from :func:`gsh_model.compaction.
    packing_after_taps`, 30 taps, noise 5e-4): the 2-sigma profile intervals of ``phi_bar``,
    ``phi_lp``, ``log10_kappa`` hold the truth in 98 / 98 / 98 % of 50 trials (seed 21) and
    98.7 / 98.7 / 98.0 % of 150 (seed 31); the linearised ones in only 86 / 86 / 88 % and
    84.7 / 84.7 / 94.7 % (nominal 95.4 %). ``phi_cp`` is profiled on the fitted model: 96 % and
    91.3 % (linearised 96 % and 89.3 %, under the 90 % target in the larger run). The
    linearised ``phi0`` covers 100 / 97 %.
    """
    phi = np.asarray(phi, dtype=float)

    def law(n, pb, phi_cp, phi0, log_kappa):
        if not pb < phi0 < phi_cp:
            return np.full(len(n), 10.0)  # outside the domain: a large, smooth penalty
        return compaction_phi(n, phi_lp_of(pb, phi_cp), phi_cp, phi0, 10.0**log_kappa,
                              p_over_b0)

    def model(n, log_span, phi_cp, phi0, log_kappa):
        return law(n, phi_cp - np.exp(log_span), phi_cp, phi0, log_kappa)

    def law_lp(n, phi_lp, phi_cp, phi0, log_kappa):
        return law(n, phi_bar_of(phi_lp, phi_cp), phi_cp, phi0, log_kappa)

    top = float(phi.max())
    first = [np.log(top + 0.005 - float(phi[0]) + 0.05), top + 0.005, float(phi[0])]
    lo, hi = [np.log(1e-3), top - 0.02, 0.3, -3.0], [np.log(0.74), 0.74, top, 8.0]
    best = fit_best(model, n, phi, err,
                    starts=[first + [lk] for lk in (0.0, 1.0, 2.0, 3.0)],  # dose: decades
                    names=["log_span", "phi_cp", "phi0", "log10_kappa"],
                    bounds=(lo, hi), absolute_sigma=True, label=label, max_nfev=max_nfev)

    def bar(log_span, phi_cp):
        return phi_cp - float(np.exp(log_span))

    def loose(log_span, phi_cp):
        return phi_lp_of(bar(log_span, phi_cp), phi_cp)

    p = best.params
    if intervals:
        rest = ["phi_cp", "phi0", "log10_kappa"]
        low_bar = bar(hi[0], p["phi_cp"])   # the widest span at the fitted phi_cp
        ends = {k: profile_interval(model, n, phi, err, best, k, bounds=(lo, hi),
                                    max_nfev=max_nfev) for k in ("phi_cp", "log10_kappa")}
        for name, func, q_law, q_lo, q_hi in (
                ("phi_bar", bar, law, low_bar, top),
                ("phi_lp", loose, law_lp, phi_lp_of(low_bar, p["phi_cp"]), hi[1])):
            alt = _reparametrised(best, [name] + rest,
                                  lambda x, f=func: [f(x[0], x[1]), *x[1:]])
            ends[name] = profile_interval(q_law, n, phi, err, alt, name,
                                          bounds=([q_lo] + lo[1:], [q_hi] + hi[1:]),
                                          max_nfev=max_nfev)
        best.intervals.update({k: (float(a), float(b)) for k, (a, b) in ends.items()})
        best.report["interval_sigma"] = 2.0
    for name, func in (("phi_bar", bar), ("phi_lp", loose)):
        value = func(p["log_span"], p["phi_cp"])
        best.errors[name] = propagate(func, best, ["log_span", "phi_cp"])
        p[name] = value
    best.report["p_over_B0"] = p_over_b0
    return best


def fit_tapping(taps: pd.DataFrame) -> list[dict[str, object]]:
    """One row per tapping run: both fits, the preferred one (AIC) and the noise level."""
    rows = []
    for run_id, g in taps.groupby("run_id"):
        g = g.sort_values("tap")
        n, phi = g["tap"].to_numpy(dtype=float), g["phi"].to_numpy()
        sigma = scatter_error(phi)
        err = np.full(len(phi), sigma)
        gamma = float(g["gamma"].iloc[0])
        row: dict[str, object] = {"run_id": run_id, "gamma": gamma, "n_taps": int(n.max()),
                                  "phi_error": sigma, "phi_initial": float(phi[0]),
                                  "phi_final": float(phi[-1])}
        p_over_b0 = 0.5 * float(g["P_base"].iloc[0]) / float(g["youngs_modulus"].iloc[0])
        try:
            row["inverse_log"] = fit_inverse_log(n, phi, err, f"inverse-log, Gamma={gamma:g}")
        except FitError as exc:
            row["inverse_log"] = exc
        try:
            row["gsh"] = fit_gsh_compaction(n, phi, err, p_over_b0,
                                            f"GSH compaction, Gamma={gamma:g}")
        except FitError as exc:
            row["gsh"] = exc
        ok = {k: row[k] for k in ("inverse_log", "gsh") if isinstance(row[k], FitResult)}
        row.update(compare(ok) if len(ok) == 2 else {"preferred": next(iter(ok), None)})
        rows.append(row)
    return rows
