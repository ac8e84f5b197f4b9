"""Run every fit the tables allow and write the fit tables (CSV, Markdown, LaTeX), the stored
fit reports (JSON), the plots (PNG), ``fits.json`` and ``report.html`` (all of it on one
self-contained page, :mod:`.html_report`).

Tables (each row: value and standard error per parameter, ``n_points``, ``chi2_red``, AIC,
BIC; failed fits keep their row with the error):

* ``fits``: rheology across runs (``mu = tau/P`` against I: mu(I) and GSH in I; the small-I
  exponent; ``mu_s = sigma_s/P`` against I_hat) and per phi (Bagnold ``T_k ~ v_s^n``, eq. 27
  for P and sigma_s against free power laws);
* ``mu_per_phi``: mu1, mu2 per phi (``sigma_s/P`` convention) and the density-independence
  test;
* ``cooling``: the cessation exponent m per run (GSH / Haff: 2);
* ``kinetic_pressure``: ``P / P_KT`` per run;
* ``compaction``: inverse-log and GSH compaction per Gamma;
* ``transients``: eq. 3b-6 per quasi-static run (lambda f, lambda1 f, Delta_c, u_c,
  u_c / Delta_c); the summary adds the goodness of fit (``gof_F``, ``gof_p``:
  :func:`.transients.goodness_of_fit`).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from workbench.core.atomic import atomic_csv, atomic_write

from . import plots
from .columns import check_table, replica_means
from .compaction import PROFILED as COMPACTION_PROFILED
from .compaction import fit_tapping
from .cooling import fit_cessation
from .duplicates import aliases, drop_steady_duplicates
from .exponent_report import cooling_exponents, rheology_exponents, write_rheology
from .fitting import FitResult
from .html_report import write_html
from .kinetic import pressure_ratio
from .rheology import (
    density_independence,
    eq27_summary,
    fit_mu,
    fit_mu_hat,
    fit_mu_I_on_mu_s,
    fit_per_phi,
    phi_groups,
)
from .sections import COMPACTION, COOLING, RHEOLOGY, SECTIONS, TRANSIENTS, Section
from .selection import compare
from .tables import write_table
from .transients import fit_transients, left_out_transients


def _row(r: FitResult | Exception, reports: dict[str, Any], **fixed: Any) -> dict[str, Any]:
    if isinstance(r, FitResult):
        reports[r.model] = r.report
        return {**fixed, **r.row()}
    return {**fixed, "error": str(r)}


def _value(r: Any, name: str, err: bool = False) -> float | None:
    if not isinstance(r, FitResult):
        return None
    return (r.errors if err else r.params)[name]


def _covariance(r: Any) -> dict[str, Any] | None:
    """The covariance of a fit's fitted parameters (``names``: the first of its ``params``,
    in the covariance's order; ``matrix``), for what derives several quantities from one fit
    (the predictive errors of :mod:`comparisons.fitted_inputs`: the 3b-6 fit's ``B``,
    ``Delta_c`` and ``lambda f`` are nearly +-1 correlated)."""
    if not isinstance(r, FitResult) or r.covariance is None:
        return None
    cov = np.asarray(r.covariance, dtype=float)
    if cov.ndim != 2 or not np.all(np.isfinite(cov)):
        return None
    return {"names": list(r.params)[:len(cov)], "matrix": cov.tolist()}


def _preferred(gsh: Any, mu_i: Any) -> str | None:
    ok = {k: v for k, v in (("gsh", gsh), ("mu_I", mu_i)) if isinstance(v, FitResult)}
    return compare(ok)["preferred"] if len(ok) == 2 else next(iter(ok), None)


def _rheology(df: pd.DataFrame, out: Path, reports: dict, summary: dict) -> list[str]:
    mu = fit_mu(df)
    per_phi = fit_per_phi(df)
    mu_hat = fit_mu_hat(df, per_phi)
    # the validated exponents (comparisons.exponents): alpha on a window chosen from the data
    expo = rheology_exponents(df, per_phi)
    rows = [_row(r, reports, fit=name, convention="mu = tau/P") for name, r in
            mu["fits"].items()]
    rows.append(_row(expo.alpha_fit(), reports, fit="small_I_power", convention="mu = tau/P",
                     **expo.alpha_columns()))
    rows.append(_row(mu_hat, reports, fit="gsh_mu_of_Ihat", convention="mu_s = sigma_s/P"))
    mu_i_s = fit_mu_I_on_mu_s(df, mu_hat.report["run_ids"]) if isinstance(mu_hat, FitResult) \
        else mu_hat
    rows.append(_row(mu_i_s, reports, fit="mu_I_on_mu_s", convention="mu_s = sigma_s/P"))
    for row in per_phi:
        for part in ("bagnold", "pressure", "pressure_power", "shear", "shear_power"):
            rows.append(_row(row[part], reports, fit=part, phi=row["phi"],
                             convention="sigma_s = |sigma*|" if "shear" in part else "",
                             **(expo.bagnold_columns(row["phi"]) if part == "bagnold" else {})))
    tables = write_table(rows, out, "fits")
    mu_rows = [{"phi": r["phi"], "n_runs": r["n_runs"], "mu1": r.get("mu1"),
                "mu1_err": r.get("mu1_err"), "mu2": r.get("mu2"), "mu2_err": r.get("mu2_err"),
                "convention": "mu_s = sigma_s/P"} for r in per_phi]
    independence = [density_independence(per_phi, q) for q in ("mu1", "mu2")]
    if mu_rows:
        tables += write_table(mu_rows + [{"phi": "all", **d} for d in independence], out,
                              "mu_per_phi")
    kin = pressure_ratio(df)
    tables += write_table(kin.to_dict("records"), out, "kinetic_pressure")
    m = mu["fits"].get("mu_I")
    summary["rheology"] = {
        "convention": "mu = tau/P",
        "preferred": mu.get("preferred"),
        **expo.alpha_summary(),
        "mu1": _value(m, "mu1"), "mu2": _value(m, "mu2"), "I0": _value(m, "I0"),
        "aic_gsh": mu.get("aic_gsh"), "aic_mu_I": mu.get("aic_mu_I"),
        # parameters that ended on a bound are not determined by the data
        "mu_I_at_bound": m.report["at_bound"] if isinstance(m, FitResult) else None,
        "n_runs": int(len(df)),
        "mu_hat": {"convention": "mu_s = sigma_s/P", "mu1": _value(mu_hat, "mu1"),
                   "mu1_err": _value(mu_hat, "mu1", True), "mu2": _value(mu_hat, "mu2"),
                   "mu2_err": _value(mu_hat, "mu2", True),
                   "aic_gsh_I_hat": mu_hat.aic if isinstance(mu_hat, FitResult) else None,
                   "aic_mu_I": mu_i_s.aic if isinstance(mu_i_s, FitResult) else None,
                   "preferred": _preferred(mu_hat, mu_i_s)},
        "density_independence": independence,
    }
    summary["bagnold"] = expo.bagnold_summary()
    # eq. 27 and GSH's steady T_k per phi, for the fitted material (comparisons.material_fit)
    summary["eq27"] = eq27_summary(per_phi, aliases(summary.get("steady_duplicates") or []))
    summary["kinetic_pressure"] = [
        {"run_id": r["run_id"], "phi": r["phi"], "I": r["I"], "ratio": r["ratio"],
         "ratio_err": r["ratio_err"]} for r in kin.to_dict("records")]
    sel = df.set_index("run_id").loc[mu_hat.report["run_ids"]].reset_index() \
        if isinstance(mu_hat, FitResult) else None
    figures = (plots.mu_vs_I(df, mu, out), plots.mu_vs_Ihat(mu_hat, sel, out, mu_i_s),
               plots.stress_vs_vs2(df, per_phi, out), plots.tk_vs_vs(df, per_phi, out))
    return tables + [p for p in figures if p] + write_rheology(expo, out)


def _cooling(ces: pd.DataFrame, out: Path, reports: dict, summary: dict) -> list[str]:
    rows = fit_cessation(ces)
    checked, local = cooling_exponents(ces, rows, out)  # validated m, local m against t
    table = []
    for r in rows:
        for law, key in (("power", "fit"), ("gsh", "gsh")):
            power = law == "power"
            table.append(_row(r[key], reports, run_id=r["run_id"], phi=r["phi"], law=law,
                              shear_rate_measured=r["shear_rate_measured"],
                              aic_common=r.get(f"aic_{law}"), preferred=r.get("preferred"),
                              z_m_vs_2=r.get("z_m_vs_2") if power else None,
                              verdict=checked[r["run_id"]]["m_verdict"] if power else None))
    summary["cooling"] = [{"run_id": r["run_id"], "phi": r["phi"],
                           # the free law's own goodness of fit (claims.haff reads it)
                           "chi2_power": r["fit"].chi2 if isinstance(r["fit"], FitResult)
                           else None,
                           "dof_power": r["fit"].n_points - len(r["fit"].covariance)
                           if isinstance(r["fit"], FitResult) else None,
                           "shear_rate_measured": r["shear_rate_measured"],
                           "z_m_vs_2": r.get("z_m_vs_2"), **checked[r["run_id"]],
                           "preferred": r.get("preferred"), "aic_power": r.get("aic_power"),
                           "aic_gsh": r.get("aic_gsh"),
                           "tau_gsh": _value(r["gsh"], "tau"),
                           "tau_gsh_err": _value(r["gsh"], "tau", True),
                           "T0_gsh": _value(r["gsh"], "T0"),
                           "T0_gsh_err": _value(r["gsh"], "T0", True)} for r in rows]
    return write_table(table, out, "cooling") + local + \
        [p for p in [plots.cooling(ces, rows, out)] if p]


_TAP = ("phi_cp", "phi_bar", "phi_lp", "phi0", "log10_kappa")


def _compaction(taps: pd.DataFrame, out: Path, reports: dict, summary: dict) -> list[str]:
    rows = fit_tapping(taps)
    table = []
    for r in rows:
        for law in ("inverse_log", "gsh"):
            table.append(_row(r[law], reports, gamma=r["gamma"], law=law,
                              phi_error=r["phi_error"], preferred=r["preferred"]))
    summary["compaction"] = [
        {"gamma": r["gamma"], "preferred": r["preferred"], "delta_aic": r.get("delta"),
         "phi_initial": r["phi_initial"], "phi_final": r["phi_final"],
         "phi_final_err": r["phi_error"],  # one snapshot's noise (fit_tapping's phi_error)
         **{f"aic_{law}": r[law].aic if isinstance(r[law], FitResult) else None
            for law in ("inverse_log", "gsh")},
         **{f"error_{law}": None if isinstance(r[law], FitResult) else str(r[law])
            for law in ("inverse_log", "gsh")},
         **{k: _value(r["gsh"], k) for k in _TAP},
         **{f"{k}_err": _value(r["gsh"], k, True) for k in _TAP},
         "p_over_B0": r["gsh"].report["p_over_B0"] if isinstance(r["gsh"], FitResult) else None,
         # the GSH fit's own goodness of fit (material_rows.usable_taps gates on it)
         "chi2_gsh": r["gsh"].chi2 if isinstance(r["gsh"], FitResult) else None,
         "dof_gsh": (r["gsh"].n_points - len(r["gsh"].covariance))
         if isinstance(r["gsh"], FitResult) else None,
         **{f"{k}_{end}": (r["gsh"].intervals[k][i] if isinstance(r["gsh"], FitResult)
                           and k in r["gsh"].intervals else None)
            for k in COMPACTION_PROFILED for i, end in enumerate(("lo", "hi"))}}
        for r in rows]
    return write_table(table, out, "compaction") + \
        [p for p in [plots.compaction(taps, rows, out)] if p]


def _transients(tr: pd.DataFrame, df: pd.DataFrame | None, out: Path, reports: dict,
                summary: dict) -> list[str]:
    rows = fit_transients(tr, df)
    left_out = left_out_transients(tr, df)
    if left_out:
        summary["transients_left_out"] = left_out
    if not rows:
        return []
    table = [_row(r["fit"], reports, run_id=r["run_id"], phi=r["phi"],
                  shear_rate_measured=r["shear_rate_measured"], strain_scale=r["strain_scale"])
             for r in rows]
    keys = ("lambda_f", "lambda1_f", "Delta_c", "u_c", "strain_ratio", "B")
    summary["transients"] = [
        {"run_id": r["run_id"], "phi": r["phi"], "strain_source": r["strain_source"],
         **{k: _value(r["fit"], k) for k in keys},
         **{f"{k}_err": _value(r["fit"], k, True) for k in keys},
         "covariance": _covariance(r["fit"]),
         "B_over_E": r["fit"].report["B_over_E"] if isinstance(r["fit"], FitResult) else None,
         "B_over_A": r["fit"].report["B_over_A"] if isinstance(r["fit"], FitResult) else None,
         # the residuals against the fit's noise model (transients.goodness_of_fit): F per
         # series (P, sigma_s), its p-value (None where the tail noise is so correlated that
         # too few effective degrees of freedom are left: undecidable says so)
         **{f"gof_{k}": (r["fit"].report["gof"][k] if isinstance(r["fit"], FitResult)
                         and "gof" in r["fit"].report else None)
            for k in ("F", "p", "tail_correlation", "undecidable", "test")},
         **{f"{k}_{end}": (r["fit"].intervals[k][i] if isinstance(r["fit"], FitResult)
                           and k in r["fit"].intervals else None)
            for k in ("B", "Delta_c") for i, end in enumerate(("lo", "hi"))}}
        for r in rows]
    return write_table(table, out, "transients") + \
        [p for p in [plots.transients(tr, rows, out)] if p]


def _rheology_section(t: dict[str, pd.DataFrame], out: Path, reports: dict,
                      summary: dict) -> list[str]:
    # seeded replicas enter the fits as one point each, with the replicas' spread as error
    df, summary["replica_groups_averaged"] = replica_means(t["results"])
    return _rheology(df, out, reports, summary)


def _transients_section(t: dict[str, pd.DataFrame], out: Path, reports: dict,
                        summary: dict) -> list[str]:
    return _transients(t["transients"], t.get("results"), out, reports, summary)


def _cooling_section(t: dict[str, pd.DataFrame], out: Path, reports: dict,
                     summary: dict) -> list[str]:
    return _cooling(t["cessation"], out, reports, summary)


def _compaction_section(t: dict[str, pd.DataFrame], out: Path, reports: dict,
                        summary: dict) -> list[str]:
    return _compaction(t["tapping"], out, reports, summary)


def run_fits(tables: dict[str, pd.DataFrame | None], out: str | Path,
             sections: tuple[Section, ...] = SECTIONS) -> dict[str, Any]:
    """Every section whose tables are given; returns the JSON summary (see ``workbench
    fit``). Every table is checked first (:func:`comparisons.columns.check_table`): a missing
    column is one :class:`~comparisons.columns.TableError` naming them all."""
    out = Path(out)
    tables = {k: check_table(k, v) for k, v in tables.items() if v is not None}
    out.mkdir(parents=True, exist_ok=True)
    reports: dict[str, Any] = {}
    summary: dict[str, Any] = {"rheology": None, "bagnold": []}
    files: list[str] = []
    if "results" in tables:   # every run given (predictions mark these as fitted)
        atomic_csv(tables["results"], out / "results.csv")
    # one steady state enters once (a cessation run and the grid run of its scene otherwise)
    tables, summary["steady_duplicates"] = drop_steady_duplicates(tables)
    for section in sections:
        if all(k in tables for k in section.needs):
            files += section.run(tables, out, reports, summary)
    atomic_write(out / "fit_reports.json", json.dumps(reports, indent=2, default=str) + "\n")
    summary["tables"] = [f for f in files if not f.endswith(".png")] + \
        [str(out / "fit_reports.json")]
    summary["plots"] = [f for f in files if f.endswith(".png")]
    # the same tables, plots and headline numbers as one self-contained page
    summary["html"] = str(write_html(out, summary, files))
    atomic_write(out / "fits.json", json.dumps(summary, indent=2, default=float) + "\n")
    return summary


__all__ = ["COMPACTION", "COOLING", "RHEOLOGY", "SECTIONS", "TRANSIENTS", "Section",
           "run_fits", "phi_groups"]
