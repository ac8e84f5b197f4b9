"""Rheology and Bagnold fits across runs (issue 'fits': mu(I) against GSH's mu(I_hat)).

* ``mu = tau / P`` against ``I``: the mu(I) law and GSH's ``mu1 + c2 I^2`` (eq. gsh-mu at one
  density, see ``models.gsh_mu_of_I``), compared by AIC; the small-I exponent alpha of
  ``mu - mu1 ~ I^alpha`` (GSH: 2, mu(I): 1).
* Per volume fraction: ``T_k = c v_s^n`` (GSH / Bagnold: n = 2) and eq. 27,
  ``P = P_c + e_p v_s^2``.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from .fitting import FitError, FitResult, fit
from .models import gsh_mu_of_I, mu_of_I, power_law, quadratic_offset, small_I_power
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
    """Runs grouped by their (rounded) target volume fraction, or the measured one."""
    return df.groupby(df["phi_target"].fillna(df["phi"]).round(decimals))


def fit_per_phi(df: pd.DataFrame, decimals: int = 2) -> list[dict[str, object]]:
    """Bagnold exponent of T_k and eq. 27 for P, per (rounded) target volume fraction."""
    rows = []
    for phi, g in phi_groups(df, decimals):
        if len(g) < 3:
            continue
        v, tk, tke = g["v_s"].to_numpy(), g["T_k"].to_numpy(), g["T_k_err"].to_numpy()
        row: dict[str, object] = {"phi": float(phi), "n_runs": len(g)}
        try:
            row["bagnold"] = fit(power_law, v, tk, tke, p0=[float(tk.mean() / v.mean()**2), 2.0],
                                 names=["c", "n"], bounds=([0, 0], [np.inf, 6]),
                                 label=f"T_k=c v_s^n, phi={phi:g}", absolute_sigma=False)
        except FitError as exc:
            row["bagnold"] = exc
        try:
            row["pressure"] = fit(quadratic_offset, v, g["P"].to_numpy(), g["P_err"].to_numpy(),
                                  p0=[float(g["P"].min()), 1e-3], names=["P_c", "e_p"],
                                  bounds=([0, 0], [np.inf, np.inf]),
                                  label=f"P=P_c+e_p v_s^2, phi={phi:g}", absolute_sigma=False)
        except FitError as exc:
            row["pressure"] = exc
        rows.append(row)
    return rows
