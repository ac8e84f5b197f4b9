"""Collect finished jobs into tidy tables (one place; written atomically).

Each scene kind names the tables it contributes (``SceneKind.tables``: ``results``,
``cessation`` and ``transients`` for simple shear, ``tapping`` for tapping; their columns are
documented with the kind and in :mod:`comparisons.columns`); the rows of every finished job
are concatenated per table. The ``results`` rows get ``steady_group``
(:func:`workbench.pipeline.steady.steady_group`): runs whose scenes differ only in what
happens after the steady window (a cessation run and the grid run of the same scene) share
it, and the fits take their one steady state once (:mod:`comparisons.duplicates`). Beside
them, ``replicas.csv``: per group of runs that differ only in their seed, the mean, spread
and error of each observable (:func:`replica_table`).
"""

from __future__ import annotations

import logging
import math
from pathlib import Path
from typing import Any

import pandas as pd

from workbench.core.atomic import atomic_csv, atomic_path
from workbench.jobs import JobError, read_job
from workbench.kinds import get_kind
from workbench.stats import replica_mean

from .steady import steady_group

log = logging.getLogger("workbench.pipeline")

REPLICA_KEYS = ("mu", "mu_s", "P", "tau", "sigma_s", "T_k", "phi", "shear_rate_measured", "I")

#: the tables whose runs belong to one flow (engine x geometry) and are fitted per flow; the
#: others (tapping: no geometry) are fitted once
FLOW_TABLES = ("results", "cessation", "transients")


def replica_table(table: pd.DataFrame) -> pd.DataFrame:
    """Per group of seeded replicas (2 or more runs): for each observable the mean over the
    replicas, their standard deviation, the error of that mean (``_err``, the one replica
    estimator :func:`workbench.stats.replica_mean`, the error the fits use), the mean
    block-averaged error of a single run and ``spread_ratio = std / mean block error`` (1
    when the block errors tell the whole story; above 1 when the runs differ by more than
    their time averages explain, e.g. because each seed builds its own rough walls).

    >>> t = pd.DataFrame({"replica_group": ["g", "g", "g"], "run_id": ["a", "b", "c"],
    ...                   "mu": [0.4, 0.5, 0.6], "mu_err": [0.1, 0.1, 0.1]})
    >>> r = replica_table(t).iloc[0]
    >>> int(r["n_replicas"]), round(float(r["mu_std"]), 6), round(float(r["mu_spread_ratio"]), 6)
    (3, 0.1, 1.0)
    """
    rows = []
    if "replica_group" not in table:
        return pd.DataFrame()
    for key, g in table.groupby("replica_group"):
        if len(g) < 2:
            continue
        row: dict[str, Any] = {"replica_group": key, "n_replicas": len(g),
                               "run_ids": " ".join(g["run_id"])}
        for c in REPLICA_KEYS:
            if c not in g:
                continue
            errs = g[f"{c}_err"] if f"{c}_err" in g else None
            mean, err, std = replica_mean(g[c], errs)
            row.update({f"{c}_mean": mean, f"{c}_std": std, f"{c}_err": err})
            if errs is not None:
                block = float(errs.mean())
                row[f"{c}_block_err"] = block
                row[f"{c}_spread_ratio"] = std / block if block > 0 else math.nan
        rows.append(row)
    return pd.DataFrame(rows)


def gather(job_dirs: list[Path]) -> tuple[dict[str, pd.DataFrame], dict[str, Any]]:
    """The tables of the finished jobs among ``job_dirs``: name -> DataFrame (tables with no
    rows are left out), and name -> its :class:`~workbench.kinds.TableSpec`. A job that cannot
    be read is skipped with a warning, and so is a table of a job whose engine file is gone
    (e.g. the stand-in jobs of :mod:`workbench.examples`, which have no series file)."""
    parts: dict[str, list[pd.DataFrame]] = {}
    checks: dict[str, Any] = {}
    for d in job_dirs:
        try:
            job = read_job(d)
        except JobError as exc:
            log.warning("not collected: %s", exc)
            continue
        for spec in get_kind(job.kind).tables:
            try:
                rows = spec.rows(job)
            except OSError as exc:  # an engine file of a finished job is gone
                log.warning("%s: its %s rows not collected: %s", d, spec.name, exc)
                continue
            if rows is not None and len(rows) and spec.name == "results":
                rows = rows.assign(steady_group=steady_group(job.scene))
            if rows is not None and len(rows):
                parts.setdefault(spec.name, []).append(rows)
                checks.setdefault(spec.name, spec)
    out = {}
    for name, frames in parts.items():
        table = pd.concat(frames, ignore_index=True)
        spec = checks[name]
        out[name] = spec.check(table) if spec.check else table
    return out, checks


def collect(job_dirs: list[Path], out: Path) -> dict[str, str | None]:
    """Write the tables of the finished jobs among ``job_dirs`` into ``out``; return their
    paths (None for a table with no rows)."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    tables, specs = gather(job_dirs)
    paths: dict[str, str | None] = {"results": None, "results_parquet": None, "replicas": None,
                                    "tapping": None, "cessation": None, "transients": None}
    for name, table in tables.items():
        paths[name] = str(atomic_csv(table, out / f"{name}.csv"))
        if specs[name].parquet:
            try:
                with atomic_path(out / f"{name}.parquet") as tmp:
                    table.to_parquet(tmp, index=False)
                paths[f"{name}_parquet"] = str(out / f"{name}.parquet")
            except ImportError:  # no pyarrow / fastparquet: the CSV is the table
                pass
    if "results" in tables:
        reps = replica_table(tables["results"])
        if len(reps):
            paths["replicas"] = str(atomic_csv(reps, out / "replicas.csv"))
    return paths

