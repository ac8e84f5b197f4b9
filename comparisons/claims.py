"""One verdict per claim of the paper, with the numbers behind it: from the fit summary of
the runs the material was fitted on (:func:`comparisons.report.run_fits`), refits of the
fitted results table where a law must predict, and the predictions of the held-out runs
(:mod:`comparisons.predict`). A claim with too little data says so and names the runs that
are missing.

Each verdict is ``{"claim", "status", "verdict", "missing"}``; ``status`` is ``holds``,
``fails``, ``undecided`` or ``too little data``. Numbers are SI; ``mu = tau/P`` and
``mu_s = sigma_s/P`` are named where used.

Every consistency test is a chi-square with its degrees of freedom and p-value, failing at
``p < P_FAIL`` (0.0027, the 3-sigma tail; :mod:`comparisons.claims_stats`); held-out
residuals with the joint covariance of the predictions (one material predicts them all).
The verdict quotes chi2/dof and p. The law comparisons (gsh-mu against mu(I), eq. 27
against power laws) are in :mod:`comparisons.claims_laws`.

>>> v = verdicts(None, None, [], None)
>>> [x["status"] for x in v][:2], v[0]["missing"][:30]
(['too little data', 'too little data'], 'steady shear at >= 3 rates at ')
"""

from __future__ import annotations

import math
import re
from typing import Any

import pandas as pd

from gsh_model.critical import convex_strain_ratio_limit, steady_T_k_coefficient

from .claims_laws import eq27, mu_ihat_vs_mu_i
from .claims_stats import (
    FAILS,
    HOLDS,
    P_FAIL,
    TOO_LITTLE,
    UNDECIDED,
    Chi2,
    aic_prefers,
    claim,
    constancy_chi2,
    pm,
    predictions_chi2,
    z_chi2,
)
from .columns import replica_means
from .duplicates import steady_duplicates
from .predict_eval import PREDICTED, Prediction
from .predict_unscored import NO_DEM_ERROR


def _held(preds: list[Prediction], quantity: str, protocol: str | None = None
          ) -> list[Prediction]:
    return [p for p in preds if p.quantity == quantity and not p.info.get("in_fit")
            and (protocol is None or p.protocol.startswith(protocol))]


def _held_test(ps: list[Prediction]) -> tuple[Chi2 | None, str]:
    """The chi-square of the held-out predictions ``ps`` with their joint covariance
    (:func:`~comparisons.claims_stats.predictions_chi2`) and a text: the chi-square, each
    run's z (a series: its rms) and the runs not predicted."""
    ok = [p for p in ps if p.status == PREDICTED]
    c = predictions_chi2(ok)
    if c is None:
        return None, "none predicted" + _not_predicted(ps)
    zs = [(float(math.sqrt(sum(p.z**2) / len(p.z))) if p.is_series else float(p.z[0]), p)
          for p in ok]
    key = "z_rms" if ok[0].is_series else "z"
    runs = ", ".join(f"{z:+.2f} ({p.run_id})" for z, p in zs)
    return c, (f"{c.text()} over {c.dof} point(s) of {len(ok)} run(s), {key} = {runs}"
               + _not_predicted(ps))


def _not_predicted(ps: list[Prediction]) -> str:
    """What the verdict left out: held-out rows not predicted, and rows the DEM gives no error
    for (compared without a z, :mod:`comparisons.predict_unscored`), each with its first
    reason, whole."""
    parts = []
    for label, rows in (("not predicted", [p for p in ps if p.status not in
                                           (PREDICTED, NO_DEM_ERROR)]),
                        ("no DEM error, so not scored", [p for p in ps
                                                         if p.status == NO_DEM_ERROR])):
        if rows:
            parts.append(f"; {label} for {len(rows)} held-out run(s) ({rows[0].reason})")
    return "".join(parts)


def _missing_held(ps: list[Prediction], absent: str) -> str:
    """What a claim without a held-out chi-square misses: where held-out runs ``ps`` were
    given, that none was predicted (or scored), with the first reason, whole; ``absent``
    (the runs to add) only where none was given."""
    if not ps:
        return absent
    runs = list(dict.fromkeys(p.run_id for p in ps))
    unscored = all(p.status == NO_DEM_ERROR for p in ps)
    what = "not scored (no DEM error)" if unscored else "not predicted"
    return f"{len(runs)} held-out run(s) given but {what} ({', '.join(runs)}: {ps[0].reason})"


def _failed(tests: list[tuple[str, Chi2]]) -> str:
    bad = [label for label, c in tests if c.fails]
    return f"; fails at p < {P_FAIL:g}: {', '.join(bad)}" if bad else ""


def _check_c_T(fm: Any) -> tuple[str, Chi2] | None:
    """The material's ``check_c_T`` row (measured ``c_T`` of the steady runs at the phi its
    observable names) against ``eta1 / (3 R_T rho)`` of the material, as
    :mod:`comparisons.material_fit` makes it; None without one."""
    row = (getattr(fm, "table", None) or {}).get("check_c_T")
    if not isinstance(row, dict) or row.get("value") is None or not row.get("error"):
        return None
    v, e = fm.values, fm.errors
    if not all(k in v and e.get(k) for k in ("eta1", "R_T")) or not fm.rho_p:
        return None
    m = re.search(r"at phi ([0-9.eE+-]+)", str(row.get("observable", "")))
    phi = (float(row["phi"]) if isinstance(row.get("phi"), (int, float)) else  # measured
           float(m.group(1)) if m else (fm.rho_ref / fm.rho_p if fm.rho_ref else None))
    if phi is None:
        return None
    pred = steady_T_k_coefficient(v["eta1"], v["R_T"], phi * fm.rho_p)
    pe = pred * math.hypot(e["eta1"] / v["eta1"], e["R_T"] / v["R_T"])
    z = (float(row["value"]) - pred) / math.hypot(float(row["error"]), pe)
    return (f"the material's check_c_T at phi {phi:g}: measured c_T "
            f"{pm(float(row['value']), float(row['error']), 4)}, predicted eta1/(3 R_T rho) "
            f"{pm(pred, pe, 4)}, z = {z:+.2f}", Chi2(z * z, 1))


def tk_tg2(summary: dict | None, preds: list[Prediction], fm: Any = None) -> dict[str, str]:
    """T_k ~ T_g^2: the Bagnold exponent n per phi (T_k = c v_s^n, validated estimator)
    against 2; one prefactor across phi (GSH with constant eta1, R_T: c_T = eta1/(3 R_T rho),
    so c_T phi is one number); the material's ``check_c_T`` (its eta1/(3 R_T rho) against the
    measured c_T); the held-out runs' T_k. Each a chi-square, failing at P_FAIL."""
    bag = [b for b in (summary or {}).get("bagnold") or [] if b.get("n_estimate") is not None]
    held = _held(preds, "T_k", "steady")
    c_held, held_text = _held_test(held)
    if not bag:
        return claim("T_k ~ T_g^2", TOO_LITTLE, "no exponent; held-out T_k: " + held_text,
                     "steady shear at >= 3 rates at one phi")
    parts, z = [], []
    for b in bag:
        n, e = b.get("n"), b.get("n_err")
        if n is None:
            parts.append(f"phi {b['phi']:g}: {b.get('n_verdict')}")
            continue
        z.append((n - 2) / e)
        parts.append(f"phi {b['phi']:g}: n = {pm(n, e)}")
    tests: list[tuple[str, Chi2]] = []
    if z:
        tests.append((f"n = 2 at {len(z)} phi", z_chi2(z)))
    rows = [r for r in (summary or {}).get("eq27") or [] if r.get("c_T") and r.get("c_T_err")]
    if len(rows) >= 2:
        c, mean, err = constancy_chi2([r["c_T"] * r["phi"] for r in rows],
                                      [r["c_T_err"] * r["phi"] for r in rows])
        tests.append((f"one prefactor c_T phi = eta1/(3 R_T rho_p) across {len(rows)} phi "
                      f"({pm(mean, err, 4)})", c))
    check = _check_c_T(fm)
    if check is not None:
        tests.append(check)
    verdict = "; ".join(parts + [f"{label}: {c.text()}" for label, c in tests])
    if check is None:
        verdict += "; no check_c_T in the material"
    if c_held is not None:
        tests.append(("held-out T_k", c_held))
    verdict += f"; held-out T_k = b T_g^2/3 from the material: {held_text}{_failed(tests)}"
    status = FAILS if any(c.fails for _, c in tests) else (HOLDS if z else UNDECIDED)
    return claim("T_k ~ T_g^2", status, verdict,
                 "" if c_held is not None else
                 _missing_held(held, "held-out steady shear runs (held_out = true)"))


def _held_steady(preds: list[Prediction], held_table: pd.DataFrame | None
                 ) -> tuple[pd.DataFrame, list[str]]:
    """The rows of ``held_table`` of the held-out steady runs of ``preds``, and the ids of
    those it lacks (given, but without the errors the comparisons weigh by:
    :func:`comparisons.predict_unscored.scored_rows`)."""
    ids = list(dict.fromkeys(p.run_id for p in preds if not p.info.get("in_fit")
                             and p.protocol.startswith("steady")))
    if held_table is None or not len(held_table):
        return pd.DataFrame(), ids
    rows = held_table[held_table["run_id"].astype(str).isin(ids)]
    have = set(rows["run_id"].astype(str))
    return rows, [i for i in ids if i not in have]


def density_independent(summary: dict | None) -> dict[str, str]:
    """mu1 = pi_c/P_c and mu2 = e_s/e_p (mu_s = sigma_s/P) the same at every phi (chi-square
    of constancy over the per-phi eq.-27 fits), failing at ``p < P_FAIL`` like every claim:
    decided from the fit summary's p-value, not its ``independent`` (``p > 0.05``)."""
    di = ((summary or {}).get("rheology") or {}).get("density_independence") or []
    ok = [d for d in di if d.get("p_value") is not None]
    if not ok:
        return claim("density-independent mu1, mu2", TOO_LITTLE, "fewer than 2 phi with "
                     "eq.-27 fits", "steady shear at >= 3 rates at >= 2 volume fractions")
    parts = [f"{d['quantity']} = {pm(d['mean'], d['mean_err'])} over {d['n_phi']} phi, "
             f"chi2 p = {d['p_value']:.2g}" for d in ok]
    bad = [d["quantity"] for d in ok if d["p_value"] < P_FAIL]
    verdict = "; ".join(parts) + f" (sigma_s/P convention; one value fails at p < {P_FAIL:g})"
    if bad:
        verdict += f"; fails: {', '.join(bad)} depend(s) on the density"
    return claim("density-independent mu1, mu2", FAILS if bad else HOLDS, verdict)


def approach_3b6(summary: dict | None, fm: Any, preds: list[Prediction]) -> dict[str, str]:
    """eq. 3b-6: each fitted transient's residuals against its noise model (the fit's
    goodness of fit, :func:`comparisons.transients.goodness_of_fit`: one inconsistent fit
    fails the claim, one where misfit and correlated noise cannot be told apart cannot
    decide); lambda f and
    lambda1 f per fitted transient (one material constant?);
    the material's u_c/Delta_c against the convexity limit sqrt(2 B/A); the held-out
    transients' sigma_s/P(eps_s) (chi-square)."""
    tr = [t for t in (summary or {}).get("transients") or [] if t.get("lambda_f")]
    held = _held(preds, "mu_s", "start-up")
    c_held, held_text = _held_test(held)
    if not tr:
        gone = (summary or {}).get("transients_left_out") or []
        why = "".join(f" (run {g['run_id']} left out: {g['reason']})" for g in gone)
        return claim("3b-6 approach", TOO_LITTLE, f"no fitted transient{why}; held-out "
                     "sigma_s/P: " + held_text,
                     "start-up transients (shear from rest) at I <= 0.02")
    parts, bad, unknown, undecidable = [], [], [], []
    for t in tr:
        if t.get("gof_undecidable"):
            undecidable.append(str(t.get("run_id")))
            parts.append(f"3b-6 fit of run {t.get('run_id')}: {t['gof_undecidable']}")
            continue
        if t.get("gof_p") is None:
            unknown.append(str(t.get("run_id")))
            continue
        F = t.get("gof_F") or []
        kind = "head/tail residual/noise variance F" if "head/tail" in str(
            t.get("gof_test") or "") else "residual/noise variance F"
        parts.append(f"3b-6 fit of run {t.get('run_id')}: {kind} = "
                     + ", ".join(f"{q} {f:.3g}" for q, f in zip(("P", "sigma_s"), F,
                                                                  strict=False))
                     + f", p = {t['gof_p']:.2g}")
        if t["gof_p"] < P_FAIL:
            bad.append(str(t.get("run_id")))
    if unknown:
        parts.append(f"no goodness of fit in the fit summary for run(s) {', '.join(unknown)} "
                     "(refit with this version)")
    for key in ("lambda_f", "lambda1_f", "Delta_c"):
        vals = [(t[key], t[f"{key}_err"]) for t in tr if t.get(f"{key}_err")]
        if len(vals) >= 2:
            c = constancy_chi2(*zip(*vals, strict=True))[0]
            parts.append(f"{key} = {', '.join(pm(a, b, 2) for a, b in vals)} (one value: "
                         f"p = {c.p:.2g})")
    if fm is not None and {"lam", "Delta_c", "B_over_A"} <= set(fm.values):
        r = 1.0 / (fm.values["lam"] * fm.values["Delta_c"])
        lim = convex_strain_ratio_limit(fm.values["B_over_A"])
        parts.append(f"material u_c/Delta_c = 1/(lam Delta_c) = {r:.3g} at rho_ref "
                     f"({'inside' if r < lim else 'outside'} the convex region, limit "
                     f"{lim:.3g})")
    verdict = "; ".join(parts) + f"; held-out sigma_s/P(eps_s): {held_text}"
    if bad:
        verdict += (f"; fails: the 3b-6 fit of run(s) {', '.join(bad)} is inconsistent with "
                    f"its noise model (p < {P_FAIL:g})")
    if c_held is not None and c_held.fails:
        verdict += f"; fails: the held-out transients (p < {P_FAIL:g})"
    if undecidable:
        verdict += (f"; the goodness of fit of run(s) {', '.join(undecidable)} cannot decide "
                    "(correlated snapshot noise)")
    status = FAILS if bad or (c_held is not None and c_held.fails) else (
        HOLDS if c_held is not None and not unknown and not undecidable else UNDECIDED)
    return claim("3b-6 approach", status, verdict,
                 "" if c_held is not None else
                 _missing_held(held, "a held-out start-up transient (held_out = true, I <= "
                               "0.02)"))


def haff(summary: dict | None, preds: list[Prediction]) -> dict[str, str]:
    """Haff cooling after cessation: the exponent m of T_k = T0/(1 + t/tau)^m (GSH and Haff:
    2) on the fitted runs, the validated ones' z against 2 as one chi-square; the held-out
    cessations' T_k(t)/T_k(steady) (chi-square)."""
    ces = [c for c in (summary or {}).get("cooling") or [] if c.get("m_estimate") is not None]
    held = _held(preds, "T_k_ratio", "cessation")
    c_held, held_text = _held_test(held)
    if not ces:
        return claim("Haff cooling", TOO_LITTLE, "no fitted cessation run; held-out: "
                     + held_text, "cessation runs (protocol.cessation = true)")
    misfit = {id(c): Chi2(c["chi2_power"], c["dof_power"]) for c in ces
              if c.get("chi2_power") is not None and c.get("dof_power")}
    misfit = {k: v for k, v in misfit.items() if v.fails}
    parts = [f"phi {c['phi']:.3g}: the law T0/(1 + t/tau)^m itself does not describe the "
             f"cooling ({misfit[id(c)].text()}), so it is not of Haff's form, and its m = "
             f"{pm(c['m'], c['m_err'])} describes, it does not measure an exponent"
             if id(c) in misfit and c.get("m") is not None else
             f"m = {pm(c['m'], c['m_err'])} (phi {c['phi']:.3g}; z vs 2 = "
             f"{c['z_m_vs_2']:.2g})" if c.get("m") is not None else
             f"m {c.get('m_verdict')}" for c in ces]
    # the harness let them through; a law that misfits is its own failed test, not a z
    z = [c["z_m_vs_2"] for c in ces if c.get("m") is not None and id(c) not in misfit]
    tests = [(f"m = 2 in {len(z)} run(s)", z_chi2(z))] if z else []
    tests += [(f"the cooling law at phi {c['phi']:.3g}", misfit[id(c)]) for c in ces
              if id(c) in misfit]
    verdict = "; ".join(parts + [f"{label}: {c.text()}" for label, c in tests])
    if c_held is not None:
        tests.append(("held-out T_k(t)/T_k(steady)", c_held))
    verdict += f"; held-out T_k(t)/T_k(steady): {held_text}{_failed(tests)}"
    status = FAILS if any(c.fails for _, c in tests) else (HOLDS if tests else UNDECIDED)
    return claim("Haff cooling", status, verdict,
                 "" if c_held is not None else
                 _missing_held(held, "a held-out cessation run (held_out = true)"))


def _compaction_vote(c: dict) -> tuple[str, str]:
    """``("gsh" | "inverse-log" | "tie" | "undecided", text)`` for one Gamma: the AIC of two
    converged fits (:data:`~comparisons.claims_stats.AIC_DECISIVE`); a fit that did not
    converge is no evidence either way."""
    g = f"Gamma {c['gamma']:g}"
    for law, name in (("gsh", "GSH compaction"), ("inverse_log", "inverse-log")):
        if c.get(f"aic_{law}") is None or c.get(f"error_{law}"):
            why = c.get(f"error_{law}") or "no fit"
            return "undecided", (f"{g}: undecided, the {name} fit did not converge "
                                 f"({str(why)[:120]}): no evidence either way")
    a_gsh, a_inv = c["aic_gsh"], c["aic_inverse_log"]
    vote = {"model": "gsh", "peer": "inverse-log", "tie": "tie"}[aic_prefers(a_gsh, a_inv)]
    return vote, (f"{g}: {'no decisive preference' if vote == 'tie' else vote + ' preferred'}"
                  f" (AIC inverse-log {pm(a_inv, None, 4)}, GSH {pm(a_gsh, None, 4)})")


def compaction(summary: dict | None) -> dict[str, str]:
    """GSH compaction against the inverse-log law per Gamma (AIC, decisive beyond
    AIC_DECISIVE; a Gamma whose fits did not both converge is undecided); not predicted at a
    new Gamma (:data:`comparisons.predict.TAPPING_REASON`)."""
    rows = (summary or {}).get("compaction") or []
    if not rows:
        return claim("compaction", TOO_LITTLE, "no tapping runs were fitted",
                     "tapping runs (kind tapping) at >= 1 Gamma")
    votes = [_compaction_vote(c) for c in rows]
    kinds = [v for v, _ in votes]
    status = HOLDS if all(v == "gsh" for v in kinds) else (
        FAILS if "inverse-log" in kinds and "gsh" not in kinds else UNDECIDED)
    return claim("compaction", status, "; ".join(t for _, t in votes) + "; phi(taps) at a "
                 "held-out Gamma is not predicted (the dose per tap is not a material "
                 "coefficient)")


def verdicts(summary: dict | None, train: pd.DataFrame | None, preds: list[Prediction],
             held_table: pd.DataFrame | None, fm: Any = None) -> list[dict[str, str]]:
    """Every claim (module docstring); ``train`` (the fitted runs) enters the refits as the
    fit did: a steady window once (:func:`comparisons.duplicates.steady_duplicates`), seeded
    replicas averaged (:func:`comparisons.columns.replica_means`)."""
    held, left_out = _held_steady(preds, held_table)
    if train is not None and len(train):  # a steady window enters once, as in the fits
        train = replica_means(steady_duplicates(train)[0])[0]
    return [tk_tg2(summary, preds, fm), mu_ihat_vs_mu_i(summary, train, held, left_out),
            density_independent(summary), eq27(train, held, left_out),
            approach_3b6(summary, fm, preds), haff(summary, preds), compaction(summary)]


__all__ = ["FAILS", "HOLDS", "P_FAIL", "TOO_LITTLE", "UNDECIDED", "approach_3b6",
           "compaction", "density_independent", "eq27", "haff", "mu_ihat_vs_mu_i", "tk_tg2",
           "verdicts"]
