"""Rheology and Bagnold fits across runs (issue 'fits': mu(I) against GSH's mu(I_hat)).

* ``mu = tau / P`` against ``I``: the mu(I) law and GSH's ``mu1 + c2 I^2`` (eq. gsh-mu at one
  density, see ``gsh_laws.gsh_mu_of_I``), compared by AIC; the small-I exponent alpha of
  ``mu - mu1 ~ I^alpha`` (GSH: 2, mu(I): 1).
* Per volume fraction: ``T_k = c v_s^n`` (GSH / Bagnold: n = 2) and eq. 27 for ``P`` and
  ``sigma_s`` against free power laws; ``mu1``, ``mu2`` per phi and whether they depend on
  the density; GSH's ``mu_s(I_hat)`` across all runs.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from .fitting import FitError, FitResult, fit
from .gsh_laws import eq27_pressure, eq27_shear, gsh_mu_of_I, gsh_mu_of_Ihat, gsh_T_k
from .models import mu_of_I, power_law, small_I_power
from .selection import compare


def fit_mu(df: pd.DataFrame) -> dict[str, object]:
    x, y, e = df["I"].to_numpy(), df["mu"].to_numpy(), df["mu_err"].to_numpy()
    fits: dict[str, FitResult] = {}
    for name, model, p0, names, bounds in (
            ("mu_I", mu_of_I, [float(y.min()), float(y.max()) + 0.1, float(np.median(x))],
             ["mu1", "mu2", "I0"], ([0, 0, 1e-8], [3, 5, 100])),
            ("gsh", gsh_mu_of_I, [float(y.min()), 1.0], ["mu1", "c2"], ([0, 0], [3, 1e6]))):
        try:
            fits[name] = fit(model, x, y, e, p0=p0, names=names, bounds=bounds, label=name,
                             absolute_sigma=False)
        except FitError as exc:
            fits[name] = exc  # type: ignore[assignment]
    ok = {k: v for k, v in fits.items() if isinstance(v, FitResult)}
    out: dict[str, object] = {"fits": fits, "convention": "mu = tau/P"}
    out.update(compare(ok) if len(ok) == 2 else {"preferred": next(iter(ok), None)})
    for name, r in ok.items():  # the AIC of a law that fitted, even when the other did not
        out.setdefault(f"aic_{name}", r.aic)
    small = x < max(np.quantile(x, 0.6), x.min() * 1.0001)
    try:
        out["alpha_fit"] = fit(small_I_power, x[small], y[small], e[small],
                               p0=[float(y.min()) * 0.9, 1.0, 1.5], names=["mu1", "c", "alpha"],
                               bounds=([0, 0, 0.1], [3, 1e6, 5]), label="small_I_power",
                               absolute_sigma=False)
    except FitError as exc:
        out["alpha_fit"] = exc
    return out


def phi_groups(df: pd.DataFrame, decimals: int = 2):
    """Runs grouped by their (rounded) target volume fraction, or the measured one. The key
    labels the group; where the density itself matters (the fitted material's gauge), use
    the group's measured ``phi`` (``phi_measured`` of :func:`fit_per_phi`): a DEM slab's
    measured phi differs from the prepared target (by 0.006 and more between walls)."""
    return df.groupby(_phi_key(df, decimals))


def _phi_key(df: pd.DataFrame, decimals: int) -> pd.Series:
    """The target volume fraction where a run has one, else the measured one, rounded."""
    target = df["phi_target"] if "phi_target" in df else pd.Series(np.nan, index=df.index)
    return target.fillna(df["phi"]).round(decimals)


def _fit_or_error(*args, **kwargs):
    try:
        return fit(*args, **kwargs)
    except FitError as exc:
        return exc


def fit_per_phi(df: pd.DataFrame, decimals: int = 2) -> list[dict[str, object]]:
    """Per (rounded) target volume fraction with at least 3 runs (``phi``: the group's key;
    ``phi_measured``: the mean measured ``phi`` of its runs, ``phi_min``/``phi_max`` their
    range; ``run_ids``: its runs, as the table names them):

    * ``bagnold``: ``T_k = c v_s^n`` (GSH / Bagnold: n = 2), and ``T_k_gsh``: GSH's own
      ``T_k = c_T v_s^2`` (:func:`.gsh_laws.gsh_T_k`, ``c_T = eta1 / (3 R_T rho)``);
    * ``pressure`` / ``shear``: eq. 27, ``P = P_c + e_p v_s^2`` and ``sigma_s = pi_c + e_s v_s^2``,
      each against a free power law ``c v_s^n`` (``pressure_power`` / ``shear_power``);
    * ``mu1 = pi_c / P_c`` and ``mu2 = e_s / e_p`` (in the ``sigma_s / P`` convention of
      gsh-mu), errors propagated from the two fits as independent.
    """
    rows = []
    for phi, g in phi_groups(df, decimals):
        if len(g) < 3:
            continue
        v = g["v_s"].to_numpy()
        row: dict[str, object] = {"phi": float(phi), "n_runs": len(g),
                                  "phi_measured": float(g["phi"].mean()),
                                  "phi_min": float(g["phi"].min()),
                                  "phi_max": float(g["phi"].max()),
                                  "run_ids": [str(r) for r in g["run_id"]]}
        tk, tke = g["T_k"].to_numpy(), g["T_k_err"].to_numpy()
        row["bagnold"] = _fit_or_error(power_law, v, tk, tke,
                                       p0=[float(tk.mean() / v.mean()**2), 2.0],
                                       names=["c", "n"], bounds=([0, 0], [np.inf, 6]),
                                       label=f"T_k=c v_s^n, phi={phi:g}",
                                       absolute_sigma="conservative")
        row["T_k_gsh"] = _fit_or_error(gsh_T_k, v, tk, tke, p0=[float(np.median(tk / v**2))],
                                       names=["c_T"], bounds=([0], [np.inf]),
                                       label=f"T_k=c_T v_s^2, phi={phi:g}",
                                       absolute_sigma="conservative")
        for key, col, names, law in (("pressure", "P", ["P_c", "e_p"], eq27_pressure),
                                     ("shear", "sigma_s", ["pi_c", "e_s"], eq27_shear)):
            y, ye = g[col].to_numpy(), g[f"{col}_err"].to_numpy()
            sym = "P" if col == "P" else "sigma_s"
            row[key] = _fit_or_error(law, v, y, ye, p0=[float(y.min()), 1e-3],
                                     names=names, bounds=([0, 0], [np.inf, np.inf]),
                                     label=f"{sym}={names[0]}+{names[1]} v_s^2, phi={phi:g}",
                                     absolute_sigma="conservative")
            row[f"{key}_power"] = _fit_or_error(
                power_law, v, y, ye, p0=[float(y.mean() / v.mean()), 1.0], names=["c", "n"],
                bounds=([0, 0], [np.inf, 6]), label=f"{sym}=c v_s^n, phi={phi:g}",
                absolute_sigma="conservative")
        p, sh = row["pressure"], row["shear"]
        if isinstance(p, FitResult) and isinstance(sh, FitResult):
            for name, num, den in (("mu1", "pi_c", "P_c"), ("mu2", "e_s", "e_p")):
                a, b = sh.params[num], p.params[den]
                val = a / b if b > 0 else np.nan
                rel = np.hypot(sh.errors[num] / a if a > 0 else np.inf,
                               p.errors[den] / b if b > 0 else np.inf)
                row[name], row[f"{name}_err"] = val, val * rel if np.isfinite(val) else np.nan
        rows.append(row)
    return rows


_EQ27 = (("pressure", "P_c"), ("pressure", "e_p"), ("shear", "pi_c"), ("shear", "e_s"),
         ("T_k_gsh", "c_T"))


def eq27_summary(per_phi: list[dict[str, object]],
                 aliases: dict[str, list[str]] | None = None) -> list[dict[str, object]]:
    """The fit summary's ``eq27`` rows (read by :mod:`comparisons.material_fit`), one per
    group of :func:`fit_per_phi`: ``phi``, the *measured* mean packing fraction of its runs
    (the gauge compares measured densities), ``phi_target`` (the group's key: the target,
    rounded), ``phi_min``/``phi_max``, ``run_ids`` (its runs, then those whose steady state
    one of them stands for: ``aliases``, :func:`comparisons.duplicates.aliases`), ``n_runs``
    and each eq.-27 coefficient with its error (None where its fit failed)."""
    aliases = aliases or {}
    def value(fit, name: str, err: bool = False) -> float | None:
        return (fit.errors if err else fit.params)[name] if isinstance(fit, FitResult) \
            else None

    return [{"phi": row["phi_measured"], "phi_target": row["phi"], "phi_min": row["phi_min"],
             "phi_max": row["phi_max"],
             "run_ids": list(row["run_ids"]) + [a for r in row["run_ids"]
                                                for part in str(r).split("+")
                                                for a in aliases.get(part, [])],
             "n_runs": row["n_runs"],
             **{k: value(row[fit], k) for fit, k in _EQ27},
             **{f"{k}_err": value(row[fit], k, True) for fit, k in _EQ27},
             # each law's own goodness of fit (the b(rho) shape is taken only where both
             # the pressure and GSH's T_k = c_T v_s^2 describe their data)
             **{f"{what}_{fit}": (row[fit].chi2 if what == "chi2" else
                                  row[fit].n_points - len(row[fit].covariance))
                if isinstance(row[fit], FitResult) else None
                for fit in ("pressure", "T_k_gsh") for what in ("chi2", "dof")},
             "units": "P_c, pi_c in Pa; e_p, e_s in Pa s^2; c_T dimensionless (T_k = c_T v_s^2 "
                      "in m^2/s^2, v_s = |v*_ij| in 1/s); pi_c, e_s for sigma_s = |sigma*_ij|"}
            for row in per_phi]


def density_independence(per_phi: list[dict[str, object]], name: str) -> dict[str, object]:
    """Is ``name`` (mu1 or mu2) the same at every phi? Weighted mean, chi-square of constancy
    and its p-value (independent at the 5 % level when p > 0.05)."""
    from scipy.stats import chi2 as chi2_dist

    vals = [(r[name], r[f"{name}_err"]) for r in per_phi
            if np.isfinite(r.get(name, np.nan)) and np.isfinite(r.get(f"{name}_err", np.nan))
            and r[f"{name}_err"] > 0]
    if len(vals) < 2:
        return {"quantity": name, "n_phi": len(vals), "mean": None, "mean_err": None,
                "chi2": None, "p_value": None, "independent": None}
    x, e = np.array(vals).T
    w = 1 / e**2
    mean = float(np.sum(w * x) / np.sum(w))
    chi2 = float(np.sum(w * (x - mean) ** 2))
    p = float(chi2_dist.sf(chi2, len(x) - 1))
    return {"quantity": name, "n_phi": len(x), "mean": mean,
            "mean_err": float(np.sqrt(1 / np.sum(w))), "chi2": chi2, "p_value": p,
            "independent": p > 0.05}


def i_hat_of_runs(df: pd.DataFrame, per_phi: list[dict[str, object]], decimals: int = 2
                  ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(selected, I_hat, cov_rel)`` of the runs at a phi with an eq.-27 pressure fit:
    ``I_hat = e_p(phi) v_s^2 / P`` and the covariance of ``ln I_hat`` that ``e_p``'s fitted
    error carries, ``var(e_p)/e_p^2`` shared by every run of that phi (the DEM errors of
    ``v_s`` and ``P`` are left out: 0.1-1 % against e_p's ~5-10 %)."""
    e_p = {r["phi"]: (r["pressure"].params["e_p"], r["pressure"].errors["e_p"])
           for r in per_phi if isinstance(r["pressure"], FitResult)}
    key = _phi_key(df, decimals)
    sel = key.isin(list(e_p)).to_numpy()
    keys = key[sel].to_numpy()
    g = df[sel]
    ep = np.array([e_p[k][0] for k in keys])
    rel = np.array([e_p[k][1] / e_p[k][0] if e_p[k][0] > 0 else np.inf for k in keys])
    i_hat = ep * g["v_s"].to_numpy(float) ** 2 / g["P"].to_numpy(float)
    return sel, i_hat, shared_within_phi(keys, rel)


def shared_within_phi(keys: np.ndarray, rel: np.ndarray) -> np.ndarray:
    """The covariance of an error ``rel`` that one fit per phi gives all its runs alike:
    ``rel_i rel_j`` where runs i and j share a phi key, else 0.

    >>> shared_within_phi(np.array([0.6, 0.6, 0.62]), np.array([0.1, 0.1, 0.2])).round(6).tolist()
    [[0.01, 0.01, 0.0], [0.01, 0.01, 0.0], [0.0, 0.0, 0.04]]
    """
    return np.where(keys[:, None] == keys[None, :], np.outer(rel, rel), 0.0)


def mu_hat_covariance(i_hat: np.ndarray, cov_rel: np.ndarray, mu_err: np.ndarray,
                      mu1: float, mu2: float) -> np.ndarray:
    """The covariance of ``mu_s`` about gsh-mu: the DEM errors plus ``I_hat``'s through the
    law's slope, ``C = diag(mu_err^2) + (mu2 - mu1)^2 I_i I_j cov_rel_ij`` (the effective
    variance of errors in x, correlated within a phi because one e_p serves all its runs).

    >>> c = mu_hat_covariance(np.array([0.1, 0.2]), np.full((2, 2), 0.01),
    ...                       np.array([0.01, 0.01]), 0.4, 0.9)
    >>> c.round(6).tolist()   # 0.5^2 * 0.1 * 0.2 * 0.01 = 5e-5 off the diagonal
    [[0.000125, 5e-05], [5e-05, 0.0002]]
    """
    return np.diag(mu_err**2) + (mu2 - mu1) ** 2 * np.outer(i_hat, i_hat) * cov_rel


def fit_mu_hat(df: pd.DataFrame, per_phi: list[dict[str, object]],
               decimals: int = 2, absolute_sigma: bool = False) -> FitResult | FitError:
    """eq. gsh-mu across all runs: ``mu_s = sigma_s / P = mu1 + (mu2 - mu1) I_hat`` with
    ``I_hat = e_p(phi) v_s^2 / P`` from each phi's eq.-27 fit (runs at a phi without one are
    left out). ``absolute_sigma``: trust ``mu_s_err`` as given (else the covariance is scaled
    by the reduced chi-square; the values and the AIC are the same).

    ``I_hat`` is not exact: e_p is fitted (5-10 % errors in the demo), one value for all the
    runs of a phi. Treating it as exact made the goodness of fit fail on data that obey
    gsh-mu exactly (11 of 20 synthetic sweeps of a density-independent material, review of
    2026-12-24), so the fit is generalised least squares on :func:`mu_hat_covariance`,
    iterated on the law's slope (3 passes; the slope settles in 2)."""
    sel, i_hat, cov_rel = i_hat_of_runs(df, per_phi, decimals)
    if sel.sum() < 3:
        return FitError(f"mu(I_hat): {int(sel.sum())} runs with an e_p fit; need 3")
    g = df[sel]
    y = g["mu_s"].to_numpy()
    ye = g["mu_s_err"].to_numpy() if "mu_s_err" in g else g["mu_err"].to_numpy() * np.sqrt(2)
    if not np.all(np.isfinite(cov_rel)):
        return FitError("mu(I_hat): an e_p fit of zero or undefined value")
    p0 = [float(y.min()), float(y.max())]
    r = _fit_or_error(gsh_mu_of_Ihat, i_hat, y, ye, p0=p0, names=["mu1", "mu2"],
                      bounds=([0, 0], [5, 10]), absolute_sigma=absolute_sigma,
                      label="mu_s=mu1+(mu2-mu1) I_hat")
    for _ in range(3):
        if not isinstance(r, FitResult):
            break
        cov = mu_hat_covariance(i_hat, cov_rel, ye, r.params["mu1"], r.params["mu2"])
        r = _fit_or_error(gsh_mu_of_Ihat, i_hat, y, ye, p0=list(r.params.values()),
                          names=["mu1", "mu2"], bounds=([0, 0], [5, 10]),
                          absolute_sigma=absolute_sigma, label="mu_s=mu1+(mu2-mu1) I_hat",
                          ycov=cov)
    if isinstance(r, FitResult):
        r.report["I_hat"] = i_hat.tolist()
        r.report["I_hat_rel_cov"] = cov_rel.tolist()
        r.report["convention"] = "mu_s = sigma_s/P"
        r.report["errors"] = "mu_s_err and e_p's error through I_hat (generalised least squares)"
        r.report["run_ids"] = g["run_id"].tolist()
    return r


def fit_mu_I_on_mu_s(df: pd.DataFrame, run_ids: list[str],
                     absolute_sigma: bool = False) -> FitResult | FitError:
    """The mu(I) law on the same runs and the same column (``mu_s = sigma_s / P``) as the
    gsh-mu fit in I_hat, so that the two can be compared by AIC (``absolute_sigma`` as
    :func:`fit_mu_hat`'s)."""
    g = df[df["run_id"].isin(run_ids)]
    x, y = g["I"].to_numpy(), g["mu_s"].to_numpy()
    return _fit_or_error(mu_of_I, x, y, g["mu_s_err"].to_numpy(),
                         p0=[float(y.min()), float(y.max()) + 0.1, float(np.median(x))],
                         names=["mu1", "mu2", "I0"], bounds=([0, 0, 1e-8], [3, 5, 100]),
                         absolute_sigma=absolute_sigma, label="mu_s=mu(I)")
