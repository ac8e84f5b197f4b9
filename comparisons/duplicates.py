"""One steady state, fitted once: results rows that duplicate another's steady window.

A cessation run is the grid run of the same scene otherwise, with the walls stopped after
the averaging window: the same simulation up to there (same ``P``, ``T_k``, ... to every
digit). Both rows entering the fits would count one measurement twice (the per-phi fits'
``n_runs``, their AIC and errors change; a sweep with ``cases = [{}, {"protocol.cessation" =
true}]`` doubles every grid point). A row duplicates another when

* both have the same ``steady_group`` (collected by the workbench:
  :func:`workbench.pipeline.steady.steady_group`, scenes equal but for the cessation
  settings), or
* their steady numbers are identical: every measured value of
  :data:`comparisons.columns.WITH_ERRORS` and its error (a table without ``steady_group``).

Of each set of duplicates the row with the smallest ``mu_err`` enters (the first in the
table among equals), the others are left out of the steady fits (results) and of the
start-up fits (their ``transients`` rows are the same series); their cessation rows, which
only they have, stay. The fit summary lists them (``steady_duplicates``: ``run_id``,
``same_as``, ``by``).

>>> import pandas as pd
>>> t = pd.DataFrame({"run_id": ["grid", "ces", "other"], "steady_group": ["g", "g", "h"],
...                   "mu_err": [0.01, 0.01, 0.02]})
>>> kept, dropped = steady_duplicates(t)
>>> kept["run_id"].tolist(), dropped
(['grid', 'other'], [{'run_id': 'ces', 'same_as': 'grid', 'by': 'steady_group'}])
"""

from __future__ import annotations

import math
from typing import Any

import pandas as pd

from .columns import WITH_ERRORS


def _numbers(row: pd.Series) -> tuple | None:
    cols = [c for k in WITH_ERRORS for c in (k, f"{k}_err")]
    if not all(c in row.index for c in cols):
        return None
    return tuple(None if pd.isna(row[c]) else float(row[c]) for c in cols)


def steady_duplicates(results: pd.DataFrame) -> tuple[pd.DataFrame, list[dict[str, Any]]]:
    """``results`` without the rows that duplicate another's steady window, and one record
    per row left out (module docstring)."""
    if not len(results):
        return results, []
    order = sorted(range(len(results)), key=lambda i: (_err(results.iloc[i]), i))
    kept: dict[Any, str] = {}
    dropped: dict[int, dict[str, Any]] = {}
    for i in order:
        row = results.iloc[i]
        keys = []
        group = row.get("steady_group")
        if group is not None and not pd.isna(group):
            keys.append(("steady_group", group))
        numbers = _numbers(row)
        if numbers is not None:
            keys.append(("identical steady numbers", numbers))
        first = next((k for k in keys if k in kept), None)
        if first is not None:
            dropped[i] = {"run_id": str(row["run_id"]), "same_as": kept[first],
                          "by": first[0]}
            continue
        for k in keys:
            kept[k] = str(row["run_id"])
    keep = [i for i in range(len(results)) if i not in dropped]
    return (results.iloc[keep].reset_index(drop=True),
            [dropped[i] for i in sorted(dropped)])


def _err(row: pd.Series) -> float:
    e = row.get("mu_err")
    return float(e) if e is not None and not pd.isna(e) and math.isfinite(e) else math.inf


def drop_steady_duplicates(tables: dict[str, pd.DataFrame]
                           ) -> tuple[dict[str, pd.DataFrame], list[dict[str, Any]]]:
    """``tables`` with the steady duplicates left out of ``results`` and ``transients``
    (module docstring), and the records of those left out."""
    if "results" not in tables:
        return tables, []
    results, dropped = steady_duplicates(tables["results"])
    if not dropped:
        return tables, []
    out = dict(tables, results=results)
    ids = {d["run_id"] for d in dropped}
    if "transients" in out:
        tr = out["transients"]
        out["transients"] = tr[~tr["run_id"].astype(str).isin(ids)].reset_index(drop=True)
    return out, dropped


def aliases(dropped: list[dict[str, Any]]) -> dict[str, list[str]]:
    """Kept run id -> the run ids whose steady state it stands for."""
    out: dict[str, list[str]] = {}
    for d in dropped:
        out.setdefault(d["same_as"], []).append(d["run_id"])
    return out


__all__ = ["aliases", "drop_steady_duplicates", "steady_duplicates"]
