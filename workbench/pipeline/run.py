"""Sweep -> jobs -> (run what is missing) -> collect -> fit -> report.

Each expanded scene is rendered and hashed into its job directory ``RUNS/<name>-<hash12>``
(the same directory ``workbench run`` uses, so a sweep reuses single runs and the reverse).
Finished jobs are never run again; a job left ``running`` or ``failed`` by a killed sweep runs
again (a shear job resumes from its prepared packing). A failed job does not stop the sweep:
the end summary lists it with its log tail. The tables, fits and ``sweep.json`` go to
``RUNS/report-<sweep name>/`` unless ``out`` is given.
"""

from __future__ import annotations

import json
import logging
import sys
import time
from collections import Counter
from pathlib import Path
from typing import Any

from tqdm import tqdm

from workbench.core.atomic import atomic_csv, atomic_dir, atomic_write, atomic_write_json
from workbench.core.names import safe_child
from workbench.kinds import all_kinds
from workbench.runner import plan_job
from workbench.runner.job import cached_summary

from .collect import FLOW_TABLES, collect
from .executors import make_executor
from .sweep import Sweep, SweepError, held_out_conflicts
from .worker import execute_job

log = logging.getLogger("workbench.pipeline")


def _needs_extension(job, targets: list[str]) -> bool:
    """A finished job that can be extended, whose errors miss the sweep's targets and whose
    strain budget is not spent."""
    from workbench.runner.extend import extendable, parse_target, targets_met

    if not targets or not extendable(job):
        return False
    summary = cached_summary(job)
    if summary is None:
        return False
    met = targets_met(summary, [parse_target(t) for t in targets])
    if all(m["met"] for m in met.values()):
        return False
    t = summary.target
    return not (t and t["window_strain"] >= t["budget_strain"] * (1 - 1e-9))


def plan_sweep(sweep: Sweep, runs: Path) -> list[dict[str, Any]]:
    """One entry per distinct job: ``{"job", "case", "state"}`` (``cached`` when finished and,
    with targets, accurate enough or out of budget)."""
    entries: dict[str, dict[str, Any]] = {}
    for case in sweep.cases:
        job = plan_job(case.scene, root=runs)
        if job.dir.digest in entries:
            continue  # two cases that expand to the same scene are one job
        state = "cached" if cached_summary(job) is not None and \
            not _needs_extension(job, sweep.target) else "pending"
        entries[job.dir.digest] = {"job": job, "case": case, "state": state}
    return list(entries.values())


class SweepInterrupted(KeyboardInterrupt):
    """Ctrl-C during a sweep: no new job was started; ``summary`` counts what finished and
    what was interrupted (rerun the same command to continue)."""

    def __init__(self, summary: dict[str, Any]):
        super().__init__()
        self.summary = summary


def _retarget(value: Any, old: str, new: str) -> Any:
    """``value`` with every string starting with ``old`` moved under ``new``."""
    if isinstance(value, str):
        return new + value[len(old):] if value.startswith(old) else value
    if isinstance(value, dict):
        return {k: _retarget(v, old, new) for k, v in value.items()}
    if isinstance(value, list):
        return [_retarget(v, old, new) for v in value]
    return value


def run_sweep(sweep: Sweep, runs: str | Path = "runs", jobs: int | None = None, np: int = 1,
              scheduler: Any = None, cluster_file: str | Path | None = None,
              out: str | Path | None = None, progress: bool = True,
              timeout: float | None = None, fit: bool = True,
              executor: Any = None) -> dict[str, Any]:
    """Run the missing jobs of ``sweep``, then collect, fit and report; return the summary.

    The report folder is written as a whole (:func:`workbench.core.atomic.atomic_dir`): two
    sweeps of the same runs directory at once each leave a complete report. Ctrl-C starts no
    new job, lets the executor interrupt the running ones and raises
    :class:`SweepInterrupted`. A job both fitted and held out (a sweep built without
    :func:`~workbench.pipeline.sweep.sweep_from_mapping`, which refuses it) raises
    :class:`~workbench.pipeline.sweep.SweepError` before anything runs.
    """
    conflicts = held_out_conflicts(sweep.cases)
    if conflicts:
        raise SweepError(conflicts, sweep.source)
    t_start = time.time()
    runs = Path(runs).resolve()
    runs.mkdir(parents=True, exist_ok=True)
    out = Path(out) if out is not None else safe_child(runs, f"report-{sweep.name}")
    own = executor is None
    if own and (scheduler is not None or cluster_file is not None):
        # a remote scheduler is reached first: an unreachable one is refused in seconds,
        # before the sweep is planned
        executor = make_executor(jobs, np, scheduler, cluster_file)
    try:
        return _run_planned(sweep, runs, out, jobs, np, scheduler, cluster_file, progress,
                            timeout, fit, executor, t_start)
    finally:
        if own and executor is not None:
            executor.close()


def _run_planned(sweep: Sweep, runs: Path, out: Path, jobs, np, scheduler, cluster_file,
                 progress: bool, timeout, fit: bool, executor: Any, t_start: float
                 ) -> dict[str, Any]:
    entries = plan_sweep(sweep, runs)
    pending = sorted((e for e in entries if e["state"] == "pending"),
                     key=lambda e: -e["job"].plan.cost)
    for engine in {e["job"].engine.name: e["job"].engine for e in pending}.values():
        engine.check_available()  # refused before anything runs
    counts = Counter(e["state"] for e in entries)
    log.info("sweep %s: %d jobs planned in %s: %s", sweep.name, len(entries), runs,
             ", ".join(f"{n} {state}" for state, n in sorted(counts.items())))
    records: list[dict[str, Any]] = []
    t_plan = time.time() - t_start
    if pending:
        own = executor is None
        executor = executor or make_executor(jobs, np, scheduler, cluster_file)
        specs = [{"scene": e["case"].scene, "path": str(e["job"].path), "np": np,
                  "timeout": timeout, "target": sweep.target, "max_strain": sweep.max_strain}
                 for e in pending]
        bar = tqdm(total=len(pending), disable=not progress, file=sys.stderr,
                   desc=f"sweep {sweep.name}", unit="job")
        slots = max(1, getattr(executor, "jobs", 1))
        bar.set_postfix(cached=counts["cached"], running=min(slots, len(pending)),
                        refresh=False)
        by_path = {str(e["job"].path): e for e in pending}
        try:
            for rec in executor.map_unordered(execute_job, specs):
                if rec.get("path") in by_path:
                    by_path[rec["path"]]["state"] = rec["state"]
                records.append(rec)
                done = Counter(r["state"] for r in records)
                bar.set_postfix(cached=counts["cached"], finished=done["finished"],
                                failed=done["failed"],
                                running=min(slots, len(pending) - len(records)), refresh=False)
                bar.update(1)
        except KeyboardInterrupt:
            stopped = list(getattr(executor, "interrupted", []))
            for rec in stopped:
                if rec.get("path") in by_path:
                    by_path[rec["path"]]["state"] = "interrupted"
            done = Counter(r["state"] for r in records)
            raise SweepInterrupted({
                "sweep": sweep.name, "jobs_total": len(entries),
                "jobs_finished": done["finished"] + done["cached"] + counts["cached"],
                "jobs_interrupted": len(stopped),
                "jobs_not_started": len(pending) - len(records) - len(stopped)}) from None
        finally:
            bar.close()
            if own:
                executor.close()
    states = Counter(e["state"] for e in entries)
    dem_seconds = sum(r["summary"].get("wall_time_s", 0.0) for r in records
                      if r["state"] == "finished")
    job_seconds = sum(r.get("seconds", 0.0) for r in records)

    t_collect = time.time()
    finished = [e for e in entries if e["state"] in ("cached", "finished")]
    finished_dirs = [e["job"].path for e in finished]
    held_dirs = [e["job"].path for e in finished if e["case"].held_out]
    with atomic_dir(out) as tmp:
        tables = collect(finished_dirs, tmp)
        fits: dict[str, Any] | None = None
        predictions: dict[str, Any] | None = None
        if fit:
            # held-out runs are left out of the fit (their tables: tmp/fitted/ holds the rest)
            fit_input = collect([d for d in finished_dirs if d not in held_dirs],
                                tmp / "fitted") if held_dirs else tables
            fits = fit_tables(fit_input, tmp / "fits")
            if "error" not in fits:  # the fitted material (comparisons.material_fit)
                from comparisons.material_fit import write_materials

                fits["material"] = write_materials(fits, tmp / "fits")
                if held_dirs:
                    predictions = _predict_held(runs, held_dirs, tmp)
            # every summary's file names, where they will be once the report is in place
            for path in [tmp / "fits" / "fits.json", *(tmp / "fits").glob("*/fits.json"),
                         *(tmp / "predict").glob("**/predict.json")]:
                if path.parent == tmp / "fits":
                    data = fits
                else:
                    try:
                        data = json.loads(path.read_text())
                    except (OSError, json.JSONDecodeError):
                        continue
                if path.exists():
                    atomic_write(path, json.dumps(_retarget(data, str(tmp), str(out)), indent=2,
                                                  default=float) + "\n")
            for path in (tmp / "predict").glob("**/predictions.csv"):
                _retarget_column(path, "material", str(tmp), str(out))
            if predictions is not None:
                predictions = _retarget(predictions, str(tmp), str(out))
        failures = [{"path": r["path"], "error": r.get("error"),
                     "log_tail": r.get("log_tail", "")}
                    for r in records if r["state"] == "failed"]
        summary = {
            "sweep": sweep.name, "source": sweep.source, "runs": str(runs), "report": str(out),
            "jobs_total": len(entries), "jobs_run": states["finished"],
            "jobs_cached": states["cached"], "jobs_failed": states["failed"],
            "failures": failures, "table": tables["results"], "tables": tables, "fits": fits,
            "predictions": predictions, "held_out": [str(d) for d in held_dirs],
            "skipped_studies": list(sweep.skipped),
            "jobs": [{"path": str(e["job"].path), "case": e["case"].label(),
                      "state": e["state"]} for e in entries],
            "timing_s": {"total": time.time() - t_start, "plan": t_plan,
                         "jobs_wall": job_seconds, "engine": dem_seconds,
                         "collect_and_fit": time.time() - t_collect},
        }
        summary = _retarget(summary, str(tmp), str(out))
        atomic_write_json(tmp / "sweep.json", summary)
    return summary


def _retarget_column(path: Path, column: str, old: str, new: str) -> None:
    """Rewrite the CSV table ``path`` with every value of ``column`` starting with ``old``
    moved under ``new`` (:func:`_retarget`)."""
    import pandas as pd

    table = pd.read_csv(path, dtype={"run_id": str})
    if column in table:
        table[column] = [_retarget(v, old, new) for v in table[column]]
        atomic_csv(table, path)


def _predict_held(runs: Path, held_dirs: list[Path], tmp: Path) -> dict[str, Any]:
    """Predict the held-out jobs from the material fitted on the others into ``tmp/predict``
    (:func:`workbench.pipeline.predict.predict_runs`); a refusal is reported, not raised."""
    from workbench.core.fields import Refusal

    from .predict import predict_runs

    try:
        return predict_runs(runs, tmp / "fits", tmp / "predict", job_dirs=held_dirs)
    except Refusal as exc:
        return {"error": str(exc)}


def fit_tables(tables: dict[str, str | None], out: Path) -> dict[str, Any]:
    """Run the fits on the collected tables: the report sections of every registered scene
    kind whose tables are there; a fit that cannot run is reported, not raised. Runs of
    different flows (engine and geometry: plane shear between walls, Lees-Edwards) are fitted
    apart, each in ``out/<engine>-<geometry>/`` (``summary["flows"]``), the rest in ``out``."""
    import pandas as pd

    from comparisons import report
    from comparisons.columns import TableError, check
    from comparisons.fitting import FitError

    frames = {k: pd.read_csv(v, dtype={"run_id": str}) for k, v in tables.items()
              if v and k not in ("replicas",) and v.endswith(".csv")}
    if not frames:
        return {"error": "no finished runs to fit"}
    sections = tuple(dict.fromkeys(s for k in all_kinds() for s in k.report))
    try:
        results = check(frames["results"]) if "results" in frames else None
        if results is None or "geometry" not in results or \
                results.groupby(["engine", "geometry"]).ngroups < 2:
            if results is not None:
                frames["results"] = results
            return report.run_fits(frames, out, sections)
        flows = {}
        for (engine, geometry), g in results.groupby(["engine", "geometry"]):
            ids = set(g["run_id"])
            sub = {k: frames[k][frames[k]["run_id"].isin(ids)] for k in FLOW_TABLES[1:]
                   if k in frames}
            sub = {k: v for k, v in sub.items() if len(v)}
            sub["results"] = g.reset_index(drop=True)
            flows[f"{engine}-{geometry}"] = report.run_fits(sub, out / f"{engine}-{geometry}",
                                                            sections)
        rest = {k: v for k, v in frames.items() if k not in FLOW_TABLES}
        summary = report.run_fits(rest, out, sections) if rest else {
            "rheology": None, "bagnold": [], "tables": [], "plots": []}
        summary["flows"] = flows
        for f in flows.values():
            summary["tables"] = summary["tables"] + f["tables"]
            summary["plots"] = summary["plots"] + f["plots"]
        # the whole fit, flows included (a flow's predictions read the sections fitted once)
        atomic_write(out / "fits.json", json.dumps(summary, indent=2, default=float) + "\n")
        return summary
    except (TableError, FitError, ValueError) as exc:
        return {"error": f"{type(exc).__name__}: {exc}"}
