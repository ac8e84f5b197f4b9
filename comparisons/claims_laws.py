"""The claims decided by refitting laws on the fitted runs and predicting held-out steady
runs with them (:mod:`comparisons.claims`): gsh-mu against mu(I), and eq. 27 against free
power laws. Each pair of laws is compared on the same data, the same quantity, the same
points and the same noise model; the held-out points by :func:`~comparisons.claims_stats.
law_chi2`.

>>> mu_ihat_vs_mu_i(None, None, pd.DataFrame())["status"]
'too little data'
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from .claims_stats import (
    FAILS,
    HOLDS,
    TOO_LITTLE,
    UNDECIDED,
    Chi2,
    aic_prefers,
    claim,
    fit_cross_covariance,
    law_chi2,
    laws_chi2,
)
from .fitting import FitResult
from .gsh_laws import eq27_pressure, eq27_shear, gsh_mu_of_Ihat
from .models import mu_of_I, power_law

#: a held-out run is at a fitted volume fraction when its phi is this close to the group's
PHI_MATCH = 2e-3
#: the quantity both mu laws are compared on (the paper's, eq. gsh-mu and its mu(I) form)
MU_QUANTITY = ("mu_s = sigma_s/P, sigma_s = |sigma*_ij| (the paper's mu, in eq. gsh-mu and in "
               "its mu(I) form; the mu(I) literature's tau/P = |sigma_xy|/P is not used)")
NOISE = "the DEM's mu_s_err as given, for both laws (fits and predictions)"
MU_CLAIM = "mu(I_hat) vs mu(I)"


def _left_out(ids) -> str:
    """The held-out steady runs given but not in the table the comparisons weigh by (a run
    without the DEM error of P, sigma_s or mu: :func:`comparisons.predict_unscored.
    scored_rows`)."""
    ids = list(ids)
    return (f"{len(ids)} held-out run(s) given but left out ({', '.join(ids)}: no DEM error of "
            "P, sigma_s or mu to weigh by)") if ids else ""


def _at_fitted_phi(held: pd.DataFrame, phis: list[float]) -> np.ndarray:
    """Per held-out row (in order), the fitted phi within :data:`PHI_MATCH` of its target
    (else measured) phi, or NaN."""
    from .rheology import _phi_key

    if not len(held):
        return np.array([])
    keys = _phi_key(held, 6).to_numpy(float)
    out = np.full(len(held), np.nan)
    for phi in phis:
        out[np.abs(keys - phi) < PHI_MATCH] = phi
    return out


def mu_status(gsh_fit: Chi2, gsh_held: Chi2, mu_i_held: Chi2, by_aic: str) -> str:
    """gsh-mu must be consistent with the fitted runs (its fit's chi-square) and predict the
    held-out runs (their chi-square), both at :data:`~comparisons.claims_stats.P_FAIL`; where
    the AIC on the fitted runs decisively prefers mu(I) (``by_aic == "peer"``), mu(I)
    predicting the held-out runs as well or better fails the claim, worse is a disagreement
    (undecided).

    >>> ok, bad = Chi2(10.0, 10), Chi2(40.0, 10)
    >>> [mu_status(*a) for a in ((bad, ok, ok, "tie"), (ok, bad, ok, "tie"),
    ...                          (ok, ok, Chi2(5.0, 10), "peer"), (ok, Chi2(5.0, 10), ok, "peer"),
    ...                          (ok, ok, ok, "model"))]
    ['fails', 'fails', 'fails', 'undecided', 'holds']
    """
    if gsh_fit.fails or gsh_held.fails:
        return FAILS
    if by_aic == "peer":
        return FAILS if mu_i_held.chi2 <= gsh_held.chi2 else UNDECIDED
    return HOLDS


def mu_ihat_vs_mu_i(summary: dict | None, train: pd.DataFrame | None,
                    held: pd.DataFrame, left_out=()) -> dict[str, str]:
    """gsh-mu, ``mu_s = mu1 + (mu2 - mu1) I_hat`` (``I_hat = e_p(phi) v_s^2 / P`` from each
    phi's eq.-27 fit), against mu(I), ``mu_s = mu1 + (mu2 - mu1) I / (I + I0)``: both fitted
    on :data:`MU_QUANTITY` of the same fitted runs (those at a phi with an eq.-27 fit) with
    :data:`NOISE`; compared by AIC there and by the chi-square of the same held-out runs (at
    a fitted phi, where ``I_hat`` is defined); ``left_out``: the ids of held-out runs given
    without the errors to weigh by (named, not counted)."""
    from .rheology import (
        fit_mu_hat,
        fit_mu_I_on_mu_s,
        fit_per_phi,
        mu_hat_covariance,
        shared_within_phi,
    )

    if train is None or len(train) < 4:
        h = ((summary or {}).get("rheology") or {}).get("mu_hat") or {}
        aic = (f"AIC in the fit summary ({MU_QUANTITY}): gsh-mu in I_hat "
               f"{h['aic_gsh_I_hat']:.1f}, mu(I) {h['aic_mu_I']:.1f}"
               if h.get("aic_gsh_I_hat") is not None and h.get("aic_mu_I") is not None else "")
        return claim(MU_CLAIM, UNDECIDED if aic else TOO_LITTLE,
                     (aic or "no fitted steady runs") + "; no predictive comparison",
                     "the fitted steady runs (results.csv beside the material)")
    per = fit_per_phi(train)
    gsh = fit_mu_hat(train, per, absolute_sigma=True)
    mui = fit_mu_I_on_mu_s(train, gsh.report["run_ids"], absolute_sigma=True) \
        if isinstance(gsh, FitResult) else gsh
    if not isinstance(gsh, FitResult) or not isinstance(mui, FitResult):
        bad = gsh if not isinstance(gsh, FitResult) else mui
        return claim(MU_CLAIM, UNDECIDED, f"a law did not fit the fitted runs ({bad})",
                     "steady shear at >= 3 rates at a phi (eq. 27 for I_hat)")
    fit_g = Chi2(gsh.chi2, gsh.n_points - len(gsh.params))
    fit_m = Chi2(mui.chi2, mui.n_points - 3)
    by_aic = aic_prefers(gsh.aic, mui.aic)
    base = (f"both on {MU_QUANTITY}, errors: {NOISE}; on the {gsh.n_points} fitted runs: "
            f"gsh-mu in I_hat {fit_g.text()}, AIC {gsh.aic:.1f}; mu(I) {fit_m.text()}, AIC "
            f"{mui.aic:.1f} (AIC: {dict(model='gsh-mu', peer='mu(I)', tie='no')[by_aic]} "
            "decisive preference)")
    e_p = {r["phi"]: (r["pressure"].params["e_p"], r["pressure"].errors["e_p"]) for r in per
           if isinstance(r["pressure"], FitResult)}
    at = _at_fitted_phi(held, list(e_p))
    g = held[~np.isnan(at)] if len(held) else held
    n_off = len(held) - len(g)
    off = f"; {n_off} held-out run(s) between the fitted phi left out (no e_p there)" \
        if n_off else ""
    if left_out:
        off += f"; {_left_out(left_out)}"
    if not len(g):
        return claim(MU_CLAIM, FAILS if fit_g.fails else UNDECIDED,
                     base + "; no held-out run at a fitted phi" + off,
                     "held-out steady shear runs (held_out = true) at a fitted phi"
                     if not left_out or n_off else _left_out(left_out))
    y, ye, v = (g[c].to_numpy(float) for c in ("mu_s", "mu_s_err", "v_s"))
    phis = at[~np.isnan(at)]
    i_hat = np.array([e_p[phi][0] for phi in phis]) * v**2 / g["P"].to_numpy(float)
    rel = np.array([e_p[phi][1] / e_p[phi][0] for phi in phis])
    cov_rel = shared_within_phi(phis, rel)
    # e_p's error reaches the held-out I_hat as it reached the fitted ones (fit_mu_hat)
    held_g = laws_chi2([(gsh, gsh_mu_of_Ihat, i_hat)], y, mu_hat_covariance(
        i_hat, cov_rel, ye, gsh.params["mu1"], gsh.params["mu2"]))
    held_m = law_chi2(mui, mu_of_I, g["I"].to_numpy(float), y, ye)
    status = mu_status(fit_g, held_g, held_m, by_aic)
    verdict = (f"{base}; predictive on the same {len(g)} held-out run(s) (I = "
               f"{g['I'].min():.2g}-{g['I'].max():.2g}): gsh-mu {held_g.text()}, mu(I) "
               f"{held_m.text()}{off}")
    if status == UNDECIDED:
        verdict += "; the AIC and the held-out runs disagree"
    return claim(MU_CLAIM, status, verdict)


def stress_correlation(table: pd.DataFrame) -> np.ndarray:
    """Per run, the correlation of the DEM errors of P and sigma_s, from the error of their
    ratio: ``var(ln mu_s) = var(ln sigma_s) + var(ln P) - 2 cov``, so ``rho = (r_S^2 + r_P^2 -
    r_mu^2) / (2 r_S r_P)`` with ``r`` the relative errors (clipped to [-1, 1]); 0 where an
    error is missing (and where ``mu_s_err`` was made from the other two as independent,
    :func:`comparisons.columns.check`).

    >>> t = pd.DataFrame({"P": [100.0, 100.0], "P_err": 1.0, "sigma_s": 50.0,
    ...                   "sigma_s_err": 0.5, "mu_s": 0.5, "mu_s_err": [0.005 * 0.2**0.5,
    ...                                                               np.nan]})
    >>> stress_correlation(t).round(6).tolist()
    [0.9, 0.0]
    """
    if not len(table) or "mu_s_err" not in table:
        return np.zeros(len(table))
    r = {c: (table[f"{c}_err"] / table[c].abs()).to_numpy(float) for c in ("P", "sigma_s",
                                                                          "mu_s")}
    with np.errstate(invalid="ignore", divide="ignore"):
        rho = (r["sigma_s"] ** 2 + r["P"] ** 2 - r["mu_s"] ** 2) / (2 * r["sigma_s"] * r["P"])
    return np.where(np.isfinite(rho), np.clip(rho, -1.0, 1.0), 0.0)


def _stress_chi2(fits: tuple, laws: tuple, train: pd.DataFrame, g: pd.DataFrame) -> Chi2 | None:
    """The chi-square of the held-out P and sigma_s of ``g`` against the two fitted laws
    (``fits``: the P and the sigma_s fit of one phi, on ``train``'s runs there), with their
    DEM errors correlated per run (:func:`stress_correlation`) and the two fits' parameters
    correlated through the fitted runs (:func:`~comparisons.claims_stats.
    fit_cross_covariance`); one law alone where the other did not fit; None where neither
    did."""
    v = g["v_s"].to_numpy(float)
    ok = [(f, law, col) for f, law, col in zip(fits, laws, ("P", "sigma_s"), strict=True)
          if isinstance(f, FitResult)]
    if len(ok) < 2:
        return law_chi2(ok[0][0], ok[0][1], v, g[ok[0][2]].to_numpy(float),
                        g[f"{ok[0][2]}_err"].to_numpy(float)) if ok else None
    (fp, lp, _), (fs, ls, _) = ok
    ep, es = g["P_err"].to_numpy(float), g["sigma_s_err"].to_numpy(float)
    n = len(g)
    dem = np.diag(np.concatenate([ep, es]) ** 2)
    dem[:n, n:] = dem[n:, :n] = np.diag(stress_correlation(g) * ep * es)
    cross = fit_cross_covariance(fp, lp, train["P_err"].to_numpy(float), fs, ls,
                                 train["sigma_s_err"].to_numpy(float),
                                 train["v_s"].to_numpy(float), stress_correlation(train))
    param = np.block([[np.asarray(fp.covariance), cross],
                      [cross.T, np.asarray(fs.covariance)]])
    y = np.concatenate([g["P"].to_numpy(float), g["sigma_s"].to_numpy(float)])
    return laws_chi2([(fp, lp, v), (fs, ls, v)], y, dem, param)


def eq27(train: pd.DataFrame | None, held: pd.DataFrame, left_out=()) -> dict[str, str]:
    """eq. 27 (P = P_c + e_p v_s^2, sigma_s = pi_c + e_s v_s^2) against free power laws: by
    AIC per phi on the fitted runs and by the chi-square of held-out runs at a fitted phi
    (another rate), P and sigma_s, both laws with the same (conservative) errors; P and
    sigma_s of a run with their DEM correlation, the P and sigma_s fits with theirs
    (:func:`_stress_chi2`); ``left_out``: the ids of held-out runs given without the errors
    to weigh by (named, not counted)."""
    from .rheology import fit_per_phi, phi_groups

    if train is None or len(train) < 3:
        return claim("eq. 27", TOO_LITTLE, "no fitted steady runs",
                     "steady shear at >= 3 rates at one phi")
    per = fit_per_phi(train)
    if not per:
        return claim("eq. 27", TOO_LITTLE, "no phi with >= 3 runs",
                     "steady shear at >= 3 rates at one phi")
    aic, lost = [], []
    for r in per:
        a, b = r["pressure"], r["pressure_power"]
        if isinstance(a, FitResult) and isinstance(b, FitResult):
            aic.append(f"phi {r['phi']:g}: AIC(P) eq. 27 {a.aic:.1f} vs power {b.aic:.1f}")
            if aic_prefers(a.aic, b.aic) == "peer":
                lost.append(f"{r['phi']:g}")
    at = _at_fitted_phi(held, [r["phi"] for r in per])
    groups = {float(phi): g for phi, g in phi_groups(train)}
    sums = {"eq27": [0.0, 0], "power": [0.0, 0]}
    n, rhos = 0, []
    for r in per:
        g = held[at == r["phi"]] if len(held) else held
        if not len(g):
            continue
        n += len(g)
        rhos += list(stress_correlation(g))
        for key, fits, laws in (("eq27", (r["pressure"], r["shear"]), (eq27_pressure,
                                                                        eq27_shear)),
                                ("power", (r["pressure_power"], r["shear_power"]),
                                 (power_law, power_law))):
            c = _stress_chi2(fits, laws, groups[r["phi"]], g)
            if c is not None:
                sums[key][0] += c.chi2
                sums[key][1] += c.dof
    base = "; ".join(aic) or "no eq.-27 fit converged"
    if lost:  # a free power law decisively better at some phi (AIC_DECISIVE)
        base += f"; the power law is decisively better at phi {', '.join(lost)}"
    if left_out:
        base += f"; {_left_out(left_out)}"
    if not n or not sums["eq27"][1] or not sums["power"][1]:
        return claim("eq. 27", FAILS if lost else UNDECIDED,
                     base + "; no held-out run at a fitted phi",
                     _left_out(left_out) if left_out and not len(held) else
                     "held-out steady runs at a fitted phi and another rate (held_out = "
                     "true)")
    c27, cpow = Chi2(*sums["eq27"]), Chi2(*sums["power"])
    span = f"{min(rhos):.2f}" if max(rhos) - min(rhos) < 0.005 else \
        f"{min(rhos):.2f} to {max(rhos):.2f}"
    corr = (f"their DEM errors correlated by {span} (from the mu_s error)"
            if np.any(np.abs(rhos) > 0.005) else
            "their DEM errors independent (no mu_s error that says otherwise)")
    verdict = (f"{base}; predictive on {n} held-out run(s) at a fitted phi (P and sigma_s = "
               f"|sigma*_ij|, {corr}, the fits' errors propagated): eq. 27 {c27.text()}, "
               f"power law {cpow.text()}")
    # a law with large errors predicts "within errors" cheaply: the status asks whether eq. 27
    # predicts within its own and the DEM's errors; both chi-squares are quoted
    return claim("eq. 27", HOLDS if not c27.fails and not lost else FAILS, verdict)


__all__ = ["MU_QUANTITY", "PHI_MATCH", "eq27", "mu_ihat_vs_mu_i", "mu_status",
           "stress_correlation"]
