"""A fitted GSH material: the coefficients of ``gsh_model.Material`` that a DEM sweep
determines, each with its standard error, its interval and the observable that fixed it, and
an identifiability table that says, per coefficient, ``determined``, ``fixed by assumption``
(which) or ``not determined`` (and what run would determine it). ``workbench fit --material``
writes ``material.toml`` (read by :meth:`gsh_model.Material.from_toml`, usable in
``workbench gsh`` scenes as ``[material] file = ...``) and ``identifiability.csv``/``.md``.

What fixes what (SI units; ``rho = phi rho_p`` in kg/m^3; ``v_s = |v*_ij|``):

* ``rho_cp``, ``rho_lp`` from tapping (GSH compaction fit: ``phi_cp``, ``phi_bar``), with
  the rest pressure ``P / B0`` fixed by assuming ``B0`` = the grains' Young's modulus; in a
  sweep of several flows the tapping (no geometry) is fitted once and serves every flow; each
  determined only where its error is within half the window ``rho_cp - rho_lp`` and its
  2-sigma interval physical (:func:`comparisons.material_params.resolved_density`);
* ``B0`` from ``B(rho)`` of the start-up transients (eq. 3b-6 fit) divided by
  :func:`gsh_model.material.B_shape` at each run's density (needs ``rho_lp``, ``rho_cp``),
  every transient at whatever density (``B`` has no gauge); the shape's error, common to
  every run, is added to that of the mean; ``B_transient`` (a derived row) is ``B`` itself at
  the transients' measured density (its ``phi``), which needs no tapping;
* ``B_over_A`` is the paper's value (``B_OVER_A_PAPER``), which the 3b-6 fit assumes;
* the scale of ``T_g`` is a gauge: every mechanical observable is unchanged by
  ``T_g -> s T_g`` with ``b -> b/s^2`` and ``R_T, eta1, lam, lam1 -> /s``. It is fixed by
  ``f(rho_ref) = 1`` (``T_g = v_s`` in steady shear at ``rho_ref``). A run measures a
  coefficient times ``f`` at its own density, ``f(rho)^2 = eta1 / (R_T b(rho) rho)``
  (eq. ath-f), and ``f(rho) / f(rho_ref)`` depends on the shape of ``b(rho)``, which is not
  determined here; so ``lam = lambda f`` and ``lam1 = lambda1 f`` (transients), ``R_T = 1 /
  (tau v_s0)`` (cessation: ``T_g = T_g0 / (1 + R_T T_g0 t)``, ``T_g0 = f v_s0``) and ``eta1 =
  e_s`` (eq. 27: ``e_s = eta1 f``) come only from runs at ``rho_ref``, within
  :data:`comparisons.material_gauge.PHI_TOLERANCE` in packing fraction, measured against
  measured (an eq.-27 row's phi is the mean measured phi of its group's runs, its target
  ``phi_target`` only labels it; a run of an eq.-27 group counts as at it); runs elsewhere are
  named in the note, and a coefficient without a run at ``rho_ref`` is not determined (the
  note says so). ``rho_ref`` is the density where the most of {transients, cessations,
  eq.-27 densities} lie (ties: the transients'; :func:`comparisons.material_gauge.
  reference_phi`). Then ``b(rho_ref) = eta1 / (R_T rho_ref)`` (eq. ath-f);
* ``Delta_c`` (a strain: no gauge) and ``lam`` from the same transients at ``rho_ref``: with
  several, ``lam`` and the strain ratio ``r = u_c / Delta_c`` are each averaged and ``Delta_c
  = 1 / (lam r)``, so that the material's ``u_c / Delta_c``, which fixes ``mu1 = pi_c / P_c``
  (:func:`gsh_model.critical.mu1_of_strain_ratio`), is the runs' mean (``lambda f`` and
  ``Delta_c`` are ~-1 correlated within a run: averaged apart they need not keep it);
  without a transient at ``rho_ref``, the transients elsewhere (``Delta_c`` is a material
  constant of ``gsh_model.Material``);
* ``b0``, ``b1``, ``a`` (the shape of ``b(rho)``) and ``xi_T`` are not determined here; a
  scene gives them (keeping ``b(rho_ref)``, or the gauge moves).

Several runs (or Gammas) of one coefficient are combined by the inverse-variance weighted
mean, its error scaled by the Birge ratio ``sqrt(chi^2/dof)`` where that exceeds 1
(:mod:`comparisons.averaging`); the note gives ``chi^2/dof``.

Checks of the gauge's consequences, reported beside the table: ``c_T = eta1 / (3 R_T rho)``
(steady ``T_k = c_T v_s^2``) and ``mu1 = pi_c / P_c`` from ``u_c / Delta_c``.

Intervals: the profile-likelihood 2-sigma intervals of the 3b-6 fit for ``B`` (hence
``B0``, with ``rho_lp``, ``rho_cp`` held at their values) and ``Delta_c`` where one run fixes
them, and of the compaction fit for ``phi_lp`` (hence ``rho_lp``) where one Gamma fixes it;
``value -+ 2 error`` (linearised) elsewhere (several runs or Gammas averaged), the table says
which.
"""

from __future__ import annotations

import math
from dataclasses import asdict
from pathlib import Path
from typing import Any

from gsh_model.critical import mu1_of_strain_ratio, steady_T_k_coefficient
from gsh_model.material import B_OVER_A_PAPER, Material
from gsh_model.toml_io import dumps
from workbench.core.atomic import atomic_write

from .material_gauge import PHI_TOLERANCE, Reference, reference, split
from .material_params import (
    ASSUMED,
    DERIVED,
    DETERMINED,
    MAX_RELATIVE_ERROR,
    NEEDS,
    NOT_DETERMINED,
    Parameter,
    finite,
    linearised,
    noted,
)
from .material_rows import (
    b0_row,
    b_transient_row,
    density_rows,
    eta1_row,
    r_t_row,
    transient_rows,
)
from .material_shape import b_shape_rows
from .thresholds import P_FAIL


def fit_material(summary: dict[str, Any], rho_p: float | None,
                 phi_tol: float = PHI_TOLERANCE) -> dict[str, Parameter]:
    """The identifiability table of a fit summary (:func:`comparisons.report.run_fits`) for
    grains of density ``rho_p`` (kg/m^3; None: no density can be given in kg/m^3, and what
    needs one is not determined); runs within ``phi_tol`` (packing fraction) of ``rho_ref``
    count as at it. Keys: the ``Material`` coefficients, then derived rows (``f``,
    ``rho_ref``, ``B_transient``, ``strain_ratio``, ``b_ref``, ``alpha1``) and checks
    (``check_*``)."""
    tr = [t for t in summary.get("transients") or [] if finite(t.get("B"))]
    # a 3b-6 fit its own goodness of fit rejects gives the material nothing (review of
    # 2026-12-24: lam1 and u_c/Delta_c had come from two such fits, unflagged)
    rejected = [t for t in tr if finite(t.get("gof_p")) and t["gof_p"] < P_FAIL]
    tr = [t for t in tr if t not in rejected]
    left_out = "" if not rejected else (
        "left out: the 3b-6 fit(s) of run(s) " + ", ".join(
            f"{t['run_id']} (p = {t['gof_p']:.2g})" for t in rejected)
        + ", inconsistent with their noise model")
    taps = [c for c in summary.get("compaction") or [] if finite(c.get("phi_cp"))
            and finite(c.get("phi_cp_err")) and finite(c.get("phi_lp_err"))]
    ces = [c for c in summary.get("cooling") or [] if finite(c.get("tau_gsh"))
           and finite(c.get("tau_gsh_err"))]
    eq27 = [r for r in summary.get("eq27") or [] if finite(r.get("e_s"))
            and finite(r.get("e_s_err"))]
    dens = rho_p if finite(rho_p) else None
    out = density_rows(taps, dens, bool(summary.get("compaction_shared")))
    # ---- the gauge: f(rho_ref) = 1, at the density where the most runs were measured
    ref = reference(tr, ces, eq27, phi_tol)
    ref_phi = ref.phi if ref is not None else None
    rho_ref = ref_phi * dens if ref_phi is not None and dens else None
    out["f"] = Parameter("f", ASSUMED, "", 1.0, observable="",
                         note="the unit of T_g: f(rho_ref) = 1, i.e. T_g = v_s in steady shear"
                              f" at rho_ref = {rho_ref:.6g} kg/m^3 (phi {ref_phi:.4g}); runs "
                              f"within {phi_tol:g} of that phi count as at it"
                         if rho_ref else "the unit of T_g: f(rho_ref) = 1")
    if rho_ref:
        used = [f"{len(split(rows, ref, phi_tol)[0])} of {len(rows)} {what}"
                for rows, what in ((tr, "transients"), (ces, "cessations"),
                                   (eq27, "eq.-27 densities"))]
        out["rho_ref"] = Parameter("rho_ref", ASSUMED, "kg/m^3", rho_ref, phi=ref_phi, note=(
            "the density of the gauge f(rho_ref) = 1: where the most of {transients, "
            "cessations, eq.-27 densities} lie within the tolerance, measured phi against "
            "measured phi (an eq.-27 density: the mean of its runs'; a run of an eq.-27 group "
            "counts as at it; ties: the transients'); there: " + ", ".join(used)))
    b_over_a = tr[0].get("B_over_A") if tr else None
    out["B_over_A"] = Parameter("B_over_A", ASSUMED, "", b_over_a or B_OVER_A_PAPER,
                                note=f"the paper's B/A = {B_OVER_A_PAPER:.4g}, assumed by the "
                                     "3b-6 fit; a run that separates shear from "
                                     "compressional stiffness (e.g. the elastic response to a "
                                     "small strain reversal) would determine it")
    out["B0"] = b0_row(tr, out["rho_lp"], out["rho_cp"], dens)
    out["B_transient"] = b_transient_row(tr, ref, phi_tol)
    out.update(transient_rows(tr, ref, phi_tol))
    if left_out:
        for name in ("B0", "B_transient", "lam", "lam1", "Delta_c", "strain_ratio"):
            if name in out:
                noted(out[name], left_out)
    out["R_T"] = r_t_row(ces, ref, phi_tol)
    out["eta1"] = eta1_row(eq27, ref, phi_tol)
    # ---- b(rho): its value at rho_ref follows from the gauge; its shape does not
    have = all(out[k].status == DETERMINED for k in ("eta1", "R_T")) and rho_ref
    if have:
        b_ref = out["eta1"].value / (out["R_T"].value * rho_ref)
        rel = math.hypot(out["eta1"].error / out["eta1"].value,
                         out["R_T"].error / out["R_T"].value)
        out["b_ref"] = linearised(Parameter(
            "b_ref", DERIVED, "Pa s^2 m^3/kg", b_ref, b_ref * rel,
            observable="b(rho_ref) = eta1 / (R_T rho_ref f^2) (eq. ath-f)",
            note="a scene's b0, b1, a must keep b(rho_ref) at this value, or f(rho_ref) != 1 "
                 "and lam, lam1, R_T, eta1 no longer mean what was fitted"))
    out.update(b_shape_rows(eq27, out["rho_cp"], out.get("b_ref"), rho_ref, dens))
    out["xi_T"] = Parameter("xi_T", NOT_DETERMINED, "m", note=(
        "a flow with a T_g gradient (a shear band at a wall, or a 1D column), fitted by the 1D "
        "gsh_model"))
    out["dilatancy_stress"] = Parameter("dilatancy_stress", ASSUMED, "", None,
                                        note="False: the paper's minimal model")
    out["alpha1"] = Parameter("alpha1", DERIVED, "", note=(
        "from Delta_c (alpha1 = Delta_c lam1 lam f^2); the material is written with Delta_c"))
    tr_at_ref = bool(split(tr, ref, phi_tol)[0])
    out.update(_checks(summary, out, ref, dens, b_over_a or B_OVER_A_PAPER, phi_tol,
                       tr_at_ref))
    return out


def _checks(summary: dict[str, Any], out: dict[str, Parameter], ref: Reference | None,
            dens: float | None, b_over_a: float, tol: float, tr_at_ref: bool
            ) -> dict[str, Parameter]:
    """Checks of the gauge's consequences: steady ``c_T`` (at ``rho_ref``, else the nearest
    eq.-27 density) and ``mu1`` at ``rho_ref``, each at the measured phi of its eq.-27 row."""
    checks: dict[str, Parameter] = {}
    c_T = [r for r in summary.get("eq27") or [] if finite(r.get("c_T"))
           and finite(r.get("c_T_err"))]
    if "b_ref" in out and c_T and ref is not None:
        row = min(split(c_T, ref, tol)[0] or c_T, key=lambda r: abs(r["phi"] - ref.phi))
        pred = steady_T_k_coefficient(out["eta1"].value, out["R_T"].value, row["phi"] * dens)
        pe = pred * out["b_ref"].error / out["b_ref"].value
        checks["check_c_T"] = Parameter(
            "check_c_T", DERIVED, "", row["c_T"], row["c_T_err"],
            observable=f"steady T_k = c_T v_s^2 at phi {row['phi']:g}", phi=row["phi"],
            note=f"predicted eta1 / (3 R_T rho) = {pred:.4g} +- {pe:.2g}; z = "
                 f"{(row['c_T'] - pred) / math.hypot(row['c_T_err'], pe):.2f}")
    rows = [r for r in split(summary.get("eq27") or [], ref, tol)[0]
            if finite(r.get("pi_c")) and finite(r.get("P_c")) and r["P_c"] > 0]
    r = out.get("strain_ratio")
    if rows and r is not None and tr_at_ref:
        row = min(rows, key=lambda x: abs(x["phi"] - ref.phi))
        pred = mu1_of_strain_ratio(r.value, b_over_a)
        checks["check_mu1"] = Parameter(
            "check_mu1", DERIVED, "", row["pi_c"] / row["P_c"],
            observable=f"pi_c / P_c (sigma_s / P) from eq. 27 at phi {row['phi']:g}",
            phi=row["phi"],
            note=f"predicted from the transients' u_c / Delta_c = {r.value:.4g}: {pred:.4g}")
    return checks


def material_values(params: dict[str, Parameter]) -> dict[str, Any]:
    """The ``[material]`` table: the Material coefficients that are determined or fixed by
    assumption (never a default for what is not determined)."""
    fields = Material.__dataclass_fields__
    out: dict[str, Any] = {}
    for name, p in params.items():
        if name in fields and p.status in (DETERMINED, ASSUMED):
            out[name] = False if name == "dilatancy_stress" else float(p.value)
    return out


def write_material(summary: dict[str, Any], rho_p: float | None, out: str | Path
                   ) -> list[str]:
    """``material.toml``, ``identifiability.csv`` and ``identifiability.md`` in ``out``;
    returns their paths."""
    import pandas as pd

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    params = fit_material(summary, rho_p)
    values = material_values(params)
    missing = [n for n, f in Material.__dataclass_fields__.items()
               if n not in values and n not in ("alpha1",) and
               not (n == "Delta_c" and "alpha1" in values)]
    header = ("A GSH material fitted to DEM runs (workbench fit --material); read by "
              "gsh_model.Material.from_toml.\n"
              "[material] holds only what the data determine or an assumption fixes; "
              "[parameters.<name>] says which, with errors,\nintervals (2 sigma) and the "
              "observable. Not determined here: " + (", ".join(missing) or "none") +
              " -- give them as overrides\n(a scene's [material] table next to file = ...).")
    comments = {n: f"{p.status}: {p.observable or p.note}"[:120] for n, p in params.items()
                if n in values}
    text = dumps({"material": values, "parameters": {n: p.toml() for n, p in params.items()}},
                 comments={("material", k): v for k, v in comments.items()}, header=header)
    paths = [out / "material.toml", out / "identifiability.csv", out / "identifiability.md"]
    atomic_write(paths[0], text)
    rows = [asdict(p) for p in params.values()]
    table = pd.DataFrame(rows)
    atomic_write(paths[1], table.to_csv(index=False))

    def cell(x, fmt=".4g"):
        return "" if x is None or (isinstance(x, float) and not math.isfinite(x)) else \
            (format(x, fmt) if isinstance(x, float) else str(x))

    lines = ["| parameter | status | value | error | 2-sigma interval | units | observable | "
             "assumption / needs / note |", "|---|---|---|---|---|---|---|---|"]
    for p in params.values():
        interval = f"[{cell(p.low)}, {cell(p.high)}] ({p.interval})" if p.low is not None \
            else ""
        lines.append(f"| {p.name} | {p.status} | {cell(p.value)} | {cell(p.error, '.2g')} | "
                     f"{interval} | {p.units} | {p.observable} | {p.note} |")
    atomic_write(paths[2], "\n".join(lines) + "\n")
    return [str(p) for p in paths]




def rho_p_of(folder: str | Path) -> float | None:
    """The grain density of the runs fitted in ``folder`` (its ``results.csv``, the median of
    ``rho_p``), None without one."""
    import pandas as pd

    path = Path(folder) / "results.csv"
    if not path.exists():
        return None
    col = pd.read_csv(path).get("rho_p")
    return float(col.median()) if col is not None and col.notna().any() else None


def write_materials(summary: dict[str, Any], out: str | Path) -> list[str]:
    """:func:`write_material` for a fit summary, once per flow where the runs were fitted
    apart (``summary["flows"]``, each in ``out/<flow>/``), else once in ``out``. The tapping
    has no geometry and is fitted once for every flow (``summary["compaction"]``): each
    flow's material gets it (``rho_cp``, ``rho_lp``, hence ``B0``) unless the flow has a
    compaction fit of its own."""
    out = Path(out)
    files: list[str] = []
    shared = summary.get("compaction") or []
    for flow, sub in (summary.get("flows") or {}).items():
        if shared and not sub.get("compaction"):
            sub = {**sub, "compaction": shared, "compaction_shared": True}
        files += write_material(sub, rho_p_of(out / flow), out / flow)
    if not summary.get("flows"):
        files += write_material(summary, rho_p_of(out), out)
    return files


__all__ = ["ASSUMED", "DERIVED", "DETERMINED", "MAX_RELATIVE_ERROR", "NEEDS", "NOT_DETERMINED",
           "PHI_TOLERANCE", "Parameter", "fit_material", "material_values", "rho_p_of",
           "write_material", "write_materials"]
