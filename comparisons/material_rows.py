"""The coefficients of the fitted material, one builder per observable (tapping, the
transients, cessation, eq. 27); :func:`comparisons.material_fit.fit_material` calls them and
its module docstring says what fixes what."""

from __future__ import annotations

import math

from gsh_model.material import B_OVER_A_PAPER, EXP_B, B_shape, rho_bar_of

from .averaging import WeightedMean, wmean
from .material_gauge import Reference, elsewhere, split
from .material_params import (
    DERIVED,
    DETERMINED,
    NEEDS,
    NOT_DETERMINED,
    TAP_COVERAGE,
    Parameter,
    finite,
    join_notes,
    linearised,
    noted,
    resolved,
    resolved_density,
)
from .thresholds import P_FAIL


def usable_taps(taps: list[dict], p_fail: float) -> tuple[list[dict], list[str]]:
    """The tapping fits whose GSH compaction law may give the material its densities, and
    why each other one may not:

    * its chi-square is inconsistent with its noise (p < ``p_fail``): a law that does not
      describe the data gives no coefficient (review of 2026-12-24: rho_cp and rho_lp had
      been "determined" from a fit with chi^2/dof = 29, AIC 795 against the inverse log's 87);
    * its ``phi_cp`` lies below a packing fraction the tapping itself reached: an end point
      the grains have passed is not one. "Below" is a one-sided test at ``p_fail``, as the
      other gates: ``z = (phi_final - phi_cp) / hypot(phi_cp_err, phi_final_err)`` of each
      tapping run's last snapshot, ``phi_final_err`` its snapshot noise (the fit's
      ``phi_error``). (Against the bare ``phi_cp + 2 phi_cp_err`` the gate refused correct
      data: one snapshot's noise, 2e-4, is four times ``phi_cp``'s error, and a run that had
      reached ``phi_cp`` ended above that bound in 17 of 40 seeded gsh_model tapping runs;
      review of 2026-12-24.) A row without ``phi_final_err`` (an older summary) is judged on
      ``phi_cp_err`` alone.

    A row without the goodness of fit (an older fit summary) is kept, and said to be unchecked.

    >>> ok, why = usable_taps([{"gamma": 2.0, "chi2_gsh": 580.0, "dof_gsh": 20,
    ...                         "phi_cp": 0.63, "phi_cp_err": 0.001, "phi_final": 0.62}], 0.0027)
    >>> ok, why[0].startswith("Gamma 2: the GSH compaction fit is inconsistent")
    ([], True)
    >>> row = {"gamma": 2.0, "phi_cp": 0.632, "phi_cp_err": 5e-5, "phi_final": 0.6323}
    >>> [len(usable_taps([{**row, "phi_final_err": e}], 0.0027)[0]) for e in (2e-4, 5e-5)]
    [1, 0]
    """
    from scipy.stats import chi2 as chi2_dist
    from scipy.stats import norm

    z_fail = float(norm.isf(p_fail))
    finals = [(c["phi_final"], c.get("phi_final_err") or 0.0) for c in taps
              if finite(c.get("phi_final"))]
    ok, why = [], []
    for c in taps:
        chi2, dof = c.get("chi2_gsh"), c.get("dof_gsh")
        if finite(chi2) and dof:
            p = float(chi2_dist.sf(chi2, dof))
            if p < p_fail:
                why.append(f"Gamma {c['gamma']:g}: the GSH compaction fit is inconsistent with "
                           f"its data (chi^2/dof = {chi2:.4g}/{dof:g}, p = {p:.2g})")
                continue
        passed = [(phi, e) for phi, e in finals
                  if phi - c["phi_cp"] > z_fail * math.hypot(c["phi_cp_err"], e)]
        if passed:
            phi, e = max(passed)
            why.append(f"Gamma {c['gamma']:g}: its phi_cp = {c['phi_cp']:.4g} +- "
                       f"{c['phi_cp_err']:.2g} lies below phi {phi:.4g} +- {e:.2g}, which the "
                       f"tapping reached (one-sided p < {p_fail:g})")
            continue
        ok.append(c)
    return ok, why


def density_rows(taps: list[dict], dens: float | None, shared: bool,
                 p_fail: float = P_FAIL) -> dict[str, Parameter]:
    """``rho_cp``, ``rho_lp`` from the tapping's GSH compaction fit (one or several Gammas;
    only those :func:`usable_taps` keeps), each determined only where its interval is physical
    and narrow against the window ``rho_cp - rho_lp``
    (:func:`comparisons.material_params.resolved_density`)."""
    out: dict[str, Parameter] = {}
    given = bool(taps)
    taps, rejected = usable_taps(taps, p_fail)
    if given and not taps:
        for name in ("rho_cp", "rho_lp"):
            out[name] = Parameter(name, NOT_DETERMINED, "kg/m^3", note=(
                "no tapping fit can give it: " + "; ".join(rejected) + "; tapping runs that "
                "the GSH compaction law describes (e.g. more taps at a weaker Gamma, so that "
                "the approach to phi_cp is followed) would"))
        return out
    assumed = "with P/B0 fixed by B0 = the grains' Young's modulus (an assumption)"
    where = " (the tapping of the whole sweep, fitted once for every flow)" if shared else ""
    for name, key, what in (("rho_cp", "phi_cp", "end point phi_cp"),
                            ("rho_lp", "phi_lp", "phi_lp from phi_bar (eq. 2b-4)")):
        if not (taps and dens):
            out[name] = Parameter(name, NOT_DETERMINED, "kg/m^3", note=(
                "tapping runs (kind tapping) compacting towards phi_cp" if not taps else
                "the grain density rho_p (a results table)"))
            continue
        m = wmean([c[key] for c in taps], [c[f"{key}_err"] for c in taps])
        p = Parameter(name, DETERMINED, "kg/m^3", m.value * dens, m.error * dens,
                      observable=f"tapping{where}: GSH compaction fit, {what}, "
                                 f"{len(taps)} Gamma(s)",
                      note=f"{assumed}; {TAP_COVERAGE[key]}")
        lo, hi = taps[0].get(f"{key}_lo"), taps[0].get(f"{key}_hi")
        if len(taps) == 1 and finite(lo) and finite(hi):
            p.low, p.high, p.interval = lo * dens, hi * dens, "profile likelihood"
            out[name] = p
            continue
        if len(taps) > 1:
            p.note = (f"{assumed}; the linearised interval of the weighted mean of "
                      f"{len(taps)} Gammas (one Gamma's profile interval does not "
                      f"average): {TAP_COVERAGE[key + '_linear']}; {m.note('Gammas')}")
        out[name] = linearised(p)
    if rejected:
        for name in ("rho_cp", "rho_lp"):
            out[name].note = join_notes(out[name].note, "left out: " + "; ".join(rejected))
    if out["rho_cp"].status == out["rho_lp"].status == DETERMINED:
        lp, cp = out["rho_lp"].value, out["rho_cp"].value
        out = {k: resolved_density(p, lp, cp, dens) for k, p in out.items()}
    return out


def b0_row(tr: list[dict], lp: Parameter, cp: Parameter, dens: float | None) -> Parameter:
    """``B0``: the weighted mean of ``B / B_shape(rho)`` over the transients (any density
    inside the tapping fit's window ``rho_bar < rho < rho_cp``; those outside are left out
    and named, B_shape being complex there), the shape's error (from ``rho_lp``, ``rho_cp``,
    common to every run) added to that of the mean."""
    if not tr:
        return Parameter("B0", NOT_DETERMINED, "Pa", note=(
            "start-up transients (kind shear with transients) at I <= 0.02"))
    if not (lp.status == cp.status == DETERMINED and dens):
        return Parameter("B0", NOT_DETERMINED, "Pa", note=(
            "tapping runs that determine rho_lp and rho_cp (rho_bar, rho_cp of B(rho)); the "
            f"transients alone give B = {tr[0]['B']:.4g} Pa at phi {tr[0]['phi']:.4g}"))
    bar = rho_bar_of(lp.value, cp.value)
    inside = [t for t in tr if bar < t["phi"] * dens < cp.value]
    outside = [t["phi"] for t in tr if not bar < t["phi"] * dens < cp.value]
    window = (f"rho_bar < rho < rho_cp of the tapping fit (phi {bar / dens:.4g} to "
              f"{cp.value / dens:.4g}), outside which B(rho) = B0 B_shape is not real (a negative "
              f"base to the power {EXP_B:g})")
    if not inside:
        return Parameter("B0", NOT_DETERMINED, "Pa", note=(
            "the transients' density (phi " + ", ".join(f"{x:.4g}" for x in outside) +
            f") lies outside {window}; tapping runs that start looser (phi_bar lower) or "
            "transients inside the window would determine B0"))
    left_out = ("" if not outside else "transient(s) at phi " +
                ", ".join(f"{x:.4g}" for x in outside) + f" left out: outside {window}")
    tr = inside
    rhos = [t["phi"] * dens for t in tr]

    def mean(lp_v: float, cp_v: float) -> WeightedMean:
        shapes = [B_shape(rho, lp_v, cp_v) for rho in rhos]
        return wmean([t["B"] / s for t, s in zip(tr, shapes, strict=True)],
                     [t["B_err"] / s for t, s in zip(tr, shapes, strict=True)])

    shapes = [B_shape(rho, lp.value, cp.value) for rho in rhos]
    m = mean(lp.value, cp.value)
    # the shape's error, from rho_lp and rho_cp (taken as independent), moves every run alike
    h_lp, h_cp = 1e-6 * lp.value, 1e-6 * cp.value
    d_lp = (mean(lp.value + h_lp, cp.value).value - m.value) / h_lp
    d_cp = (mean(lp.value, cp.value - h_cp).value - m.value) / (-h_cp)
    shape_err = math.hypot(d_lp * lp.error, d_cp * cp.error)
    p = Parameter("B0", DETERMINED, "Pa", m.value, math.hypot(m.error, shape_err),
                  observable=f"start-up transients (eq. 3b-6): B(rho), {len(tr)} run(s), over "
                             "B_shape(rho; rho_lp, rho_cp) from tapping",
                  note=join_notes("the error includes rho_lp's and rho_cp's (as independent); "
                             f"B/A = {B_OVER_A_PAPER:.4g} assumed by the 3b-6 fit",
                             m.note("runs (of B / B_shape)"), left_out))
    t0 = tr[0]
    if len(tr) == 1 and finite(t0.get("B_lo")) and shape_err < 0.1 * m.error:
        p.low, p.high = t0["B_lo"] / shapes[0], t0["B_hi"] / shapes[0]
        p.interval = "profile likelihood of B (B_shape's error negligible)"
        return resolved(p)
    return resolved(linearised(p))


def b_transient_row(tr: list[dict], ref: Reference | None, tol: float) -> Parameter:
    """``B_transient``: ``B(rho)`` as the transients measured it, at their measured density
    (``phi``), with no B_shape: the weighted mean of the transients at ``rho_ref``, or,
    without one there, of those within ``tol`` of the first transient."""
    if not tr:
        return Parameter("B_transient", NOT_DETERMINED, "Pa", note=(
            "start-up transients (kind shear with transients) at I <= 0.02"))
    runs = split(tr, ref, tol)[0] or split(tr, Reference(tr[0]["phi"]), tol)[0]
    m = wmean([t["B"] for t in runs], [t["B_err"] for t in runs])
    phi = mean_phi(runs)
    p = linearised(Parameter(
        "B_transient", DERIVED, "Pa", m.value, m.error, phi=phi,
        observable=f"start-up transients (eq. 3b-6): B(rho) at phi {phi:.4g}, {len(runs)} "
                   "run(s)",
        note=f"B at the transients' measured density only (phi {phi:.4g}; B0 = B / B_shape "
             "holds at any density but needs rho_lp, rho_cp)"))
    lo, hi = (runs[0].get("B_lo"), runs[0].get("B_hi")) if len(runs) == 1 else (None, None)
    if finite(lo) and finite(hi):  # the 3b-6 fit's own profile interval (B is fitted as ln B)
        p.low, p.high, p.interval = lo, hi, "profile likelihood"
    elif p.low <= 0 < m.value:  # B > 0: the linearised interval would reach below 0
        p.low, p.high = m.value * math.exp(-2 * m.error / m.value), \
            m.value * math.exp(2 * m.error / m.value)
        p.interval = "log-normal (the linearised one reaches below 0)"
    return noted(p, m.note("runs"))


def strain_ratio(t: dict) -> tuple[float, float]:
    """``r = u_c / Delta_c`` of one transient and its error: the fit's (from its covariance),
    or, in a summary without it, from ``u_c``'s and ``Delta_c``'s errors taken as
    independent (an overestimate: they are ~+1 correlated)."""
    if finite(t.get("strain_ratio")) and finite(t.get("strain_ratio_err")):
        return t["strain_ratio"], t["strain_ratio_err"]
    r = t["u_c"] / t["Delta_c"]
    return r, r * math.hypot(t["u_c_err"] / t["u_c"], t["Delta_c_err"] / t["Delta_c"])


_NEED_TR = "start-up transients (shear from rest) at I <= 0.02"


def transient_rows(tr: list[dict], ref: Reference | None, tol: float) -> dict[str, Parameter]:
    """``lam``, ``lam1`` (the gauge: runs at ``rho_ref`` only), ``Delta_c`` and the strain
    ratio ``u_c / Delta_c`` from the same runs (module docstring)."""
    at, off = split(tr, ref, tol)
    out: dict[str, Parameter] = {}
    gauge = f"in the gauge f(rho_ref) = 1: {len(at)} run(s) within {tol:g} of phi_ref"
    for name, key, what in (("lam", "lambda_f", "lambda f (= lam in the gauge)"),
                            ("lam1", "lambda1_f", "lambda1 f (= lam1 in the gauge)")):
        lost = elsewhere(f"transients' {what.split(' (')[0]} =", off,
                         lambda t, k=key: f"{t[k]:.4g} +- {t[f'{k}_err']:.2g}", ref, tol) \
            if off else ""
        if not at:
            out[name] = Parameter(name, NOT_DETERMINED, "", note=join_notes(
                _NEED_TR + (f" at rho_ref (phi {ref.phi:.4g})" if tr else ""), lost))
            continue
        m = wmean([t[key] for t in at], [t[f"{key}_err"] for t in at])
        p = resolved(linearised(Parameter(
            name, DETERMINED, "", m.value, m.error,
            observable=f"start-up transients (eq. 3b-6): {what}, {len(at)} run(s)",
            phi=mean_phi(at))))
        out[name] = noted(p, gauge if p.status == DETERMINED else "", m.note(), lost)
    crit = critical_strain_rows(tr, at, out["lam"], ref)
    return {"Delta_c": crit.pop("Delta_c"), **out, **crit}


def critical_strain_rows(tr: list[dict], at: list[dict], lam: Parameter,
                         ref: Reference | None) -> dict[str, Parameter]:
    """``Delta_c`` and the strain ratio ``r = u_c / Delta_c`` (a derived row) from the
    transients ``at`` ``rho_ref`` (consistent with ``lam``), else from all of ``tr``."""
    out: dict[str, Parameter] = {}
    runs = at or tr
    if not runs:
        out["Delta_c"] = Parameter("Delta_c", NOT_DETERMINED, "", note=_NEED_TR)
        return out
    ratios = [strain_ratio(t) for t in runs]
    r = wmean([x for x, _ in ratios], [e for _, e in ratios])
    where = f"at rho_ref (phi {ref.phi:.4g})" if at else \
        "at phi " + ", ".join(f"{t['phi']:.4g}" for t in runs) + " (none at rho_ref; " \
        "Delta_c, a strain, has no gauge, and gsh_model.Material takes it density-independent)"
    out["strain_ratio"] = linearised(Parameter(
        "strain_ratio", DERIVED, "", r.value, r.error,
        observable=f"start-up transients (eq. 3b-6): u_c / Delta_c, {len(runs)} run(s) {where}",
        note=join_notes("fixes mu1 = pi_c / P_c (gsh_model.critical.mu1_of_strain_ratio)",
                        r.note())))
    t0 = runs[0]
    if len(runs) == 1:
        p = Parameter("Delta_c", DETERMINED, "", t0["Delta_c"], t0["Delta_c_err"],
                      observable=f"start-up transients (eq. 3b-6): Delta_c, 1 run {where}")
        if finite(t0.get("Delta_c_lo")) and finite(t0.get("Delta_c_hi")):
            p.low, p.high, p.interval = t0["Delta_c_lo"], t0["Delta_c_hi"], "profile likelihood"
            out["Delta_c"] = resolved(p)
        else:
            out["Delta_c"] = resolved(linearised(p))
        return out
    if at and lam.status == DETERMINED:
        v = 1.0 / (lam.value * r.value)
        e = v * math.hypot(lam.error / lam.value, r.error / r.value)
        out["Delta_c"] = resolved(linearised(Parameter(
            "Delta_c", DETERMINED, "", v, e,
            observable=f"start-up transients (eq. 3b-6): Delta_c = 1 / (lam r), lam and r = "
                       f"u_c / Delta_c each the weighted mean of the {len(at)} runs {where}",
            note="so that the material's u_c / Delta_c is the runs' mean r (averaging "
                 "Delta_c and lam apart need not keep it: they are ~-1 correlated in each "
                 "run); the error from lam's and r's, taken as independent")))
    elif at:
        out["Delta_c"] = Parameter("Delta_c", NOT_DETERMINED, "", note=(
            "Delta_c = 1 / (lam r) needs lam, which the transients at rho_ref do not "
            "resolve; " + _NEED_TR))
    else:
        m = wmean([t["Delta_c"] for t in runs], [t["Delta_c_err"] for t in runs])
        out["Delta_c"] = noted(resolved(linearised(Parameter(
            "Delta_c", DETERMINED, "", m.value, m.error,
            observable=f"start-up transients (eq. 3b-6): Delta_c, {len(runs)} runs {where}"))),
            m.note())
    return out


def r_t_row(ces: list[dict], ref: Reference | None, tol: float) -> Parameter:
    """``R_T = 1 / (tau v_s0)`` from the cessations at ``rho_ref``."""
    if not ces:
        return Parameter("R_T", NOT_DETERMINED, "", note=NEEDS["R_T"])
    at, off = split(ces, ref, tol)

    def value(c: dict) -> tuple[float, float]:
        v = 1.0 / (c["tau_gsh"] * c["shear_rate_measured"] / math.sqrt(2))
        return v, v * c["tau_gsh_err"] / c["tau_gsh"]

    lost = elsewhere("cessation(s) with R_T f = 1 / (tau v_s0) =", off,
                     lambda c: "{:.4g} +- {:.2g}".format(*value(c)), ref, tol)
    if not at:
        return Parameter("R_T", NOT_DETERMINED, "", note=join_notes(
            f"{NEEDS['R_T']} at rho_ref (phi {ref.phi:.4g})", lost))
    m = wmean(*zip(*[value(c) for c in at], strict=True))
    p = resolved(linearised(Parameter(
        "R_T", DETERMINED, "", m.value, m.error,
        observable=f"cessation: T_k = T0 / (1 + t/tau)^2, R_T = 1 / (tau v_s0), {len(at)} "
                   "run(s)", phi=mean_phi(at))))
    return noted(p, f"in the gauge f(rho_ref) = 1: {len(at)} run(s) within {tol:g} of "
                 "phi_ref" if p.status == DETERMINED else "", m.note(), lost)


def eta1_row(eq27: list[dict], ref: Reference | None, tol: float) -> Parameter:
    """``eta1 = e_s`` of the eq.-27 row at ``rho_ref`` (the nearest of those at it), its
    density the measured mean phi of the row's runs (``phi_target``: the group's target)."""
    need = "steady shear at >= 3 rates at one density (eq. 27)"
    if not eq27 or ref is None:
        return Parameter("eta1", NOT_DETERMINED, "Pa s^2", note=need)
    at, off = split(eq27, ref, tol)
    if not at:
        return Parameter("eta1", NOT_DETERMINED, "Pa s^2", note=join_notes(
            f"{need} at rho_ref (phi {ref.phi:.4g})",
            elsewhere("eq.-27 rows with e_s = eta1 f =", off,
                      lambda r: f"{r['e_s']:.4g} +- {r['e_s_err']:.2g}", ref, tol)))
    row = min(at, key=lambda r: abs(r["phi"] - ref.phi))
    return resolved(linearised(Parameter(
        "eta1", DETERMINED, "Pa s^2", row["e_s"], row["e_s_err"],
        observable=f"steady shear, eq. 27: sigma_s = pi_c + e_s v_s^2 at phi {row['phi']:.4g}"
                   f" ({row['n_runs']} runs{group_text(row)}), e_s = eta1 f",
        note=join_notes("in the gauge f(rho_ref) = 1", spread_note(row, tol)),
        phi=row["phi"])))


def mean_phi(rows: list[dict]) -> float | None:
    """The mean measured phi of ``rows`` (None without any)."""
    return sum(r["phi"] for r in rows) / len(rows) if rows else None


def group_text(row: dict) -> str:
    """``; measured mean of phi a-b, target t`` for an eq.-27 row that has them."""
    lo, hi, target = row.get("phi_min"), row.get("phi_max"), row.get("phi_target")
    parts = [f"the measured mean of phi {lo:.4g} to {hi:.4g}" if finite(lo) and finite(hi)
             else "", f"target phi {target:g}" if finite(target) else ""]
    return "".join(f"; {p}" for p in parts if p)


def spread_note(row: dict, tol: float) -> str:
    """A warning where an eq.-27 group's runs span more than the gauge's tolerance either
    side: its ``e_s`` then mixes densities whose ``f`` differ (empty otherwise)."""
    lo, hi = row.get("phi_min"), row.get("phi_max")
    if not (finite(lo) and finite(hi)) or hi - lo <= 2 * tol + 1e-12:
        return ""
    return (f"the group's runs span phi {lo:.4g} to {hi:.4g}, wider than +-{tol:g}: e_s "
            "mixes densities whose f differ by an amount the shape of b(rho) fixes")


__all__ = ["b0_row", "b_transient_row", "critical_strain_rows", "density_rows", "eta1_row",
           "group_text", "mean_phi", "r_t_row", "spread_note", "strain_ratio",
           "transient_rows"]
