"""The tidy results table the fits read: one row per run, SI units, documented here only.

Friction conventions: ``mu = tau / P`` with ``tau = -p_xy = |sigma_xy|`` (the mu(I)
literature); ``mu_s = sigma_s / P`` with ``sigma_s = |sigma*_ij|`` (the GSH paper).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd

COLUMNS = {
    "run_id": ("", "job hash (first 12 hex digits)"),
    "kind": ("", "scene kind"),
    "phi": ("", "volume fraction of the central slab"),
    "phi_target": ("", "prepared volume fraction (constant-volume runs)"),
    "shear_rate": ("1/s", "measured bulk shear rate gamma_dot"),
    "v_s": ("1/s", "|v*_ij| = gamma_dot / sqrt(2)"),
    "d": ("m", "mean grain diameter"),
    "rho_p": ("kg/m^3", "grain material density"),
    "friction": ("", "Coulomb friction coefficient of the contacts"),
    "restitution": ("", "normal restitution coefficient"),
    "P": ("Pa", "pressure tr(p)/3, compression positive"),
    "tau": ("Pa", "shear stress -p_xy = |sigma_xy|"),
    "sigma_s": ("Pa", "|sigma*_ij| (norm of the stress deviator)"),
    "mu": ("", "tau / P"),
    "mu_s": ("", "sigma_s / P"),
    "I": ("", "inertial number gamma_dot d / sqrt(P / rho_p)"),
    "T_k": ("m^2/s^2", "translational velocity variance per unit mass"),
    "replica_group": ("", "runs that differ only in their seed share it (optional)"),
}
REQUIRED = ["run_id", "kind", "phi", "shear_rate", "d", "rho_p", "friction", "restitution",
            "P", "tau", "sigma_s", "mu", "I", "T_k"]
WITH_ERRORS = ["phi", "shear_rate", "P", "tau", "sigma_s", "mu", "I", "T_k"]


class TableError(ValueError):
    pass


def check(df: pd.DataFrame) -> pd.DataFrame:
    """Refuse a table that lacks a required column or its ``*_err``."""
    need = REQUIRED + [f"{c}_err" for c in WITH_ERRORS]
    missing = [c for c in need if c not in df.columns]
    if missing:
        raise TableError(f"results table lacks column(s) {missing}; see "
                         "comparisons/columns.py for the names and units")
    out = df.copy()
    if "mu_s" not in out:  # sigma_s / P; error as if P and sigma_s were independent
        out["mu_s"] = out["sigma_s"] / out["P"]
        out["mu_s_err"] = out["mu_s"] * np.hypot(out["sigma_s_err"] / out["sigma_s"],
                                                 out["P_err"] / out["P"])
    if "v_s" not in out:
        out["v_s"] = out["shear_rate"] / np.sqrt(2.0)
        out["v_s_err"] = out["shear_rate_err"] / np.sqrt(2.0)
    return out


def replica_group(scene: dict) -> str:
    """Runs that differ only in ``numerics.seed`` share this key (12 hex digits)."""
    import copy
    import hashlib

    sc = copy.deepcopy(scene)
    sc.get("numerics", {}).pop("seed", None)
    return hashlib.sha256(json.dumps(sc, sort_keys=True).encode()).hexdigest()[:12]


def row_from_job(job_dir: str | Path) -> dict | None:
    """The table row of one finished simple-shear job directory, or None for other jobs."""
    job_dir = Path(job_dir)
    try:
        s = json.loads((job_dir / "summary.json").read_text())
    except FileNotFoundError:
        return None
    if s.get("kind") != "simple_shear" or "P" not in s:
        return None
    scene = json.loads((job_dir / "scene.json").read_text())
    row = {"run_id": s["hash"][:12], "kind": s["kind"], "phi_target": s.get("phi_target"),
           "replica_group": replica_group(scene),
           "d": s["d"], "rho_p": s["rho_p"], "friction": scene["contact"]["friction"],
           "restitution": scene["contact"]["restitution"],
           "I": s["inertial_number"], "I_err": s["inertial_number_err"]}
    for c in ("phi", "shear_rate", "P", "tau", "sigma_s", "mu", "mu_s", "T_k"):
        row[c] = s[c]
        row[f"{c}_err"] = s[f"{c}_err"]
    return row


def from_runs(runs: str | Path | list[Path]) -> pd.DataFrame:
    """Collect the finished simple-shear jobs under ``runs`` (a runs directory, or a list of
    job directories), from their summary.json and scene.json."""
    dirs = sorted(p.parent for p in Path(runs).glob("*/summary.json")) \
        if isinstance(runs, (str, Path)) else list(runs)
    rows = [r for r in map(row_from_job, dirs) if r is not None]
    if not rows:
        raise TableError(f"{runs}: no finished simple-shear jobs with stresses")
    return check(pd.DataFrame(rows))


def load(results: str | Path) -> pd.DataFrame:
    """A runs directory, or a CSV / Parquet table."""
    path = Path(results)
    if path.is_dir():
        return from_runs(path)
    if path.suffix == ".csv":
        return check(pd.read_csv(path))
    if path.suffix == ".parquet":
        return check(pd.read_parquet(path))
    raise TableError(f"{results}: not a runs directory, .csv or .parquet file")


def replica_means(df: pd.DataFrame) -> tuple[pd.DataFrame, int]:
    """One row per group of seeded replicas (``replica_group``, 2 or more runs): the mean of
    each column, with the error ``max(std / sqrt(n), mean(err) / sqrt(n))`` -- the replicas'
    spread where it exceeds what the block errors predict (it does for P, T_k and phi, whose
    seeds differ by their walls), the block errors otherwise. Runs without replicas are kept
    as they are. Returns the table and the number of groups averaged.

    >>> t = pd.DataFrame({"replica_group": ["g", "g", "h"], "run_id": ["a", "b", "c"],
    ...                   "kind": "simple_shear", "P": [90.0, 110.0, 50.0],
    ...                   "P_err": [1.0, 1.0, 2.0]})
    >>> out, n = replica_means(t)
    >>> n, out["P"].tolist(), [round(float(v), 6) for v in out["P_err"]]
    (1, [100.0, 50.0], [10.0, 2.0])
    """
    if "replica_group" not in df or df["replica_group"].isna().all():
        return df, 0
    rows, averaged = [], 0
    for _, g in df.groupby("replica_group", sort=False):
        if len(g) < 2:
            rows.append(g.iloc[0].to_dict())
            continue
        averaged += 1
        row = g.iloc[0].to_dict()
        n = len(g)
        row["run_id"] = "+".join(g["run_id"])
        for col in g.columns:
            if col.endswith("_err") or col in ("run_id", "replica_group") or \
                    not pd.api.types.is_numeric_dtype(g[col]) or \
                    pd.api.types.is_bool_dtype(g[col]):
                continue
            row[col] = float(g[col].mean())
            if f"{col}_err" in g:
                spread = float(g[col].std(ddof=1)) / np.sqrt(n)
                row[f"{col}_err"] = max(spread, float(g[f"{col}_err"].mean()) / np.sqrt(n))
        row["n_replicas"] = n
        rows.append(row)
    return pd.DataFrame(rows), averaged
