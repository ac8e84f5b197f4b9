"""Write the predictions of held-out runs: ``predictions.csv``/``.md`` (one row per run and
quantity: GSH value and predictive error, DEM value and error, z; or *not predicted* and why;
or *no DEM error*: the GSH and DEM values without a z, :mod:`comparisons.predict_unscored`),
``series.csv`` (every point of every series), ``verdicts.md`` (one line per claim),
``predict.json`` and one plot per run (``plots/<run>.png``, :mod:`comparisons.predict_plots`:
each series, DEM with its error band and GSH with its own, and the scalar quantities as
value / DEM value). All files are written atomically.

A series (start-up along ``eps_s``, cessation along ``t_s``) has one row per quantity in
``predictions.csv``: ``gsh``, ``gsh_err``, ``dem``, ``dem_err`` and ``z`` are those of its
*last point* (``values_at = "last point"``, at the abscissa ``x``, whose name and units
``x_name`` gives: ``eps_s`` the bulk strain, ``t_s`` s since the walls stopped), ``z_rms``
and ``z_max`` summarise every one of its ``n_points``; ``series.csv`` holds the points. A
scalar row leaves ``x_name``, ``x`` and ``values_at`` empty. ``predictions.md`` shows the
same with the column ``at`` ("last of 120: eps_s = 6.1" for a series).
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from workbench.core.atomic import atomic_csv, atomic_write

from .predict_eval import LAST_POINT, PREDICTED, Prediction
from .predict_plots import plot_run
from .predict_unscored import NO_DEM_ERROR

#: the statuses with a GSH value to show beside the DEM's (with a z, or without one)
COMPARED = (PREDICTED, NO_DEM_ERROR)

#: ``error_method``: how ``gsh_err`` was made (Monte Carlo or linearised,
#: :func:`comparisons.predict_eval.evaluate`); ``material``: the file that predicted the row
#: (tapping beside a fit of several flows: the fit's ``fits.json``, whose compaction was
#: fitted once for all flows)
#: (``x_name``, ``x``, ``values_at``: a series' last point, module docstring)
COLUMNS = ["run_id", "protocol", "in_fit", "quantity", "units", "convention", "status", "gsh",
           "gsh_err", "dem", "dem_err", "z", "values_at", "x_name", "x", "n_points", "z_rms",
           "z_max", "reason", "material", "error_method"]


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
            "dem", "dem_err", "z", "at", "z_rms", "reason"]
    lines = ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
    for _, r in df.iterrows():
        cells = {c: _cell(r[c]) for c in cols if c != "at"}
        cells["at"] = (f"last of {int(r['n_points'])}: {r['x_name']} = {_cell(r['x'])}"
                       if r.get("values_at") == LAST_POINT else "")
        lines.append("| " + " | ".join(md_cell(cells[c]) for c in cols) + " |")
    return "\n".join(lines) + "\n"


def verdict_lines(verdicts: list[dict[str, str]]) -> list[str]:
    """One line per claim: ``claim: STATUS -- verdict [missing: ...]``."""
    return [f"{v['claim']}: {v['status'].upper()} -- {v['verdict']}"
            + (f" [missing: {v['missing']}]" if v.get("missing") else "") for v in verdicts]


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
