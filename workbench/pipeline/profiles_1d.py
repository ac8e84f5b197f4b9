"""The 1-D GSH comparison of plane-shear jobs (:mod:`comparisons.profiles`) fed from job
directories: the profiles' batch-means errors from the particle dump, the bulk bins of
``profiles.csv`` as a :class:`~comparisons.profiles.ShearProfile`, and the comparison of many
jobs into tables and a plot. Here, not in ``comparisons/``, because ``comparisons`` reads
tables, never job directories."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from comparisons.fitting import FitError, FitResult
from comparisons.profiles import (
    FIELDS,
    ProfileComparison,
    ShearProfile,
    compare_profile,
    plot_profiles,
)
from comparisons.profiles_fitted import compare_fitted


def profile_blocks(job, n_blocks: int = 8) -> pd.DataFrame:
    """``phi``, ``vx``, ``T_k`` per bin with batch-means errors (``*_err``) from the job's
    particle dump, binned as ``profiles.csv`` (same edges, walls included, ``T_k`` about the
    bin's mean velocity over the frames). The means over all frames equal ``profiles.csv``."""
    from workbench.measure.volumes import sphere_bins_total
    from workbench.readers import iter_frames

    plan = job.plan
    lx, ly, lz = plan.box
    nbins = plan.profile_bins or max(4, int(round(ly / plan.d)))
    edges = np.linspace(0.0, ly, nbins + 1)
    keys = ("vol", "mass", "mvx", "mvx2", "mvy2", "mvz2")
    per_frame = []
    particles = (plan.segments[0].particles if plan.segments else plan.files["particles"])
    for frame in iter_frames(job.path / particles,
                             required=["id", "y", "vx", "vy", "vz", "radius", "mass"],
                             columns=plan.columns.get("particles"), aliases=plan.aliases):
        if frame.step < plan.step_steady_start or frame.step > plan.step_steady_end:
            continue
        y, m = frame["y"], frame["mass"]
        idx = np.clip(np.searchsorted(edges, y, side="right") - 1, 0, nbins - 1)
        row = {"vol": sphere_bins_total(y, frame["radius"], edges),
               "mass": np.bincount(idx, weights=m, minlength=nbins)}
        for c in ("vx", "vy", "vz"):
            row[f"m{c}2"] = np.bincount(idx, weights=m * frame[c] ** 2, minlength=nbins)
        row["mvx"] = np.bincount(idx, weights=m * frame["vx"], minlength=nbins)
        per_frame.append(row)
    if len(per_frame) < 2 * n_blocks:
        raise ValueError(f"{job.path}: {len(per_frame)} frames for {n_blocks} blocks")
    bin_vol = lx * lz * np.diff(edges)

    def estimate(rows):
        s = {k: np.sum([r[k] for r in rows], axis=0) for k in keys}
        mass = np.where(s["mass"] > 0, s["mass"], np.nan)
        vx = s["mvx"] / mass
        tk = (s["mvx2"] / mass - vx**2 + s["mvy2"] / mass + s["mvz2"] / mass) / 3
        return {"phi": s["vol"] / (len(rows) * bin_vol), "vx": vx, "T_k": tk}

    full = estimate(per_frame)
    blocks = [estimate(b) for b in np.array_split(np.arange(len(per_frame)), n_blocks)
              for b in [[per_frame[i] for i in b]]]
    out = pd.DataFrame({"y_m": 0.5 * (edges[1:] + edges[:-1])})
    for k in FIELDS:
        out[k] = full[k]
        out[f"{k}_err"] = np.std([b[k] for b in blocks], axis=0, ddof=1) / math.sqrt(n_blocks)
    out.attrs["n_blocks"] = n_blocks
    out.attrs["n_frames"] = len(per_frame)
    return out


def read_profile(job, errors: pd.DataFrame | str | Path | None = None,
                 n_blocks: int = 8) -> ShearProfile:
    """The bins of ``job.profiles`` that lie wholly inside the bulk (between the wall layers),
    with their errors from ``errors`` (a :func:`profile_blocks` table or its CSV) or, when None,
    from the job's dump (:func:`profile_blocks`)."""
    plan, summ, prof = job.plan, job.summary, job.profiles
    if prof is None or summ is None:
        raise ValueError(f"{job.path}: no profiles.csv or no summary")
    if errors is None:
        errors = profile_blocks(job, n_blocks)
    elif not isinstance(errors, pd.DataFrame):
        errors = pd.read_csv(errors)
    if len(errors) != len(prof) or not np.allclose(errors["y_m"], prof["y_m"], rtol=1e-9):
        raise ValueError(f"{job.path}: the error table has other bins than profiles.csv")
    y0, y1 = plan.bulk
    half = 0.5 * (prof["y_m"].iloc[1] - prof["y_m"].iloc[0])
    inside = ((prof["y_m"] - half >= y0 - 1e-12) & (prof["y_m"] + half <= y1 + 1e-12)).to_numpy()
    col = {"phi": "phi", "vx": "vx_m_per_s", "T_k": "T_k_bin_m2_per_s2"}
    vals = {k: prof[c].to_numpy()[inside] for k, c in col.items()}
    errs = {k: errors[f"{k}_err"].to_numpy()[inside] for k in col}
    return ShearProfile(run_id=job.run_id, y=prof["y_m"].to_numpy()[inside] - y0, L=y1 - y0,
                        V=plan.wall_speed, d=plan.d, rho_p=plan.rho_p, phi=vals["phi"],
                        phi_err=errs["phi"], vx=vals["vx"], vx_err=errs["vx"],
                        T_k=vals["T_k"], T_k_err=errs["T_k"], P=summ.P, sigma_s=summ.sigma_s,
                        shear_rate=summ.shear_rate_measured,
                        meta={"path": str(job.path), "phi_mean": summ.phi,
                              "shear_rate_nominal": plan.shear_rate_nominal})


def run_profiles(jobs, out: str | Path, material=None, errors: dict | None = None,
                 n_blocks: int = 8, fitted=None) -> dict[str, Any]:
    """The 1-D comparison of every shear job in ``jobs`` (paths or job records) into ``out``:
    ``profiles_1d.{csv,md,tex}`` (one row per run; a run that cannot be compared keeps its row
    with the error), ``profiles_1d.png``, ``profiles_1d_reports.json`` (the fit reports).
    ``material``: a ``gsh_model.Material`` (default ``Material.default()``); ``fitted``: a
    :class:`~comparisons.fitted_material.FittedMaterial` instead, whose undetermined
    coefficients are tested for (:mod:`comparisons.profiles_fitted`).
    ``errors``: run_id or path -> a :func:`profile_blocks` table (CSV) to use instead of the
    dump; otherwise the batch-means errors are read from, or written to,
    ``out/profile_errors/<run_id>.b<n_blocks>.csv`` (a second call reads the dump no more).
    Not a ``workbench fit`` section (the collected tables carry no job paths or bins):
    ``workbench profiles RUNS --material`` runs it (:func:`profiles_of_runs`)."""
    import json

    from comparisons.tables import write_table
    from workbench import open_job
    from workbench.core.atomic import atomic_write

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    errors = errors or {}
    rows: list[dict[str, Any]] = []
    comps: list[ProfileComparison] = []
    reports: dict[str, Any] = {}
    for j in jobs:
        job = open_job(j) if isinstance(j, (str, Path)) else j
        err = errors.get(job.run_id, errors.get(str(job.path)))
        try:
            err = err if err is not None else _cached_errors(job, out, n_blocks)
            prof = read_profile(job, err, n_blocks)
            if fitted is not None:
                fc = compare_fitted(prof, fitted)
                c, row = fc.comparison, fc.row()
            else:
                c = compare_profile(prof, material)
                row = c.row()
        except (ValueError, FitError) as exc:
            rows.append({"run_id": job.run_id, "error": str(exc)})
            continue
        except OSError as exc:  # a dump deleted since the run (the errors come from it)
            rows.append({"run_id": job.run_id, "error": f"cannot read the particle dump "
                         f"for the profiles' errors: {exc.strerror}: {exc.filename}"})
            continue
        comps.append(c)
        rows.append(row)
        reports[c.shape_fit.model] = c.shape_fit.report
        if isinstance(c.xi_fit, FitResult):
            reports[c.xi_fit.model] = c.xi_fit.report
    files = write_table(rows, out, "profiles_1d")
    if comps:
        import matplotlib.pyplot as plt

        comps.sort(key=lambda c: (c.profile.meta.get("phi_mean") or 0.0,
                                  c.profile.meta.get("shear_rate_nominal") or 0.0))
        fig = plot_profiles(comps, out / "profiles_1d.png")
        plt.close(fig)
        files.append(str(out / "profiles_1d.png"))
    atomic_write(out / "profiles_1d_reports.json",
                 json.dumps(reports, indent=2, default=str) + "\n")
    return {"rows": rows, "files": files + [str(out / "profiles_1d_reports.json")]}


def _cached_errors(job, out: Path, n_blocks: int) -> pd.DataFrame | Path:
    """The job's :func:`profile_blocks` table: ``out/profile_errors/<run_id>.b<n_blocks>.csv``
    where an earlier call wrote it (the run_id is the hash of the job's inputs), else made
    from the dump and written there."""
    from workbench.core.atomic import atomic_write

    path = out / "profile_errors" / f"{job.run_id}.b{n_blocks}.csv"
    if path.is_file():
        return path
    table = profile_blocks(job, n_blocks)
    path.parent.mkdir(parents=True, exist_ok=True)
    atomic_write(path, table.to_csv(index=False))
    return table


def has_wall_profile(job) -> bool:
    """Whether ``job`` is plane shear between walls with a ``profiles.csv`` (what
    :func:`read_profile` reads)."""
    return job.profiles is not None and getattr(job.plan, "geometry", None) == "walls"


def _job_dirs(runs: Path, select: dict[str, Any]) -> list[Path]:
    """The finished jobs of a runs directory matching ``select``, or of a sweep's report
    folder (its ``sweep.json``: the sweep's finished and cached jobs, then ``select``)."""
    import json

    from .select_jobs import selected_jobs

    report = runs / "sweep.json"
    if not report.is_file():
        return selected_jobs(runs, select)
    data = json.loads(report.read_text())
    mine = {Path(j["path"]).resolve() for j in data.get("jobs", [])
            if j.get("state") in ("finished", "cached")}
    return [d for d in selected_jobs(Path(data["runs"]), select) if d.resolve() in mine]


def profiles_of_runs(runs: str | Path, material: str | Path, out: str | Path = "profiles",
                     select: dict[str, Any] | None = None) -> dict[str, Any]:
    """``workbench profiles``: the 1-D comparison (:func:`run_profiles`) of the finished
    plane-shear jobs of ``runs`` (a runs directory, or a sweep's report folder: that sweep's
    jobs) matching ``select`` with the fitted material in the file ``material`` (a
    ``material.toml`` of ``workbench fit --material``), into ``out``. Jobs of another kind or
    geometry are named in ``skipped``. Bad input raises
    :class:`~workbench.core.fields.Refusal` before any job is read."""
    from workbench import open_job
    from workbench.core.fields import Refusal

    from .predict import load_material

    material, out = Path(material), Path(out)
    if material.is_dir():
        raise Refusal(f"{material}: a folder; give one flow's material.toml (e.g. "
                      f"{material}/liggghts-walls/material.toml)")
    fm = load_material(material)
    jobs, skipped = [], []
    for d in _job_dirs(Path(runs), select or {}):
        job = open_job(d)
        (jobs if has_wall_profile(job) else skipped).append(job)
    if not jobs:
        raise Refusal(f"{runs}: no selected finished job is plane shear between walls with a "
                      "profiles.csv (the 1-D comparison needs one)")
    if fm.rho_p is None:
        fm.rho_p = float(jobs[0].plan.rho_p)
    res = run_profiles(jobs, out, fitted=fm)
    names = sorted({n.strip() for r in res["rows"] for k in ("xi_T_depends_on", "phi_depends_on")
                    for n in str(r.get(k) or "").split(",") if n.strip()})
    res.update(material=str(material), runs=str(runs), select=select or {},
               skipped=[j.run_id for j in skipped], needs={n: fm.need(n) for n in names})
    return res
