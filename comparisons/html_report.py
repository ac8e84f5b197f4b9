"""A fit report as one self-contained HTML page (``report.html`` beside ``fits.md``): the
headline numbers and verdicts, every plot embedded as base64 PNG, every table, the machine
and the date. No scripts, no external files: it opens anywhere and can be mailed.

>>> import tempfile
>>> with tempfile.TemporaryDirectory() as d:
...     out = Path(d)
...     _ = (out / "fits.csv").write_text("fit,aic\\nmu_I,28.4\\n")
...     page = write_html(out, {"rheology": None, "bagnold": []}, [str(out / "fits.csv")])
...     text = page.read_text()
>>> 'id="table-fits"' in text, "<td>28.4</td>" in text, "<script" in text
(True, True, False)
"""

from __future__ import annotations

import base64
import html
import math
import os
import platform
import time
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from workbench.core.atomic import atomic_write

#: the results columns shown (value ± error where the table has the error)
RESULT_COLUMNS = ["run_id", "phi_target", "phi", "shear_rate_nominal", "shear_rate_measured",
                  "P", "tau", "sigma_s", "mu", "mu_s", "I", "T_k"]
CAPTIONS = {
    "results": "Steady shear, one row per run as collected (the fits average seeded "
               "replicas); SI units.",
    "fits": "Fits across runs and per phi: value and standard error per parameter, n, "
            "reduced chi-square, AIC, BIC (mu = tau/P; mu_s = sigma_s/P).",
    "mu_per_phi": "mu1 = pi_c/P_c and mu2 = e_s/e_p per phi (sigma_s/P convention) and the "
                  "chi-square test of density independence.",
    "kinetic_pressure": "P / P_KT per run (kinetic theory, Carnahan-Starling g0).",
    "cooling": "T_k(t) = T0 / (1 + t/tau)^m after shear cessation (GSH, Haff: m = 2).",
    "local_exponents": "Local exponents per window one decade wide (x_lo-x_hi: its first and "
                       "last point): alpha of mu - mu1 ~ I^alpha (mu1 of the small-I fit), "
                       "n of T_k ~ v_s^n per phi.",
    "local_exponents_cooling": "Local cooling exponent m per window of t (tau of the "
                               "run's fit).",
    "compaction": "phi(n) per Gamma: inverse-log law and GSH compaction (AIC).",
    "transients": "eq. 3b-6 on the quasi-static constant-volume runs.",
}


def machine() -> dict[str, str]:
    """CPU model, cores, OS, Python and the numerical libraries of this machine."""
    import matplotlib
    import scipy

    from workbench.core.machine import cpu_model
    from workbench.core.version import __version__

    cpu = cpu_model()
    return {"CPU": cpu, "cores": str(os.cpu_count() or "?"), "OS": platform.platform(),
            "Python": platform.python_version(),
            "libraries": f"granular-workbench {__version__}, numpy {np.__version__}, "
                         f"scipy {scipy.__version__}, pandas {pd.__version__}, "
                         f"matplotlib {matplotlib.__version__}"}


def _num(v: Any, fmt: str = ".3g") -> str:
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "–"
    if isinstance(v, (int, float, np.floating, np.integer)) and not isinstance(v, bool):
        return f"{v:{fmt}}"
    return str(v)


def _pm(v: Any, e: Any, fmt: str = ".3g") -> str:
    """``value ± error``, the error to two significant digits and the value to the same
    decimals (``fmt`` for both when that does not fit).

    >>> _pm(0.57712, 0.00596), _pm(1234.5, 56.0), _pm(0.5, None)
    ('0.5771 ± 0.0060', '1234 ± 56', '0.5')
    """
    if e is None or v is None:
        return _num(v, fmt)
    try:
        v, e = float(v), float(e)
    except (TypeError, ValueError):
        return f"{_num(v, fmt)} ± {_num(e, fmt)}"
    if not (math.isfinite(v) and math.isfinite(e)) or e <= 0:
        return f"{_num(v, fmt)} ± {_num(e, fmt)}"
    decimals = 1 - math.floor(math.log10(e))
    if decimals < 0 or decimals > 8 or abs(v) >= 1e6:
        return f"{_num(v, fmt)} ± {_num(e, fmt)}"
    return f"{v:.{decimals}f} ± {e:.{decimals}f}"


NAMES = {"mu_I": "μ(I)", "gsh": "GSH", "inverse_log": "the inverse-log law",
         None: "no model"}


def _name(key: Any) -> str:
    return NAMES.get(key, str(key))


def _cell(v: Any) -> str:
    """A table cell as in the Markdown tables (``comparisons.tables``): floats at 4 digits."""
    if isinstance(v, float):
        return "" if math.isnan(v) else f"{v:.4g}"
    return "" if v is None else str(v)


def _fits_rows(tables: dict[str, pd.DataFrame]) -> list[str]:
    """eq. 27 against the free power law per phi, from the fits table."""
    fits = tables.get("fits")
    if fits is None or "phi" not in fits or "aic" not in fits:
        return []
    out = []
    for phi, g in fits.dropna(subset=["phi"]).groupby("phi"):
        aic = dict(zip(g["fit"], g["aic"], strict=True))
        parts = []
        for key, sym in (("pressure", "P"), ("shear", "σ_s")):
            a, b = aic.get(key), aic.get(f"{key}_power")
            if a is None or b is None or not (np.isfinite(a) and np.isfinite(b)):
                continue
            won = "eq. 27" if a < b else "the free power law"
            parts.append(f"{sym}: {won} preferred (AIC {a:.1f} for eq. 27, {b:.1f} for c v_s^n)")
        if parts:
            out.append(f"φ = {phi:g}: " + "; ".join(parts) + ".")
    return out


def _alpha(r: dict[str, Any]) -> str:
    """The small-I exponent with its window and the harness's verdict."""
    if not r.get("alpha_verdict"):
        return f"= {_pm(r.get('alpha'), r.get('alpha_err'), '.2f')}"
    lo, hi = r["alpha_window"]
    where = f"on I = {_num(lo, '.2g')}–{_num(hi, '.2g')} ({r.get('alpha_n_points')} runs)"
    if r.get("alpha") is None:
        return f"{where}: {r['alpha_verdict']}"
    within = ", ".join(_name(k) for k in r.get("alpha_within_2sigma_of") or []) or "neither law"
    return (f"= {_pm(r['alpha'], r['alpha_err'], '.2f')} {where}, validated (within 2σ of: "
            f"{within})")


def verdicts(summary: dict[str, Any], tables: dict[str, pd.DataFrame]) -> list[str]:
    """The headline numbers of a fit report as sentences (plain text)."""
    out = []
    r = summary.get("rheology")
    if r:
        bound = r.get("mu_I_at_bound") or []
        out.append(
            f"μ = τ/P against I ({r.get('n_runs')} runs): {_name(r.get('preferred'))} "
            "preferred by AIC "
            f"(μ(I) {_num(r.get('aic_mu_I'), '.1f')}, GSH μ1 + c2 I² "
            f"{_num(r.get('aic_gsh'), '.1f')}); μ(I): μ1 = {_num(r.get('mu1'))}, "
            f"μ2 = {_num(r.get('mu2'))}, I0 = {_num(r.get('I0'))}"
            + (f" ({', '.join(bound)} on a bound: not determined by the data)" if bound else "")
            + f"; small-I exponent α {_alpha(r)} (GSH: 2, μ(I): 1).")
        h = r.get("mu_hat") or {}
        if h.get("mu1") is not None:
            out.append(f"μs = σs/P against Î (gsh-mu): μ1 = {_pm(h['mu1'], h['mu1_err'])}, "
                       f"μ2 = {_pm(h['mu2'], h['mu2_err'])}, AIC "
                       f"{_num(h.get('aic_gsh_I_hat'), '.1f')}; μ(I) on the same μs: AIC "
                       f"{_num(h.get('aic_mu_I'), '.1f')}; {_name(h.get('preferred'))} preferred.")
        for d in r.get("density_independence") or []:
            if d.get("mean") is None:
                continue
            out.append(f"{d['quantity']} across {d['n_phi']} volume fractions: "
                       f"{_pm(d['mean'], d['mean_err'])}, χ² p = {_num(d['p_value'], '.2f')}: "
                       + ("consistent with density independence." if d["independent"] else
                          "not density-independent."))
    if summary.get("bagnold"):
        out.append("T_k = c v_s^n per φ: " + ", ".join(
            (f"n = {_pm(b['n'], b['n_err'], '.2f')}" if b.get("n") is not None else
             f"n: {b.get('n_verdict')}") + f" (φ {b['phi']:g})" for b in summary["bagnold"])
            + " (GSH, Bagnold: 2; validated on synthetic tables of its own rates and errors).")
    out += _fits_rows(tables)
    kin = summary.get("kinetic_pressure") or []
    if kin:
        lo = min(kin, key=lambda k: k["ratio"])
        hi = max(kin, key=lambda k: k["ratio"])
        out.append(f"P / P_KT from {_num(lo['ratio'])} (I = {_num(lo['I'])}) to "
                   f"{_num(hi['ratio'])} (I = {_num(hi['I'])}) (1 in collisional flow).")
    for c in summary.get("cooling") or []:
        m = _pm(c.get('m'), c.get('m_err'), '.2f') if c.get("m") is not None else \
            str(c.get("m_verdict"))
        out.append(f"Cessation (run {c['run_id']}, φ {c['phi']:.3f}): T_k ∝ (1 + t/τ)^-m with "
                   f"m = {m}, z(m − 2) = {_num(c.get('z_m_vs_2'), '.1f')} (GSH, Haff: 2).")
    for c in summary.get("compaction") or []:
        errs = [f"{law}: {c[f'error_{law}']}" for law in ("inverse_log", "gsh")
                if c.get(f"error_{law}")]
        out.append(f"Compaction at Γ = {c['gamma']:g}: φ {c['phi_initial']:.3f} → "
                   f"{c['phi_final']:.3f}; {_name(c.get('preferred'))} preferred"
                   + (f" (ΔAIC {c['delta_aic']:.1f})" if c.get("delta_aic") is not None else "")
                   + (f"; failed fits: {'; '.join(errs)}" if errs else "") + ".")
    for t in summary.get("transients") or []:
        out.append(f"Approach to the critical state (run {t['run_id']}, φ {t['phi']:.3f}): "
                   f"λf = {_pm(t.get('lambda_f'), t.get('lambda_f_err'), '.2g')}, λ1f = "
                   f"{_pm(t.get('lambda1_f'), t.get('lambda1_f_err'), '.2g')}.")
    if summary.get("steady_duplicates"):
        dups = summary["steady_duplicates"]
        out.append(f"{len(dups)} run(s) left out of the steady and start-up fits: each "
                   "duplicates a fitted run's steady window (a cessation run and the run of "
                   "the same scene otherwise): " + ", ".join(
                       f"{d['run_id']} (= {d['same_as']})" for d in dups) + ".")
    if summary.get("replica_groups_averaged"):
        out.append(f"{summary['replica_groups_averaged']} group(s) of seeded replicas entered "
                   "the fits as one point each (mean, error max(spread, block error)/√n).")
    return out


def _table(name: str, df: pd.DataFrame) -> str:
    head = "".join(f"<th>{html.escape(str(c))}</th>" for c in df.columns)
    body = "".join("<tr>" + "".join(f"<td>{html.escape(_cell(v))}</td>" for v in row)
                   + "</tr>" for row in df.itertuples(index=False))
    caption = html.escape(CAPTIONS.get(name, ""))
    return (f'<h3 id="table-{html.escape(name)}">{html.escape(name)}</h3>'
            f"<p class=caption>{caption}</p><div class=scroll><table><thead><tr>{head}</tr>"
            f"</thead><tbody>{body}</tbody></table></div>")


def _results(df: pd.DataFrame) -> pd.DataFrame:
    cols = [c for c in RESULT_COLUMNS if c in df.columns]
    out = pd.DataFrame({c: df[c] for c in cols})
    for c in cols:
        if f"{c}_err" in df.columns:
            out[c] = [f"{v:.4g} ± {e:.2g}" if np.isfinite(v) else "" for v, e in
                      zip(df[c], df[f"{c}_err"], strict=True)]
    return out


STYLE = """body{font-family:system-ui,sans-serif;margin:2em auto;max-width:1200px;color:#222}
h1{font-size:1.5em}h2{border-bottom:1px solid #ccc;padding-bottom:.2em;margin-top:2em}
h3{margin-bottom:.2em}.caption{color:#555;margin-top:0}
table{border-collapse:collapse;font-size:.8em}td,th{border:1px solid #ddd;padding:2px 6px;
text-align:right;white-space:nowrap}th{background:#f4f4f4}.scroll{overflow-x:auto}
figure{display:inline-block;margin:.5em}img{max-width:100%}figcaption{color:#555;font-size:.9em}
dl{display:grid;grid-template-columns:max-content auto;gap:.2em 1em}dt{font-weight:bold}"""


def write_html(out: str | Path, summary: dict[str, Any], files: list[str],
               title: str | None = None) -> Path:
    """``out/report.html`` from a fit report's summary and its files (the ``.csv`` tables
    and ``.png`` plots among them; ``out/results.csv`` when present), atomically."""
    out = Path(out)
    tables = {Path(f).stem: pd.read_csv(f) for f in files if f.endswith(".csv")
              and Path(f).is_file()}
    if (out / "results.csv").is_file():
        tables = {"results": pd.read_csv(out / "results.csv"), **tables}
    plots = [Path(f) for f in files if f.endswith(".png") and Path(f).is_file()]
    title = title or f"Fit report: {out.resolve().parent.name}/{out.name}"
    made = time.strftime("%Y-%m-%d %H:%M %Z")
    parts = [f"<!DOCTYPE html><html lang=en><head><meta charset=utf-8>"
             f"<title>{html.escape(title)}</title><style>{STYLE}</style></head><body>",
             f"<h1>{html.escape(title)}</h1><p>Written {made} by the granular workbench "
             "(<code>comparisons.report.run_fits</code>). SI units; stresses are pressure "
             "tensors, compression positive; μ = τ/P with τ = −p_xy, μs = σs/P with "
             "σs = |p*|.</p>", "<h2>Verdicts and headline numbers</h2><ul>"]
    parts += [f"<li>{html.escape(v)}</li>" for v in verdicts(summary, tables)] or \
        ["<li>no fit</li>"]
    parts.append("</ul><h2>Plots</h2>")
    for p in plots:
        data = base64.b64encode(p.read_bytes()).decode()
        parts.append(f'<figure><img alt="{html.escape(p.stem)}" '
                     f'src="data:image/png;base64,{data}"><figcaption>{html.escape(p.name)}'
                     "</figcaption></figure>")
    parts.append("<h2>Tables</h2>")
    for name, df in tables.items():
        parts.append(_table(name, _results(df) if name == "results" else df))
    parts.append("<h2>Machine</h2><dl>")
    parts += [f"<dt>{html.escape(k)}</dt><dd>{html.escape(v)}</dd>"
              for k, v in {**machine(), "date": made}.items()]
    parts.append("</dl></body></html>\n")
    path = out / "report.html"
    atomic_write(path, "".join(parts))
    return path
