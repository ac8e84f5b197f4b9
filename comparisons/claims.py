"""One verdict per claim of the paper, with the numbers behind it: from the fit summary of
the runs the material was fitted on (:func:`comparisons.report.run_fits`), refits of the
fitted results table where a law must predict, and the predictions of the held-out runs
(:mod:`comparisons.predict`). A claim with too little data says so and names the runs that
are missing.

Each verdict is ``{"claim", "status", "verdict", "missing"}``; ``status`` is ``holds``,
``fails``, ``undecided`` or ``too little data``. Numbers are SI; ``mu = tau/P`` and
``mu_s = sigma_s/P`` are named where used.

>>> v = verdicts(None, None, [], None)
>>> [x["status"] for x in v][:2], v[0]["missing"][:30]
(['too little data', 'too little data'], 'steady shear at >= 3 rates at ')
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pandas as pd

from .fitting import FitResult, propagate
from .gsh_laws import eq27_pressure, eq27_shear, gsh_mu_of_I
from .models import mu_of_I, power_law
from .predict_eval import PREDICTED, Prediction

HOLDS, FAILS, UNDECIDED, TOO_LITTLE = "holds", "fails", "undecided", "too little data"
#: a held-out quantity with |z| above this is a failed prediction
Z_FAIL = 3.0
#: a held-out run is at a fitted volume fraction when its phi is this close to the group's
PHI_MATCH = 2e-3
#: an AIC difference beyond this is decisive (Burnham & Anderson: essentially no support for
#: the worse law); below it the two laws tie
AIC_DECISIVE = 10.0


def _aic_prefers(aic_model: float, aic_peer: float) -> str:
    """``"model"``, ``"peer"`` or ``"tie"`` by :data:`AIC_DECISIVE`.

    >>> _aic_prefers(47.6, 15.8), _aic_prefers(4.5, 127.7), _aic_prefers(14.5, 15.3)
    ('peer', 'model', 'tie')
    """
    d = aic_model - aic_peer
    return "peer" if d > AIC_DECISIVE else ("model" if d < -AIC_DECISIVE else "tie")


def _pm(v: float | None, e: float | None, d: int = 3) -> str:
    if v is None or not np.isfinite(v):
        return "-"
    return f"{v:.{d}g} +- {e:.2g}" if e is not None and np.isfinite(e) else f"{v:.{d}g}"


def _held(preds: list[Prediction], quantity: str, protocol: str | None = None
          ) -> list[Prediction]:
    return [p for p in preds if p.quantity == quantity and not p.info.get("in_fit")
            and (protocol is None or p.protocol.startswith(protocol))]


def _zsummary(ps: list[Prediction]) -> tuple[str, float | None]:
    """``'z = ... (run ...)'`` over predicted rows and the largest |z| (series: their rms)."""
    ok = [p for p in ps if p.status == PREDICTED]
    if not ok:
        return "", None
    zs = [float(np.sqrt(np.mean(p.z**2))) if p.is_series else float(p.z[0]) for p in ok]
    key = "z_rms" if ok[0].is_series else "z"
    text = ", ".join(f"{z:+.2f} ({p.run_id})" for z, p in zip(zs, ok, strict=True))
    return f"{key} = {text}", max(abs(z) for z in zs)


def _claim(name: str, status: str, verdict: str, missing: str = "") -> dict[str, str]:
    return {"claim": name, "status": status, "verdict": verdict, "missing": missing}


def _not_predicted(ps: list[Prediction]) -> str:
    bad = [p for p in ps if p.status != PREDICTED]
    if not bad:
        return ""
    return f"; not predicted for {len(bad)} held-out run(s) ({bad[0].reason[:160]})"


def tk_tg2(summary: dict | None, preds: list[Prediction]) -> dict[str, str]:
    """T_k ~ T_g^2: the Bagnold exponent n per phi (T_k = c v_s^n, validated estimator), one
    prefactor across phi (GSH with constant eta1, R_T: c_T = eta1/(3 R_T rho), so c_T phi is
    one number), and the held-out runs' T_k."""
    bag = [b for b in (summary or {}).get("bagnold") or [] if b.get("n_estimate") is not None]
    held = _held(preds, "T_k", "steady")
    ztext, zmax = _zsummary(held)
    if not bag:
        return _claim("T_k ~ T_g^2", TOO_LITTLE, "no exponent: " + (ztext or "no data"),
                      "steady shear at >= 3 rates at one phi")
    parts, off = [], 0
    for b in bag:
        n, e = b.get("n"), b.get("n_err")
        if n is None:
            parts.append(f"phi {b['phi']:g}: {b.get('n_verdict')}")
            continue
        off += abs(n - 2) > 2 * e
        parts.append(f"phi {b['phi']:g}: n = {_pm(n, e)}")
    rows = [r for r in (summary or {}).get("eq27") or [] if r.get("c_T") and r.get("c_T_err")]
    pref = ""
    if len(rows) >= 2:
        x = np.array([r["c_T"] * r["phi"] for r in rows])
        e = np.array([r["c_T_err"] * r["phi"] for r in rows])
        w = 1 / e**2
        mean = float(np.sum(w * x) / np.sum(w))
        chi2 = float(np.sum(w * (x - mean) ** 2))
        from scipy.stats import chi2 as dist

        p = float(dist.sf(chi2, len(x) - 1))
        pref = (f"; one prefactor c_T phi = eta1/(3 R_T rho_p) across {len(x)} phi: chi2 = "
                f"{chi2:.3g}, p = {p:.2g} ({'holds' if p > 0.05 else 'fails'} at 5 %)")
    known = [b for b in bag if b.get("n") is not None]
    status = FAILS if off or (zmax is not None and zmax > Z_FAIL) else (
        HOLDS if known else UNDECIDED)
    verdict = (f"{'; '.join(parts)} ({off} of {len(known)} validated n more than 2 sigma from "
               f"2){pref}; held-out T_k = b T_g^2/3 from the material: "
               f"{ztext or 'no held-out steady run'}{_not_predicted(held)}")
    return _claim("T_k ~ T_g^2", status, verdict,
                  "" if held else "held-out steady shear runs (held_out = true)")


def _law_z(fitres: Any, func, x: np.ndarray, y: np.ndarray, ye: np.ndarray) -> np.ndarray:
    names = list(fitres.params)
    vals = [fitres.params[n] for n in names]
    pred = func(x, *vals)
    err = np.array([propagate(lambda *p, xi=xi: float(func(np.array([xi]), *p)[0]), fitres,
                              names) for xi in x])
    return (y - pred) / np.hypot(ye, err)


def _held_steady(preds: list[Prediction], held_table: pd.DataFrame | None) -> pd.DataFrame:
    if held_table is None or not len(held_table):
        return pd.DataFrame()
    ids = {p.run_id for p in preds if not p.info.get("in_fit") and p.protocol.startswith(
        "steady")}
    return held_table[held_table["run_id"].astype(str).isin(ids)]


def _mu_status(chi_gsh: float, chi_mu_i: float, by_aic: str) -> str:
    """The status of gsh-mu against mu(I) from the held-out mean z^2 of each law and the AIC's
    preference on the fitted runs (:func:`_aic_prefers`, GSH the model): GSH must predict
    within errors; where the AIC decisively prefers mu(I), mu(I) predicting better too is a
    failure, GSH predicting better a disagreement (undecided).

    >>> [_mu_status(*a) for a in ((12.0, 1.0, "tie"), (1.0, 0.5, "peer"), (1.0, 3.0, "peer"),
    ...                            (2.0, 1.0, "tie"), (2.0, 1.0, "model"))]
    ['fails', 'fails', 'undecided', 'holds', 'holds']
    """
    if chi_gsh > Z_FAIL**2:
        return FAILS
    if by_aic == "peer":
        return FAILS if chi_mu_i <= chi_gsh else UNDECIDED
    return HOLDS


def mu_ihat_vs_mu_i(summary: dict | None, train: pd.DataFrame | None,
                    held: pd.DataFrame) -> dict[str, str]:
    """gsh-mu against mu(I): by AIC on the fitted runs (mu_s = sigma_s/P against I_hat and I)
    and by predictive error on the held-out runs (mu = tau/P against I: GSH in I,
    mu1 + c2 I^2, and mu(I), both fitted on the fitted runs)."""
    from .rheology import fit_mu

    h = ((summary or {}).get("rheology") or {}).get("mu_hat") or {}
    aic = ""
    if h.get("aic_gsh_I_hat") is not None and h.get("aic_mu_I") is not None:
        aic = (f"AIC on the fitted runs (mu_s = sigma_s/P): gsh-mu in I_hat "
               f"{h['aic_gsh_I_hat']:.1f}, mu(I) {h['aic_mu_I']:.1f} (preferred "
               f"{h.get('preferred')})")
    if train is None or len(train) < 4 or not len(held):
        return _claim("mu(I_hat) vs mu(I)", TOO_LITTLE if not aic else UNDECIDED,
                      (aic or "no AIC") + "; no predictive comparison",
                      "held-out steady shear runs (held_out = true) inside the fitted I range"
                      if not len(held) else "fitted steady runs")
    fits = fit_mu(train)["fits"]
    x, y, ye = (held[c].to_numpy(float) for c in ("I", "mu", "mu_err"))
    out = []
    chi = {}
    for name, func in (("mu_I", mu_of_I), ("gsh", gsh_mu_of_I)):
        r = fits.get(name)
        if isinstance(r, FitResult):
            z = _law_z(r, func, x, y, ye)
            chi[name] = float(np.mean(z**2))
            out.append(f"{'mu(I)' if name == 'mu_I' else 'GSH mu1 + c2 I^2'}: mean z^2 = "
                       f"{chi[name]:.3g}")
    if len(chi) < 2:
        return _claim("mu(I_hat) vs mu(I)", UNDECIDED, aic + "; a law did not fit", "")
    better = min(chi, key=chi.get)
    verdict = (f"{aic}; predictive on {len(held)} held-out run(s) (mu = tau/P vs I, I = "
               f"{x.min():.2g}-{x.max():.2g}): {', '.join(out)}: "
               f"{'mu(I)' if better == 'mu_I' else 'GSH'} has the smaller mean z^2")
    # GSH must predict within errors; when the AIC on the fitted runs decisively prefers mu(I)
    # and the held-out runs favour GSH (or the reverse), the two criteria disagree: undecided
    by_aic = _aic_prefers(h["aic_gsh_I_hat"], h["aic_mu_I"]) if aic else "tie"
    status = _mu_status(chi["gsh"], chi["mu_I"], by_aic)
    return _claim("mu(I_hat) vs mu(I)", status, verdict + (
        "; the AIC and the held-out runs disagree" if status == UNDECIDED else ""))


def density_independent(summary: dict | None) -> dict[str, str]:
    """mu1 = pi_c/P_c and mu2 = e_s/e_p (mu_s = sigma_s/P) the same at every phi (chi-square
    of constancy over the per-phi eq.-27 fits)."""
    di = ((summary or {}).get("rheology") or {}).get("density_independence") or []
    ok = [d for d in di if d.get("p_value") is not None]
    if not ok:
        return _claim("density-independent mu1, mu2", TOO_LITTLE, "fewer than 2 phi with "
                      "eq.-27 fits", "steady shear at >= 3 rates at >= 2 volume fractions")
    parts = [f"{d['quantity']} = {_pm(d['mean'], d['mean_err'])} over {d['n_phi']} phi, "
             f"chi2 p = {d['p_value']:.2g}" for d in ok]
    status = HOLDS if all(d["independent"] for d in ok) else FAILS
    return _claim("density-independent mu1, mu2", status, "; ".join(parts) +
                  " (sigma_s/P convention)")


def eq27(train: pd.DataFrame | None, held: pd.DataFrame) -> dict[str, str]:
    """eq. 27 (P = P_c + e_p v_s^2, sigma_s = pi_c + e_s v_s^2) against free power laws: by
    AIC per phi on the fitted runs and by predictive error on held-out runs at a fitted phi
    (another rate)."""
    from .rheology import _phi_key, fit_per_phi

    if train is None or len(train) < 3:
        return _claim("eq. 27", TOO_LITTLE, "no fitted steady runs",
                      "steady shear at >= 3 rates at one phi")
    per = fit_per_phi(train)
    if not per:
        return _claim("eq. 27", TOO_LITTLE, "no phi with >= 3 runs",
                      "steady shear at >= 3 rates at one phi")
    aic, lost = [], []
    for r in per:
        a, b = r["pressure"], r["pressure_power"]
        if isinstance(a, FitResult) and isinstance(b, FitResult):
            aic.append(f"phi {r['phi']:g}: AIC(P) eq. 27 {a.aic:.1f} vs power {b.aic:.1f}")
            if _aic_prefers(a.aic, b.aic) == "peer":
                lost.append(f"{r['phi']:g}")
    # a held-out run belongs to a fitted phi when its target (else measured) phi is within
    # PHI_MATCH of the group's: another rate at that phi, not a phi between the fitted ones
    keys = _phi_key(held, 6) if len(held) else pd.Series(dtype=float)
    chi: dict[str, list[float]] = {"eq27": [], "power": []}
    n = 0
    for r in per:
        g = held[(keys - r["phi"]).abs() < PHI_MATCH] if len(held) else held
        if not len(g):
            continue
        n += len(g)
        v = g["v_s"].to_numpy(float)
        for col, law, fit27, fitp in (("P", eq27_pressure, "pressure", "pressure_power"),
                                      ("sigma_s", eq27_shear, "shear", "shear_power")):
            y, ye = g[col].to_numpy(float), g[f"{col}_err"].to_numpy(float)
            for key, res, func in (("eq27", r[fit27], law), ("power", r[fitp], power_law)):
                if isinstance(res, FitResult):
                    chi[key] += list(_law_z(res, func, v, y, ye) ** 2)
    base = "; ".join(aic) or "no eq.-27 fit converged"
    if lost:  # a free power law decisively better at some phi (AIC_DECISIVE)
        base += f"; the power law is decisively better at phi {', '.join(lost)}"
    if not n or not chi["eq27"] or not chi["power"]:
        return _claim("eq. 27", FAILS if lost else UNDECIDED,
                      base + "; no held-out run at a fitted phi",
                      "held-out steady runs at a fitted phi and another rate (held_out = "
                      "true)")
    m27, mpow = float(np.mean(chi["eq27"])), float(np.mean(chi["power"]))
    verdict = (f"{base}; predictive on {n} held-out run(s) at a fitted phi (P and sigma_s = "
               f"|sigma*_ij|): mean z^2 eq. 27 {m27:.3g}, power law {mpow:.3g}")
    # a law with large errors predicts "within errors" cheaply: the status asks whether eq. 27
    # predicts within its own and the DEM's errors; both mean z^2 are quoted
    return _claim("eq. 27", HOLDS if m27 <= Z_FAIL**2 and not lost else FAILS, verdict)


def approach_3b6(summary: dict | None, fm: Any, preds: list[Prediction]) -> dict[str, str]:
    """eq. 3b-6: lambda f and lambda1 f per fitted transient (one material constant?), the
    material's u_c/Delta_c against the convexity limit sqrt(2 B/A), the held-out
    transients' sigma_s/P(eps_s)."""
    tr = [t for t in (summary or {}).get("transients") or [] if t.get("lambda_f")]
    held = _held(preds, "mu_s", "start-up")
    ztext, zmax = _zsummary(held)
    parts = []
    for key in ("lambda_f", "lambda1_f", "Delta_c"):
        vals = [(t[key], t[f"{key}_err"]) for t in tr if t.get(f"{key}_err")]
        if len(vals) >= 2:
            x, e = np.array(vals).T
            w = 1 / e**2
            mean = np.sum(w * x) / np.sum(w)
            from scipy.stats import chi2 as dist

            p = float(dist.sf(float(np.sum(w * (x - mean) ** 2)), len(x) - 1))
            parts.append(f"{key} = {', '.join(_pm(a, b, 2) for a, b in vals)} (one value: "
                         f"p = {p:.2g})")
    if fm is not None and {"lam", "Delta_c", "B_over_A"} <= set(fm.values):
        r = 1.0 / (fm.values["lam"] * fm.values["Delta_c"])
        lim = math.sqrt(2 * fm.values["B_over_A"])
        parts.append(f"material u_c/Delta_c = 1/(lam Delta_c) = {r:.3g} at rho_ref "
                     f"({'inside' if r < lim else 'outside'} the convex region, limit "
                     f"{lim:.3g})")
    if not tr:
        return _claim("3b-6 approach", TOO_LITTLE, "no fitted transient; " + (ztext or ""),
                      "start-up transients (shear from rest) at I <= 0.02")
    status = FAILS if zmax is not None and zmax > Z_FAIL else (HOLDS if zmax is not None
                                                               else UNDECIDED)
    verdict = "; ".join(parts) + f"; held-out sigma_s/P(eps_s): {ztext or 'none'}" + \
        _not_predicted(held)
    return _claim("3b-6 approach", status, verdict,
                  "" if held else "a held-out start-up transient (held_out = true, I <= 0.02)")


def haff(summary: dict | None, preds: list[Prediction]) -> dict[str, str]:
    """Haff cooling after cessation: the exponent m of T_k = T0/(1 + t/tau)^m (GSH and Haff:
    2) on the fitted runs; the held-out cessations' T_k(t)/T_k(steady)."""
    ces = [c for c in (summary or {}).get("cooling") or [] if c.get("m_estimate") is not None]
    held = _held(preds, "T_k_ratio", "cessation")
    ztext, zmax = _zsummary(held)
    if not ces:
        return _claim("Haff cooling", TOO_LITTLE, "no fitted cessation run" +
                      (f"; {ztext}" if ztext else ""),
                      "cessation runs (protocol.cessation = true)")
    parts = [f"m = {_pm(c['m'], c['m_err'])} (phi {c['phi']:.3g}; z vs 2 = "
             f"{c['z_m_vs_2']:.2g})" if c.get("m") is not None else
             f"m {c.get('m_verdict')}" for c in ces]
    off = any(c.get("m") is not None and abs(c["z_m_vs_2"]) > 2 for c in ces)
    validated = any(c.get("m") is not None for c in ces)  # an m the harness let through
    status = FAILS if off or (zmax is not None and zmax > Z_FAIL) else (
        HOLDS if validated or zmax is not None else UNDECIDED)
    return _claim("Haff cooling", status, "; ".join(parts) + "; held-out T_k(t)/T_k(steady): "
                  + (ztext or "none") + _not_predicted(held),
                  "" if held else "a held-out cessation run (held_out = true)")


def compaction(summary: dict | None) -> dict[str, str]:
    """GSH compaction against the inverse-log law per Gamma (AIC); not predicted at a new
    Gamma (:data:`comparisons.predict.TAPPING_REASON`)."""
    rows = (summary or {}).get("compaction") or []
    if not rows:
        return _claim("compaction", TOO_LITTLE, "no tapping runs were fitted",
                      "tapping runs (kind tapping) at >= 1 Gamma")
    parts = [f"Gamma {c['gamma']:g}: preferred {c['preferred']} (AIC inverse-log "
             f"{_pm(c.get('aic_inverse_log'), None, 4)}, GSH {_pm(c.get('aic_gsh'), None, 4)})"
             for c in rows]
    gsh = sum(c["preferred"] == "gsh" for c in rows)
    status = HOLDS if gsh == len(rows) else (FAILS if gsh == 0 else UNDECIDED)
    return _claim("compaction", status, "; ".join(parts) + "; phi(taps) at a held-out Gamma "
                  "is not predicted (the dose per tap is not a material coefficient)")


def verdicts(summary: dict | None, train: pd.DataFrame | None, preds: list[Prediction],
             held_table: pd.DataFrame | None, fm: Any = None) -> list[dict[str, str]]:
    """Every claim (module docstring)."""
    held = _held_steady(preds, held_table)
    return [tk_tg2(summary, preds), mu_ihat_vs_mu_i(summary, train, held),
            density_independent(summary), eq27(train, held), approach_3b6(summary, fm, preds),
            haff(summary, preds), compaction(summary)]


__all__ = ["FAILS", "HOLDS", "TOO_LITTLE", "UNDECIDED", "verdicts"]
