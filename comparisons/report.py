"""Run the fits on a results table and write tables (CSV, Markdown, LaTeX), the stored fit
reports (JSON) and plots (PNG)."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from .fitting import FitResult
from .rheology import fit_mu, fit_per_phi, phi_groups


def _cell(v: Any) -> str:
    if isinstance(v, float):
        return "" if np.isnan(v) else f"{v:.4g}"
    return str(v)


def _table(rows: list[dict[str, Any]], out: Path, name: str) -> list[str]:
    """CSV, Markdown and LaTeX versions of the same fit table (no extra dependencies)."""
    df = pd.DataFrame(rows)
    paths = [out / f"{name}.csv", out / f"{name}.md", out / f"{name}.tex"]
    df.to_csv(paths[0], index=False)
    cols = list(df.columns)
    body = [[_cell(v) for v in row] for row in df.itertuples(index=False)]
    md = ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
    md += ["| " + " | ".join(r) + " |" for r in body]
    paths[1].write_text("\n".join(md) + "\n")

    def tex(text: str) -> str:
        return text.replace("_", r"\_").replace("%", r"\%")

    lines = [r"\begin{tabular}{" + "l" * len(cols) + "}", r"\hline",
             " & ".join(tex(c) for c in cols) + r" \\", r"\hline"]
    lines += [" & ".join(tex(c) for c in r) + r" \\" for r in body]
    lines += [r"\hline", r"\end{tabular}"]
    paths[2].write_text("\n".join(lines) + "\n")
    return [str(p) for p in paths]


def _plots(df: pd.DataFrame, mu: dict[str, Any], per_phi, out: Path) -> list[str]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from .models import gsh_mu_of_I, mu_of_I

    paths: list[Path] = []

    def finish(fig, ax, name: str) -> None:
        ax.legend()
        fig.tight_layout()
        paths.append(out / name)
        fig.savefig(paths[-1], dpi=110)
        plt.close(fig)

    fig, ax = plt.subplots(figsize=(5.5, 4))
    ax.errorbar(df["I"], df["mu"], yerr=df["mu_err"], xerr=df["I_err"], fmt="o", ms=4,
                label="DEM")
    grid = np.logspace(np.log10(df["I"].min() * 0.5), np.log10(df["I"].max() * 1.5), 200)
    for name, model in (("mu_I", mu_of_I), ("gsh", gsh_mu_of_I)):
        r = mu["fits"].get(name)
        if isinstance(r, FitResult):
            ax.plot(grid, model(grid, *r.params.values()), label=f"{name} (AIC {r.aic:.1f})")
    ax.set_xscale("log")
    ax.set_xlabel("I")
    ax.set_ylabel("mu = tau / P")
    finish(fig, ax, "mu_vs_I.png")

    fig, ax = plt.subplots(figsize=(5.5, 4))
    for phi, g in phi_groups(df):
        ax.errorbar(g["v_s"], g["T_k"], yerr=g["T_k_err"], fmt="o", ms=4, label=f"phi {phi:g}")
    v = np.array([df["v_s"].min(), df["v_s"].max()])
    ax.plot(v, df["T_k"].median() * (v / df["v_s"].median()) ** 2, "k--", label="slope 2")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("v_s (1/s)")
    ax.set_ylabel("T_k (m^2/s^2)")
    finish(fig, ax, "T_k_vs_v_s.png")
    return [str(p) for p in paths]


def run_fits(df: pd.DataFrame, out: str | Path) -> dict[str, Any]:
    """All available fits; returns the JSON summary (see ``workbench fit``)."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    df.to_csv(out / "results.csv", index=False)
    mu = fit_mu(df)
    per_phi = fit_per_phi(df)
    rows, reports = [], {}
    for name, r in list(mu["fits"].items()) + [("small_I_power", mu["alpha_fit"])]:
        if isinstance(r, FitResult):
            rows.append({"fit": name, "convention": "mu = tau/P", **r.row()})
            reports[name] = r.report
        else:
            rows.append({"fit": name, "error": str(r)})
    for row in per_phi:
        for part in ("bagnold", "pressure"):
            r = row[part]
            if isinstance(r, FitResult):
                rows.append({"fit": r.model, "phi": row["phi"], **r.row()})
                reports[r.model] = r.report
            else:
                rows.append({"fit": part, "phi": row["phi"], "error": str(r)})
    tables = _table(rows, out, "fits")
    (out / "fit_reports.json").write_text(json.dumps(reports, indent=2, default=str) + "\n")
    plots = _plots(df, mu, per_phi, out)
    a = mu["alpha_fit"]
    m = mu["fits"].get("mu_I")
    summary = {
        "rheology": {
            "convention": "mu = tau/P",
            "preferred": mu.get("preferred"),
            "alpha": a.params["alpha"] if isinstance(a, FitResult) else None,
            "alpha_err": a.errors["alpha"] if isinstance(a, FitResult) else None,
            "mu1": m.params["mu1"] if isinstance(m, FitResult) else None,
            "mu2": m.params["mu2"] if isinstance(m, FitResult) else None,
            "I0": m.params["I0"] if isinstance(m, FitResult) else None,
            "aic_gsh": mu.get("aic_gsh"), "aic_mu_I": mu.get("aic_mu_I"),
            # parameters that ended on a bound are not determined by the data
            "mu_I_at_bound": m.report["at_bound"] if isinstance(m, FitResult) else None,
            "n_runs": int(len(df)),
        },
        "bagnold": [{"phi": row["phi"], "n": row["bagnold"].params["n"],
                     "n_err": row["bagnold"].errors["n"]}
                    for row in per_phi if isinstance(row["bagnold"], FitResult)],
        "tables": tables + [str(out / "fit_reports.json")], "plots": plots,
    }
    (out / "fits.json").write_text(json.dumps(summary, indent=2) + "\n")
    return summary
