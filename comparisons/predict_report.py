"""Write the predictions of held-out runs: ``predictions.csv``/``.md`` (one row per run and
quantity: GSH value and predictive error, DEM value and error, z; a series gives its last
point, the rms and the largest |z|; or *not predicted* and why; or *no DEM error*: the GSH
and DEM values without a z, :mod:`comparisons.predict_unscored`), ``series.csv`` (every
point of every series), ``verdicts.md`` (one line per claim), ``predict.json`` and one plot
per run (``plots/<run>.png``: DEM with its error band, the GSH curve with its own). All
files are written atomically.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from workbench.core.atomic import atomic_csv, atomic_path, atomic_write

from .predict_eval import PREDICTED, Prediction
from .predict_unscored import NO_DEM_ERROR

#: the statuses with a GSH value to show beside the DEM's (with a z, or without one)
COMPARED = (PREDICTED, NO_DEM_ERROR)

#: horizontal offset of the GSH point beside the DEM point in the per-run bar plots
OFFSET = 0.2

#: ``material``: the file that predicted the row (tapping beside a fit of several flows: the
#: fit's ``fits.json``, whose compaction was fitted once for all flows)
COLUMNS = ["run_id", "protocol", "in_fit", "quantity", "units", "convention", "status", "gsh",
           "gsh_err", "dem", "dem_err", "z", "x", "n_points", "z_rms", "z_max", "reason",
           "material"]


def prediction_table(preds: list[Prediction]) -> pd.DataFrame:
    """One row per run and quantity, the columns of :data:`COLUMNS`."""
    rows = [p.row() for p in preds]
    df = pd.DataFrame(rows)
    for c in COLUMNS:
        if c not in df:
            df[c] = np.nan
    return df[COLUMNS]


def series_table(preds: list[Prediction]) -> pd.DataFrame:
    """Every point of the predicted series (``x`` in the units its name says: ``eps_s`` the
    bulk strain v_s t, ``t_s`` s since the walls stopped)."""
    parts = []
    for p in preds:
        if p.is_series and p.status in COMPARED:
            z = p.z if p.z is not None else np.full(len(p.x), np.nan)
            parts.append(pd.DataFrame({"run_id": p.run_id, "quantity": p.quantity,
                                       "units": p.units, "x_name": p.x_name, "x": p.x,
                                       "dem": p.dem, "dem_err": p.dem_err, "gsh": p.gsh,
                                       "gsh_err": p.gsh_err, "z": z}))
    return pd.concat(parts, ignore_index=True) if parts else pd.DataFrame()


def _cell(v: Any) -> str:
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return ""
    if isinstance(v, float):
        return f"{v:.4g}"
    return str(v)


def md_cell(text: str) -> str:
    r"""``text`` as one Markdown table cell: ``|`` escaped, line breaks as spaces.

    >>> md_cell("a | b\nc")
    'a \\| b c'
    """
    return " ".join(text.replace("|", "\\|").splitlines())


def markdown(df: pd.DataFrame) -> str:
    """The predictions table in Markdown (every cell whole, :func:`md_cell`)."""
    cols = ["run_id", "protocol", "in_fit", "quantity", "units", "status", "gsh", "gsh_err",
            "dem", "dem_err", "z", "z_rms", "reason"]
    lines = ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
    for _, r in df.iterrows():
        lines.append("| " + " | ".join(md_cell(_cell(r[c])) for c in cols) + " |")
    return "\n".join(lines) + "\n"


def verdict_lines(verdicts: list[dict[str, str]]) -> list[str]:
    """One line per claim: ``claim: STATUS -- verdict [missing: ...]``."""
    return [f"{v['claim']}: {v['status'].upper()} -- {v['verdict']}"
            + (f" [missing: {v['missing']}]" if v.get("missing") else "") for v in verdicts]


def plot_run(run_id: str, preds: list[Prediction], path: Path) -> Path | None:
    """One figure for one run: each series quantity against its abscissa (DEM with a band of
    one standard error, GSH with its own), or the scalar quantities as GSH/DEM ratios."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    series = [p for p in preds if p.is_series and p.status == PREDICTED]
    scalars = [p for p in preds if not p.is_series and p.dem is not None]
    panels = series or scalars
    if not panels:
        return None
    n = len(series) if series else 1
    fig, axes = plt.subplots(1, n, figsize=(4.2 * n, 3.4), squeeze=False,
                             layout="constrained")
    if series:
        for ax, p in zip(axes[0], series, strict=True):
            ax.fill_between(p.x, p.dem - p.dem_err, p.dem + p.dem_err, color="C0", alpha=0.3,
                            lw=0, label="DEM $\\pm 1\\sigma$")
            ax.plot(p.x, p.dem, color="C0", lw=1)
            ax.fill_between(p.x, p.gsh - p.gsh_err, p.gsh + p.gsh_err, color="C1", alpha=0.3,
                            lw=0)
            ax.plot(p.x, p.gsh, color="C1", lw=1.5, label="GSH $\\pm 1\\sigma$")
            if p.x_name == "t_s" and np.all(p.dem > 0):
                ax.set_xscale("symlog", linthresh=max(float(np.min(p.x[p.x > 0])), 1e-9)
                              if np.any(p.x > 0) else 1e-9)
                ax.set_yscale("log")
            ax.set_xlabel({"t_s": "t (s)", "eps_s": "$\\epsilon_s = v_s t$"}.get(p.x_name,
                                                                                p.x_name))
            ax.set_ylabel(f"{p.quantity} ({p.units})" if p.units else p.quantity)
            ax.set_title(f"{p.protocol}", fontsize=9)
        axes[0][0].legend(fontsize=8)
    else:
        ax = axes[0][0]
        gsh_labelled = False
        for i, p in enumerate(scalars):
            d, e = float(p.dem[0]), float(p.dem_err[0])
            ax.errorbar([i], [1.0], yerr=[e / abs(d)], fmt="o", mfc="none", color="C0",
                        capsize=3, label="DEM" if i == 0 else None)
            if p.status == PREDICTED:
                ax.errorbar([i + OFFSET], [float(p.gsh[0]) / d],
                            yerr=[float(p.gsh_err[0]) / abs(d)], fmt="s", mfc="none",
                            color="C1", capsize=3, label=None if gsh_labelled else "GSH")
                gsh_labelled = True
            else:
                ax.annotate("not predicted", (i, 1.0), rotation=90, fontsize=7,
                            xytext=(4, 4), textcoords="offset points")
        ax.set_xticks(range(len(scalars)), [p.quantity for p in scalars])
        ax.set_ylabel("value / DEM value")
        ax.set_title(f"run {run_id}: {scalars[0].protocol}", fontsize=9)
        ax.legend(fontsize=8)
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=110, format="png")
    plt.close(fig)
    return path


def write_predictions(preds: list[Prediction], verdicts: list[dict[str, str]],
                      out: str | Path, meta: dict[str, Any] | None = None,
                      plots: bool = True) -> dict[str, Any]:
    """Write every file (module docstring) into ``out``; returns the ``predict.json``
    content."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    table = prediction_table(preds)
    files = [str(atomic_csv(table, out / "predictions.csv"))]
    atomic_write(out / "predictions.md", markdown(table))
    files.append(str(out / "predictions.md"))
    ser = series_table(preds)
    if len(ser):
        files.append(str(atomic_csv(ser, out / "series.csv")))
    lines = verdict_lines(verdicts)
    atomic_write(out / "verdicts.md", "# Verdicts\n\n" + "\n".join(f"* {x}" for x in lines)
                 + "\n")
    files.append(str(out / "verdicts.md"))
    figures = []
    if plots:
        (out / "plots").mkdir(exist_ok=True)
        for run_id in dict.fromkeys(p.run_id for p in preds):
            f = plot_run(run_id, [p for p in preds if p.run_id == run_id],
                         out / "plots" / f"{run_id}.png")
            if f:
                figures.append(str(f))
    n_pred = int((table["status"] == PREDICTED).sum()) if len(table) else 0
    n_bare = int((table["status"] == NO_DEM_ERROR).sum()) if len(table) else 0
    summary = {**(meta or {}), "n_runs": int(table["run_id"].nunique()) if len(table) else 0,
               "n_quantities": int(len(table)), "n_predicted": n_pred,
               "n_no_dem_error": n_bare,
               "predictions": json.loads(table.to_json(orient="records")),
               "verdicts": verdicts, "verdict_lines": lines, "files": files + [
                   str(out / "predict.json")], "plots": figures}
    atomic_write(out / "predict.json", json.dumps(summary, indent=2, default=str) + "\n")
    return summary


__all__ = ["COLUMNS", "markdown", "md_cell", "plot_run", "prediction_table", "series_table",
           "verdict_lines", "write_predictions"]
