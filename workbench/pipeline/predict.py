"""Predict finished jobs from a fitted material (the job-directory side of
:mod:`comparisons.predict`): select the jobs of a runs directory by scene parameters, gather
their tables, pair each flow (engine x geometry) with its material, predict, judge the
claims and write the report.

A material is a ``material.toml`` written by ``workbench fit --material`` (or a sweep); the
``fits.json`` and ``results.csv`` beside it are the fit of the runs it came from (used for
the verdicts and to mark the runs that were fitted, ``in_fit``). A folder holding one
``<engine>-<geometry>/material.toml`` per flow predicts each flow's runs with its own, and
the tapping runs (fitted once for all flows: no geometry) once, into ``tapping/``, by the
compaction of the fit of all flows (:func:`predict_gathered`). Every row's ``material`` says
what predicted it.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pandas as pd

from workbench.core.fields import Refusal

from .collect import FLOW_TABLES, gather
from .select_jobs import parse_select, selected_jobs

TABLES = ("results", "transients", "cessation", "tapping")
#: the folder (and ``flows`` entry) of the tapping runs, predicted once for all flows
ONCE = "tapping"


def _flow_key(results: pd.DataFrame | None) -> pd.Series | None:
    if results is None or "engine" not in results or "geometry" not in results:
        return None
    return results["engine"].astype(str) + "-" + results["geometry"].astype(str)


def _same_flow(material: Path, flow: str) -> None:
    """Refuse a material fitted on runs of another flow (engine x geometry) than ``flow``, as
    the ``results.csv`` beside it says (a material without one is taken as given)."""
    table = material.parent / "results.csv"
    if not table.is_file():
        return
    try:
        fitted = _flow_key(pd.read_csv(table, usecols=lambda c: c in ("engine", "geometry")))
    except (OSError, ValueError):
        return
    if fitted is not None and len(fitted) and flow not in set(fitted):
        raise Refusal(f"{material} was fitted on {', '.join(sorted(set(fitted)))} runs and the "
                      f"selected runs are {flow}: give that flow's material (or the fit folder)")


def _materials(material: Path, flows: list[str]) -> dict[str, Path]:
    """flow -> material file: one file for every flow, or a folder's per-flow files."""
    if material.is_file():
        return {f: material for f in flows}
    if material.is_dir():
        per = {f: material / f / "material.toml" for f in flows}
        have = {f: p for f, p in per.items() if p.is_file()}
        if have:
            return have
        if (material / "material.toml").is_file():
            return {f: material / "material.toml" for f in flows}
        raise Refusal(f"{material}: no material.toml (nor <flow>/material.toml for "
                      f"{', '.join(flows) or 'the runs'})")
    raise Refusal(f"{material}: no such material file")


def _fit_of(material: Path) -> tuple[dict | None, pd.DataFrame | None]:
    """The fit summary and fitted results table beside a material file (None if absent)."""
    from comparisons.columns import check

    summary = train = None
    if (material.parent / "fits.json").is_file():
        try:
            summary = json.loads((material.parent / "fits.json").read_text())
        except (OSError, json.JSONDecodeError):
            summary = None
    parent = material.parent.parent / "fits.json"  # a flow's folder: the fit of all flows
    if summary is not None and "compaction" not in summary and parent.is_file():
        try:  # the sections fitted once for every flow (tapping: no geometry)
            whole = json.loads(parent.read_text())
            if (whole.get("flows") or {}).get(material.parent.name) is not None:
                summary = {**summary, "compaction": whole.get("compaction") or []}
        except (OSError, json.JSONDecodeError):
            pass
    if (material.parent / "results.csv").is_file():
        try:
            train = check(pd.read_csv(material.parent / "results.csv", dtype={"run_id": str}))
        except (ValueError, OSError):
            train = None
    return summary, train


def load_material(material: Path):
    """The fitted material of a file, checked; a bad one is a :class:`Refusal`."""
    from comparisons.fitted_material import FittedMaterial, FittedMaterialError, check_material

    try:
        fm = FittedMaterial.from_toml(material)
        check_material(fm)
    except FittedMaterialError as exc:
        raise Refusal(str(exc)) from None
    return fm


def predict_tables_with(material: Path, tables: dict[str, pd.DataFrame], out: Path,
                        plots: bool = True, meta: dict[str, Any] | None = None
                        ) -> dict[str, Any]:
    """Predict ``tables`` (one flow) from ``material``; write into ``out``."""
    from comparisons.claims import verdicts
    from comparisons.predict import predict_tables
    from comparisons.predict_report import write_predictions
    from comparisons.predict_unscored import scored_rows

    fm = load_material(material)
    if fm.rho_p is None and tables.get("results") is not None:
        fm.rho_p = float(tables["results"]["rho_p"].median())
    summary, train = _fit_of(material)
    fitted = set(train["run_id"].astype(str)) if train is not None else set()
    preds = predict_tables(fm, tables, fitted)
    for p in preds:
        p.info.setdefault("material", str(material))
    # a held-out run without the errors the verdicts weigh by is left out of them
    claims = verdicts(summary, train, preds, scored_rows(tables.get("results")), fm)
    return write_predictions(preds, claims, out, {**(meta or {}), "material": str(material),
                                                  "fit_summary": summary is not None},
                             plots=plots)


def predict_once(fit: Path, tables: dict[str, pd.DataFrame], out: Path, plots: bool = True,
                 meta: dict[str, Any] | None = None) -> dict[str, Any]:
    """The runs fitted once for all flows (tapping: no geometry) beside a fit folder ``fit``
    of several flows, into ``out``: not predicted
    (:data:`comparisons.predict.TAPPING_REASON`), judged by the compaction of the fit of all
    flows (``fit/fits.json``), which every row names as its material."""
    from comparisons.claims import compaction
    from comparisons.predict import predict_tapping
    from comparisons.predict_report import write_predictions

    source = fit / "fits.json"
    try:
        summary = json.loads(source.read_text()) if source.is_file() else None
    except (OSError, json.JSONDecodeError):
        summary = None
    preds = [p for _, g in tables["tapping"].groupby("run_id", sort=False)
             for p in predict_tapping(g)] if "tapping" in tables else []
    label = f"{source} (compaction, fitted once for all flows)"
    for p in preds:
        p.info.update(in_fit=False, material=label)
    return write_predictions(preds, [compaction(summary)], out,
                             {**(meta or {}), "material": label,
                              "fit_summary": summary is not None}, plots=plots)


def predict_gathered(tables: dict[str, pd.DataFrame], material: Path, out: Path,
                     plots: bool = True, meta: dict[str, Any] | None = None
                     ) -> dict[str, Any]:
    """Predict checked ``tables`` from ``material`` (a file, or a fit folder) into ``out``.

    One flow (engine x geometry) and one material: everything into ``out``. Runs of several
    flows, or tapping runs beside a fit folder of one material per flow: each flow's runs
    from its material into ``out/<flow>/``, and the tapping runs, which are fitted once for
    all flows (no geometry), once into ``out/tapping/`` (:func:`predict_once`; every row's
    ``material`` names what predicted it)."""
    meta = meta or {}
    key = _flow_key(tables.get("results"))
    flows = sorted(set(key)) if key is not None else ["all"]
    if material.is_file() and len(flows) > 1:
        raise Refusal(f"the selected runs span {len(flows)} flows ({', '.join(flows)}) and "
                      f"{material} is one material: --select numerics.engine=... and "
                      "geometry.boundary=..., or give the fit folder (one material per flow)")
    if material.is_file() and key is not None:
        _same_flow(material, flows[0])
    once = {k: v for k, v in tables.items() if k not in FLOW_TABLES}
    per_flow = material.is_dir() and not (material / "material.toml").is_file()
    if len(flows) == 1 and not (once and per_flow):
        mats = _materials(material, flows)
        return {**predict_tables_with(mats[flows[0]], tables, out, plots,
                                      {**meta, "flow": flows[0]}), "flows": None}
    summary: dict[str, Any] = {**meta, "flows": {}}
    flowed = {k: v for k, v in tables.items() if k in FLOW_TABLES}
    mats = _materials(material, flows) if flowed else {}
    for flow in flows if flowed else []:
        if flow not in mats:
            summary["flows"][flow] = {"error": f"no material for the flow {flow}"}
            continue
        ids = set(tables["results"].loc[key == flow, "run_id"]) if key is not None else None
        sub = {k: v[v["run_id"].isin(ids)] if ids is not None else v
               for k, v in flowed.items()}
        summary["flows"][flow] = predict_tables_with(mats[flow], sub, out / flow, plots,
                                                     {**meta, "flow": flow})
    if once:
        summary["flows"][ONCE] = predict_once(material, once, out / ONCE, plots,
                                              {**meta, "flow": "all flows"})
    return summary


def predict_runs(runs: str | Path, material: str | Path, out: str | Path = "predict",
                 select: dict[str, Any] | None = None, plots: bool = True,
                 job_dirs: list[Path] | None = None) -> dict[str, Any]:
    """Predict the finished jobs of ``runs`` (or ``job_dirs``) matching ``select`` from
    ``material`` into ``out`` (per flow in ``out/<flow>/`` when the runs span several:
    :func:`predict_gathered`). Bad input raises :class:`~workbench.core.fields.Refusal`."""
    from comparisons.columns import TableError, check

    runs, material, out = Path(runs), Path(material), Path(out)
    if not material.exists():
        raise Refusal(f"{material}: no such material file")
    if material.is_file():  # refused before any job is read
        load_material(material)
    dirs = job_dirs if job_dirs is not None else selected_jobs(runs, select or {})
    tables, _ = gather(dirs)
    tables = {k: v for k, v in tables.items() if k in TABLES}
    if not tables:
        raise Refusal(f"{runs}: the selected jobs yield no table to predict")
    try:
        if "results" in tables:
            tables["results"] = check(tables["results"])
    except TableError as exc:
        raise Refusal(str(exc)) from None
    for v in tables.values():
        v["run_id"] = v["run_id"].astype(str)
    return predict_gathered(tables, material, out, plots,
                            {"runs": str(runs), "select": select or {}})


__all__ = ["ONCE", "load_material", "parse_select", "predict_gathered", "predict_once",
           "predict_runs", "predict_tables_with", "selected_jobs"]
