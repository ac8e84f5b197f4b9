"""A fitted GSH material: the coefficients of ``gsh_model.Material`` that a DEM sweep
determines, each with its standard error, its interval and the observable that fixed it, and
an identifiability table that says, per coefficient, ``determined``, ``fixed by assumption``
(which) or ``not determined`` (and what run would determine it). ``workbench fit --material``
writes ``material.toml`` (read by :meth:`gsh_model.Material.from_toml`, usable in
``workbench gsh`` scenes as ``[material] file = ...``) and ``identifiability.csv``/``.md``.

What fixes what (SI units; ``rho = phi rho_p`` in kg/m^3; ``v_s = |v*_ij|``):

* ``rho_cp``, ``rho_lp`` from tapping (GSH compaction fit: ``phi_cp``, ``phi_bar``), with
  the rest pressure ``P / B0`` fixed by assuming ``B0`` = the grains' Young's modulus;
* ``B0`` from ``B(rho)`` of the start-up transients (eq. 3b-6 fit) divided by
  :func:`gsh_model.material.B_shape` at the run's density (needs ``rho_lp``, ``rho_cp``);
* ``Delta_c`` from the transients; ``B_over_A`` is the paper's value
  (``B_OVER_A_PAPER``), which the 3b-6 fit assumes;
* the scale of ``T_g`` is a gauge: every mechanical observable is unchanged by
  ``T_g -> s T_g`` with ``b -> b/s^2`` and ``R_T, eta1, lam, lam1 -> /s``. It is fixed by
  ``f(rho_ref) = 1`` (``T_g = v_s`` in steady shear at ``rho_ref``, the transients' density);
  in this gauge ``lam = lambda f`` and ``lam1 = lambda1 f`` (transients), ``R_T = 1 / (tau
  v_s0)`` (cessation: ``T_g = T_g0 / (1 + R_T T_g0 t)``, ``T_g0 = f v_s0``), ``eta1 = e_s``
  (eq. 27: ``e_s = eta1 f``), and ``b(rho_ref) = eta1 / (R_T rho_ref)`` (eq. ath-f);
* ``b0``, ``b1``, ``a`` (the shape of ``b(rho)``) and ``xi_T`` are not determined here; a
  scene gives them (keeping ``b(rho_ref)``, or the gauge moves).

Checks of the gauge's consequences, reported beside the table: ``c_T = eta1 / (3 R_T rho)``
(steady ``T_k = c_T v_s^2``) and ``mu1 = pi_c / P_c`` from ``u_c / Delta_c``
(:func:`gsh_model.critical.mu1_of_strain_ratio`).

Intervals: the profile-likelihood 2-sigma intervals of the 3b-6 fit for ``B`` (hence
``B0``, with ``rho_lp``, ``rho_cp`` held at their values) and ``Delta_c`` where one run fixes
them, and of the compaction fit for ``phi_lp`` (hence ``rho_lp``) where one Gamma fixes it;
``value -+ 2 error`` (linearised) elsewhere (several runs or Gammas averaged), the table says
which.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np

from gsh_model.critical import mu1_of_strain_ratio
from gsh_model.material import B_OVER_A_PAPER, B_shape, Material
from gsh_model.toml_io import dumps
from workbench.core.atomic import atomic_write

DETERMINED, ASSUMED, NOT_DETERMINED, DERIVED = ("determined", "fixed by assumption",
                                                "not determined", "derived")


@dataclass
class Parameter:
    """One row of the identifiability table. ``low``/``high``: the 2-sigma interval
    (``interval`` says how it was made); ``note``: the assumption (``fixed by assumption``),
    what run would determine it (``not determined``), or how it follows from the data."""

    name: str
    status: str
    units: str
    value: float | None = None
    error: float | None = None
    low: float | None = None
    high: float | None = None
    interval: str = ""
    observable: str = ""
    note: str = ""

    def toml(self) -> dict[str, Any]:
        """The ``[parameters.<name>]`` table (no None values: TOML has none)."""
        out: dict[str, Any] = {"status": self.status, "units": self.units}
        for k in ("value", "error"):
            if getattr(self, k) is not None:
                out[k] = float(getattr(self, k))
        if self.low is not None and self.high is not None:
            out["interval_2sigma"] = [float(self.low), float(self.high)]
            out["interval"] = self.interval
        if self.observable:
            out["observable"] = self.observable
        key = {ASSUMED: "assumption", NOT_DETERMINED: "needs"}.get(self.status, "note")
        if self.note:
            out[key] = self.note
        return out


def _ok(x) -> bool:
    return x is not None and isinstance(x, (int, float)) and math.isfinite(x)


def _wmean(values, errors) -> tuple[float, float]:
    """Inverse-variance weighted mean and its error."""
    v, e = np.asarray(values, dtype=float), np.asarray(errors, dtype=float)
    w = 1.0 / e**2
    return float(np.sum(w * v) / np.sum(w)), float(1.0 / np.sqrt(np.sum(w)))


def _linear(p: Parameter) -> Parameter:
    p.low, p.high, p.interval = p.value - 2 * p.error, p.value + 2 * p.error, "linearised"
    return p


#: a fitted coefficient whose standard error exceeds this fraction of its value is reported
#: as not determined (its 2-sigma interval would reach zero or beyond)
MAX_RELATIVE_ERROR = 0.5

#: what run would determine each coefficient the data left unresolved
NEEDS = {
    "rho_cp": "tapping runs (kind tapping) compacting towards phi_cp",
    "rho_lp": "tapping runs that start looser (phi0 nearer phi_bar) or run longer: phi_bar "
              "is fixed by the early, slow part of the compaction",
    "B0": "start-up transients (shear from rest, I <= 0.02) and tapping runs (rho_bar, rho_cp)",
    "Delta_c": "start-up transients (shear from rest) at I <= 0.02",
    "lam": "start-up transients (shear from rest) at I <= 0.02",
    "lam1": "start-up transients (shear from rest) at I <= 0.02",
    "R_T": "cessation runs (shear, then the walls stop)",
    "eta1": "steady shear at rates high enough that e_s v_s^2 stands out of the noise of "
            "sigma_s (eq. 27)",
}


def _resolved(p: Parameter) -> Parameter:
    """``p`` itself, or ``not determined`` when its error is too large (see
    :data:`MAX_RELATIVE_ERROR`), keeping the unresolved value and error in the note."""
    if p.status == DETERMINED and not (p.value and p.error is not None and
                                       p.error <= MAX_RELATIVE_ERROR * abs(p.value)):
        return Parameter(p.name, NOT_DETERMINED, p.units, observable=p.observable,
                         note=f"the data do not resolve it ({p.value:.3g} +- {p.error:.2g}); "
                              + NEEDS.get(p.name, ""))
    return p


#: what the synthetic tests measured for the tapping intervals (tests/test_fits_gsh.py:
#: GSH compaction data made by gsh_model, 30 taps, the fit's own noise model)
TAP_COVERAGE = {
    "phi_cp": "the 2-sigma profile-likelihood interval of phi_cp covers the truth in "
              "91-96 % of synthetic tests (the linearised one in 89-96 %)",
    "phi_cp_linear": "per Gamma the linearised 2-sigma intervals of phi_cp cover the truth in "
                     "89-96 % of synthetic tests (the profile ones in 91-96 %)",
    "phi_lp": "the 2-sigma profile-likelihood interval of phi_lp covers the truth in 98-99 % "
              "of synthetic tests (the linearised one in only 85-86 %)",
    "phi_lp_linear": "per Gamma the linearised 2-sigma intervals of phi_lp cover the truth in "
                     "only 85-86 % of synthetic tests (the profile ones in 98-99 %)",
}


def fit_material(summary: dict[str, Any], rho_p: float | None) -> dict[str, Parameter]:
    """The identifiability table of a fit summary (:func:`comparisons.report.run_fits`) for
    grains of density ``rho_p`` (kg/m^3; None: no density can be given in kg/m^3, and what
    needs one is not determined). Keys: the ``Material`` coefficients, then derived rows
    (``f``, ``b(rho_ref)``, ``alpha1``) and checks (``check_*``)."""
    out: dict[str, Parameter] = {}
    tr = [t for t in summary.get("transients") or [] if _ok(t.get("B"))]
    taps = [c for c in summary.get("compaction") or [] if _ok(c.get("phi_cp"))
            and _ok(c.get("phi_cp_err")) and _ok(c.get("phi_lp_err"))]
    ces = [c for c in summary.get("cooling") or [] if _ok(c.get("tau_gsh"))
           and _ok(c.get("tau_gsh_err"))]
    eq27 = [r for r in summary.get("eq27") or [] if _ok(r.get("e_s")) and _ok(r.get("e_s_err"))]
    dens = rho_p if _ok(rho_p) else None

    # ---- densities from tapping
    assumed = "with P/B0 fixed by B0 = the grains' Young's modulus (an assumption)"
    for name, key, what in (("rho_cp", "phi_cp", "end point phi_cp"),
                            ("rho_lp", "phi_lp", "phi_lp from phi_bar (eq. 2b-4)")):
        if taps and dens:
            v, e = _wmean([c[key] for c in taps], [c[f"{key}_err"] for c in taps])
            p = Parameter(name, DETERMINED, "kg/m^3", v * dens, e * dens,
                          observable=f"tapping: GSH compaction fit, {what}, "
                                     f"{len(taps)} Gamma(s)",
                          note=f"{assumed}; {TAP_COVERAGE[key]}")
            if len(taps) == 1 and _ok(taps[0].get(f"{key}_lo")) and \
                    _ok(taps[0].get(f"{key}_hi")):
                p.low, p.high = taps[0][f"{key}_lo"] * dens, taps[0][f"{key}_hi"] * dens
                p.interval = "profile likelihood"
                out[name] = _resolved(p)
            else:
                if len(taps) > 1:
                    p.note = (f"{assumed}; the linearised interval of the weighted mean of "
                              f"{len(taps)} Gammas (one Gamma's profile interval does not "
                              f"average): {TAP_COVERAGE[key + '_linear']}")
                out[name] = _resolved(_linear(p))
        else:
            out[name] = Parameter(name, NOT_DETERMINED, "kg/m^3", note=(
                "tapping runs (kind tapping) compacting towards phi_cp" if not taps else
                "the grain density rho_p (a results table)"))
    # ---- the gauge: f(rho_ref) = 1
    ref_phi = tr[0]["phi"] if tr else (ces[0]["phi"] if ces else
                                       (eq27[len(eq27) // 2]["phi"] if eq27 else None))
    rho_ref = ref_phi * dens if ref_phi is not None and dens else None
    out["f"] = Parameter("f", ASSUMED, "", 1.0, observable="",
                         note="the unit of T_g: f(rho_ref) = 1, i.e. T_g = v_s in steady shear"
                              f" at rho_ref = {rho_ref:.6g} kg/m^3 (phi {ref_phi:.4g})"
                         if rho_ref else "the unit of T_g: f(rho_ref) = 1")
    if rho_ref:
        out["rho_ref"] = Parameter("rho_ref", ASSUMED, "kg/m^3", rho_ref,
                                   note="the density of the gauge f(rho_ref) = 1: the "
                                        "transients', else the cessation runs', else the "
                                        "middle eq.-27 density")
    # ---- transients: B0, Delta_c, lam, lam1
    b_over_a = tr[0].get("B_over_A") if tr else None
    out["B_over_A"] = Parameter("B_over_A", ASSUMED, "", b_over_a or B_OVER_A_PAPER,
                                note=f"the paper's B/A = {B_OVER_A_PAPER:.4g}, assumed by the "
                                     "3b-6 fit; a run that separates shear from "
                                     "compressional stiffness (e.g. the elastic response to a "
                                     "small strain reversal) would determine it")
    if tr and all(out[k].status == DETERMINED for k in ("rho_cp", "rho_lp")):
        lp, cp = out["rho_lp"], out["rho_cp"]
        shapes = [B_shape(t["phi"] * dens, lp.value, cp.value) for t in tr]
        if all(np.isfinite(s) and s > 0 for s in shapes):
            vals, errs, rel_shape = [], [], []
            for t, s in zip(tr, shapes, strict=True):
                rho = t["phi"] * dens
                # the shape's error from rho_lp and rho_cp (taken as independent)
                d_lp = (B_shape(rho, lp.value + 1e-6 * lp.value, cp.value) - s) / (1e-6 * lp.value)
                d_cp = (B_shape(rho, lp.value, cp.value - 1e-6 * cp.value) - s) / (-1e-6 * cp.value)
                rs = math.hypot(d_lp * lp.error, d_cp * cp.error) / s
                rel_shape.append(rs)
                vals.append(t["B"] / s)
                errs.append(t["B"] / s * math.hypot(t["B_err"] / t["B"], rs))
            v, e = _wmean(vals, errs)
            p = Parameter("B0", DETERMINED, "Pa", v, e,
                          observable=f"start-up transients (eq. 3b-6): B(rho), {len(tr)} "
                                     "run(s), over B_shape(rho; rho_lp, rho_cp) from tapping",
                          note="the error includes rho_lp's and rho_cp's (as independent); "
                               f"B/A = {B_OVER_A_PAPER:.4g} assumed by the 3b-6 fit")
            t0 = tr[0]
            if len(tr) == 1 and _ok(t0.get("B_lo")) and rel_shape[0] < 0.1 * t0["B_err"] / t0["B"]:
                p.low, p.high = t0["B_lo"] / shapes[0], t0["B_hi"] / shapes[0]
                p.interval = "profile likelihood of B (B_shape's error negligible)"
                out["B0"] = _resolved(p)
            else:
                out["B0"] = _resolved(_linear(p))
        else:
            out["B0"] = Parameter("B0", NOT_DETERMINED, "Pa", note="the transients' density "
                                  "lies outside rho_bar < rho < rho_cp of the tapping fit")
    else:
        out["B0"] = Parameter("B0", NOT_DETERMINED, "Pa", note=(
            "start-up transients (kind shear with transients) at I <= 0.02" if not tr else
            "tapping runs that determine rho_lp and rho_cp (rho_bar, rho_cp of B(rho)); the "
            "transients alone give B = "
            f"{tr[0]['B']:.4g} Pa at phi {tr[0]['phi']:.4g}"))
    for name, key, units, what in (("Delta_c", "Delta_c", "", "Delta_c"),
                                   ("lam", "lambda_f", "", "lambda f (= lam in the gauge)"),
                                   ("lam1", "lambda1_f", "", "lambda1 f (= lam1 in the gauge)")):
        if tr:
            v, e = _wmean([t[key] for t in tr], [t[f"{key}_err"] for t in tr])
            p = Parameter(name, DETERMINED, units, v, e,
                          observable=f"start-up transients (eq. 3b-6): {what}, {len(tr)} "
                                     "run(s)")
            if name == "Delta_c" and len(tr) == 1 and _ok(tr[0].get("Delta_c_lo")):
                p.low, p.high = tr[0]["Delta_c_lo"], tr[0]["Delta_c_hi"]
                p.interval = "profile likelihood"
                out[name] = _resolved(p)
            else:
                out[name] = _resolved(_linear(p))
            if name != "Delta_c" and out[name].status == DETERMINED:  # else: what it needs
                out[name].note = "in the gauge f(rho_ref) = 1; the same f at every density " \
                                 "is assumed where several runs are averaged"
        else:
            out[name] = Parameter(name, NOT_DETERMINED, units,
                                  note="start-up transients (shear from rest) at I <= 0.02")
    # ---- cessation: R_T
    if ces:
        vals = [1.0 / (c["tau_gsh"] * c["shear_rate_measured"] / math.sqrt(2)) for c in ces]
        errs = [v * c["tau_gsh_err"] / c["tau_gsh"] for v, c in zip(vals, ces, strict=True)]
        v, e = _wmean(vals, errs)
        out["R_T"] = _resolved(_linear(Parameter(
            "R_T", DETERMINED, "", v, e,
            observable=f"cessation: T_k = T0 / (1 + t/tau)^2, R_T = 1 / (tau v_s0), "
                       f"{len(ces)} run(s)",
            note="in the gauge f = 1 at the cessation runs' density")))
    else:
        out["R_T"] = Parameter("R_T", NOT_DETERMINED, "",
                               note="cessation runs (shear, then the walls stop)")
    # ---- eq. 27: eta1 = e_s / f at the density nearest rho_ref
    if eq27 and ref_phi is not None:
        row = min(eq27, key=lambda r: abs(r["phi"] - ref_phi))
        out["eta1"] = _resolved(_linear(Parameter(
            "eta1", DETERMINED, "Pa s^2", row["e_s"], row["e_s_err"],
            observable=f"steady shear, eq. 27: sigma_s = pi_c + e_s v_s^2 at phi {row['phi']:g}"
                       f" ({row['n_runs']} runs), e_s = eta1 f",
            note="in the gauge f(rho_ref) = 1")))
    else:
        out["eta1"] = Parameter("eta1", NOT_DETERMINED, "Pa s^2",
                                note="steady shear at >= 3 rates at one density (eq. 27)")
    # ---- b(rho): its value at rho_ref follows from the gauge; its shape does not
    have = all(out[k].status == DETERMINED for k in ("eta1", "R_T")) and rho_ref
    b_ref = out["eta1"].value / (out["R_T"].value * rho_ref) if have else None
    if have:
        rel = math.hypot(out["eta1"].error / out["eta1"].value,
                         out["R_T"].error / out["R_T"].value)
        out["b_ref"] = _linear(Parameter(
            "b_ref", DERIVED, "Pa s^2 m^3/kg", b_ref, b_ref * rel,
            observable="b(rho_ref) = eta1 / (R_T rho_ref f^2) (eq. ath-f)",
            note="a scene's b0, b1, a must keep b(rho_ref) at this value, or f(rho_ref) != 1 "
                 "and lam, lam1, R_T, eta1 no longer mean what was fitted"))
    for name, units in (("b0", "Pa s^2 m^3/kg"), ("b1", "Pa s^2 m^6/kg^2"), ("a", "")):
        out[name] = Parameter(name, NOT_DETERMINED, units, note=(
            "the shape of b(rho) (eq. 2b-5): steady shear at >= 3 densities, from "
            "e_p / c_T = -(3/2) rho^2 d ln b / d rho; not implemented in this fit"))
    out["xi_T"] = Parameter("xi_T", NOT_DETERMINED, "m", note=(
        "a flow with a T_g gradient (a shear band at a wall, or a 1D column), fitted by the 1D "
        "gsh_model"))
    out["dilatancy_stress"] = Parameter("dilatancy_stress", ASSUMED, "", None,
                                        note="False: the paper's minimal model")
    out["alpha1"] = Parameter("alpha1", DERIVED, "", note=(
        "from Delta_c (alpha1 = Delta_c lam1 lam f^2); the material is written with Delta_c"))
    # ---- checks of the gauge's consequences
    c_T = [r for r in summary.get("eq27") or [] if _ok(r.get("c_T")) and _ok(r.get("c_T_err"))]
    if have and c_T:
        row = min(c_T, key=lambda r: abs(r["phi"] - ref_phi))
        pred = out["eta1"].value / (3.0 * out["R_T"].value * row["phi"] * dens)
        pe = pred * out["b_ref"].error / out["b_ref"].value
        out["check_c_T"] = Parameter(
            "check_c_T", DERIVED, "", row["c_T"], row["c_T_err"],
            observable=f"steady T_k = c_T v_s^2 at phi {row['phi']:g}",
            note=f"predicted eta1 / (3 R_T rho) = {pred:.4g} +- {pe:.2g}; z = "
                 f"{(row['c_T'] - pred) / math.hypot(row['c_T_err'], pe):.2f}")
    if tr and eq27:
        row = min(eq27, key=lambda r: abs(r["phi"] - tr[0]["phi"]))
        if all(_ok(row.get(k)) for k in ("pi_c", "P_c")) and row["P_c"] > 0:
            r = tr[0]["u_c"] / tr[0]["Delta_c"]
            pred = mu1_of_strain_ratio(r, b_over_a or B_OVER_A_PAPER)
            out["check_mu1"] = Parameter(
                "check_mu1", DERIVED, "", row["pi_c"] / row["P_c"],
                observable=f"pi_c / P_c (sigma_s / P) from eq. 27 at phi {row['phi']:g}",
                note=f"predicted from the transient's u_c / Delta_c = {r:.4g}: {pred:.4g}")
    return out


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
    apart (``summary["flows"]``, each in ``out/<flow>/``), else once in ``out``."""
    out = Path(out)
    files: list[str] = []
    for flow, sub in (summary.get("flows") or {}).items():
        files += write_material(sub, rho_p_of(out / flow), out / flow)
    if not summary.get("flows"):
        files += write_material(summary, rho_p_of(out), out)
    return files


__all__ = ["Parameter", "fit_material", "material_values", "rho_p_of", "write_material",
           "write_materials"]
