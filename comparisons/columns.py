"""The tidy results table the fits read: one row per run, SI units, documented here only.

Friction conventions: ``mu = tau / P`` with ``tau = -p_xy = |sigma_xy|`` (the mu(I)
literature); ``mu_s = sigma_s / P`` with ``sigma_s = |sigma*_ij|`` (the GSH paper).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from workbench.stats import replica_mean

COLUMNS = {
    "run_id": ("", "job hash (first 12 hex digits)"),
    "kind": ("", "scene kind"),
    "phi": ("", "volume fraction of the central slab"),
    "phi_target": ("", "prepared volume fraction (constant-volume runs; optional: without it "
                   "runs are grouped by phi)"),
    "shear_rate_measured": ("1/s", "measured bulk shear rate gamma_dot"),
    "shear_rate_nominal": ("1/s", "the rate the walls impose (optional)"),
    "v_s": ("1/s", "|v*_ij| = gamma_dot / sqrt(2), from shear_rate_measured"),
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
    "steady_group": ("", "runs whose scenes differ only in what happens after the steady "
                     "window (simple shear: the cessation settings) share it: one steady "
                     "state, fitted once (optional; comparisons.duplicates)"),
}
REQUIRED = ["run_id", "kind", "phi", "shear_rate_measured", "d", "rho_p", "friction",
            "restitution", "P", "tau", "sigma_s", "mu", "I", "T_k"]
WITH_ERRORS = ["phi", "shear_rate_measured", "P", "tau", "sigma_s", "mu", "I", "T_k"]
#: the scene parameters the workbench adds, each as a column named by its dotted scene key
#: (``protocol.shear_rate``, ``numerics.seed``, ...), so that runs can be selected by them


#: the other tables a sweep collects, with the columns their fits read (SI units: ``t_s`` in
#: s since the walls stopped, ``T_k`` m^2/s^2; ``strain`` the nominal gamma_dot t; ``P``,
#: ``sigma_s``, ``P_base`` (the weight of the column over the base area) and
#: ``youngs_modulus`` in Pa; ``tap`` the tap number, 0 the settled column)
OTHER_TABLES = {
    "cessation": ["run_id", "phi", "shear_rate_measured", "t_s", "T_k"],
    "transients": ["run_id", "phi", "shear_rate_measured", "strain", "P", "sigma_s",
                   "youngs_modulus"],
    "tapping": ["run_id", "gamma", "tap", "phi", "P_base", "youngs_modulus"],
}


#: the allowed range of each numeric results column, ``(low, high, low_open, high_open)``
#: (None: unbounded); NaN is allowed (a run without the value); every ``*_err`` >= 0
RANGES = {"phi": (0.0, 0.74, True, False), "shear_rate_measured": (0.0, None, False, False),
          "d": (0.0, 1.0, True, False), "rho_p": (0.0, None, True, False),
          "friction": (0.0, 10.0, False, False), "restitution": (0.0, 1.0, True, False),
          "P": (0.0, None, True, False), "tau": (None, None, False, False),
          "sigma_s": (0.0, None, False, False), "mu": (None, None, False, False),
          "I": (0.0, None, False, False), "T_k": (0.0, None, False, False)}
# (tau = -p_xy and mu = tau / P may be negative: a run sheared the other way, or noise)


class TableError(ValueError):
    pass


def _range_text(lo, hi, lo_open, hi_open) -> str:
    left = "" if lo is None else f"{lo:g} {'<' if lo_open else '<='} "
    right = "" if hi is None else f" {'<' if hi_open else '<='} {hi:g}"
    return f"{left}value{right}"


def value_problems(df: pd.DataFrame, name: str = "results") -> list[str]:
    """What is wrong with the values of a results table: no rows, a numeric column holding
    text, a value outside :data:`RANGES`, a negative error; one line per column, naming it,
    its allowed range and the first offending runs.

    >>> t = pd.DataFrame({"run_id": ["a", "b"], "P": [10.0, -5.0], "P_err": [1.0, -1.0],
    ...                   "phi": ["0.6", "x"]})
    >>> for line in value_problems(t): print(line)
    results table, column 'phi': not a number in run(s) b ('x')
    results table, column 'P' [Pa]: allowed 0 < value; run(s) b (-5)
    results table, column 'P_err': allowed 0 <= value (an error); run(s) b (-1)
    """
    if not len(df):
        return [f"{name} table has no rows"]
    ids = df["run_id"].astype(str) if "run_id" in df else pd.Series(df.index.astype(str))
    out = []

    def runs(mask, values) -> str:
        shown = [f"{i} ({v!r})" if isinstance(v, str) else f"{i} ({v:g})"
                 for i, v in zip(ids[mask][:3], values[mask][:3], strict=False)]
        more = int(mask.sum()) - len(shown)
        return ", ".join(shown) + (f" and {more} more" if more > 0 else "")

    cols = [(c, RANGES[c]) for c in RANGES if c in df] + [
        (f"{c}_err", (0.0, None, False, False)) for c in WITH_ERRORS if f"{c}_err" in df]
    for col, rng in cols:
        raw = df[col]
        num = pd.to_numeric(raw, errors="coerce")
        bad_type = num.isna() & raw.notna() & ~raw.astype(str).str.lower().isin(["nan", ""])
        if bad_type.any():
            out.append(f"{name} table, column '{col}': not a number in run(s) "
                       + runs(bad_type.to_numpy(), raw.astype(str).to_numpy()))
            continue
        lo, hi, lo_open, hi_open = rng
        v = num.to_numpy(float)
        with np.errstate(invalid="ignore"):
            bad = np.zeros(len(v), dtype=bool)
            if lo is not None:
                bad |= (v <= lo) if lo_open else (v < lo)
            if hi is not None:
                bad |= (v >= hi) if hi_open else (v > hi)
        bad |= np.isinf(v)
        if bad.any():
            unit = COLUMNS.get(col, ("", ""))[0]
            label = f"'{col}'" + (f" [{unit}]" if unit else "")
            what = " (an error)" if col.endswith("_err") else ""
            out.append(f"{name} table, column {label}: allowed {_range_text(*rng)}{what}; "
                       f"run(s) {runs(bad, v)}")
    return out


def check_table(name: str, df: pd.DataFrame) -> pd.DataFrame:
    """Refuse one of :data:`OTHER_TABLES` that lacks a column its fits read (one error naming
    every missing column); ``results`` goes to :func:`check`.

    >>> check_table("cessation", pd.DataFrame({"run_id": ["a"], "t_s": [0.0]}))
    ... # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    comparisons.columns.TableError: cessation table lacks column(s) ['phi', ..., 'T_k']; ...
    """
    if name == "results":
        return check(df)
    missing = [c for c in OTHER_TABLES.get(name, []) if c not in df.columns]
    if missing:
        raise TableError(f"{name} table lacks column(s) {missing}; see comparisons/columns.py "
                         "for the names and units")
    return df


def check(df: pd.DataFrame) -> pd.DataFrame:
    """Refuse a results table that lacks a required column or its ``*_err`` (one error naming
    every missing column); add the derived columns the fits read (``mu_s``, ``v_s``, and
    ``phi_target`` as NaN where absent: runs are then grouped by ``phi``). Checking a checked
    table changes nothing.

    >>> check(pd.DataFrame({"run_id": ["a"]}))  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    comparisons.columns.TableError: results table lacks column(s) ['kind', 'phi', ...
    """
    need = REQUIRED + [f"{c}_err" for c in WITH_ERRORS]
    missing = [c for c in need if c not in df.columns]
    if missing:
        raise TableError(f"results table lacks column(s) {missing}; see "
                         "comparisons/columns.py for the names and units")
    problems = value_problems(df)
    if problems:
        raise TableError("; ".join(problems))
    out = df.copy()
    for c in [c for c in RANGES if c in out] + [f"{c}_err" for c in WITH_ERRORS]:
        out[c] = pd.to_numeric(out[c], errors="coerce")
    if "mu_s" not in out:  # sigma_s / P; error as if P and sigma_s were independent
        out["mu_s"] = out["sigma_s"] / out["P"]
        out["mu_s_err"] = out["mu_s"] * np.hypot(out["sigma_s_err"] / out["sigma_s"],
                                                 out["P_err"] / out["P"])
    if "v_s" not in out:
        out["v_s"] = out["shear_rate_measured"] / np.sqrt(2.0)
        out["v_s_err"] = out["shear_rate_measured_err"] / np.sqrt(2.0)
    if "phi_target" not in out:
        out["phi_target"] = np.nan
    return out


def load(results: str | Path) -> pd.DataFrame:
    """A results table (CSV or Parquet), checked; ``comparisons`` reads tables, not job
    directories (``workbench fit RUNS`` collects a runs directory's tables first)."""
    path = Path(results)
    if not path.is_file():
        raise TableError(f"{results}: no such results table (.csv or .parquet)")
    if path.suffix == ".csv":
        try:
            df = pd.read_csv(path)
        except pd.errors.EmptyDataError:
            raise TableError(f"{results}: an empty file (no header, no rows)") from None
        return check(df)
    if path.suffix == ".parquet":
        return check(pd.read_parquet(path))
    raise TableError(f"{results}: not a .csv or .parquet file")


def replica_means(df: pd.DataFrame) -> tuple[pd.DataFrame, int]:
    """One row per group of seeded replicas (``replica_group``, 2 or more runs): the mean of
    each column, with the error ``max(std / sqrt(n), mean(err) / sqrt(n))`` -- the replicas'
    spread where it exceeds what the block errors predict (it does for P, T_k and phi, whose
    seeds differ by their walls), the block errors otherwise
    (:func:`workbench.stats.replica_mean`, the one replica estimator). Runs without replicas
    are kept as they are. Returns the table and the number of groups averaged.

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
            if f"{col}_err" in g:
                row[col], row[f"{col}_err"], _ = replica_mean(g[col], g[f"{col}_err"])
            else:
                row[col] = float(g[col].mean())
        row["n_replicas"] = n
        rows.append(row)
    return pd.DataFrame(rows), averaged
