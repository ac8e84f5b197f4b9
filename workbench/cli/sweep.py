"""``workbench sweep`` and ``workbench status``: many runs."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from ..core.fields import Refusal
from .common import positive_float, positive_int, positive_seconds, print_json, wants_progress
from .fit import print_fits


def print_sweep(summary: dict[str, Any], out=None) -> None:
    """Print a sweep's summary as ``workbench sweep`` shows it: the job counts, the failures with
    their log tails, the steady-shear table and the fits; to ``out`` (default stdout)."""
    out = out or sys.stdout
    import pandas as pd

    print(f"sweep {summary['sweep']}: {summary['jobs_total']} jobs, {summary['jobs_run']} run, "
          f"{summary['jobs_cached']} cached, {summary['jobs_failed']} failed "
          f"({summary['timing_s']['total']:.1f} s)", file=out)
    for f in summary["failures"]:
        print(f"  FAILED {f['path']}: {f['error']}", file=out)
        for line in (f.get("log_tail") or "").strip().splitlines()[-8:]:
            print(f"    | {line}", file=out)
    for note in summary.get("skipped_studies", []):
        print(f"  skipped study {note}", file=out)
    if summary["table"]:
        df = pd.read_csv(summary["table"])
        cols = ["run_id", "engine", "geometry", "phi", "shear_rate_measured", "P", "mu",
                "mu_s", "I", "T_k"]
        print("\nsteady shear (mu = tau/P, mu_s = sigma_s/P; SI units):", file=out)
        print(df[cols].sort_values(["engine", "geometry", "phi", "shear_rate_measured"]).to_string(
            index=False, float_format=lambda v: f"{v:.4g}"), file=out)
    fits = summary.get("fits") or {}
    if fits.get("error"):
        print(f"\nfits: not run: {fits['error']}", file=out)
    elif fits.get("flows"):
        for flow, f in fits["flows"].items():
            print(f"\nfits of the {flow} runs:", file=out)
            print_fits(f, out)
        print_fits({k: v for k, v in fits.items() if k != "flows"}, out)
    elif fits:
        print(file=out)
        print_fits(fits, out)
    pred = summary.get("predictions")
    if pred:
        print_predictions(pred, out)
    print(f"\ntables and plots: {summary['report']}", file=out)


def print_predictions(pred: dict[str, Any], out=None) -> None:
    """The predictions of the held-out runs: per flow the counts and one verdict per claim."""
    out = out or sys.stdout
    if pred.get("error"):
        print(f"\npredictions of the held-out runs: not made: {pred['error']}", file=out)
        return
    parts = pred.get("flows") or {pred.get("flow", "all"): pred}
    for flow, s in parts.items():
        if "error" in s:
            print(f"\npredictions ({flow}): {s['error']}", file=out)
            continue
        bare = (f", {s['n_no_dem_error']} without a DEM error (no z)"
                if s.get("n_no_dem_error") else "")
        print(f"\npredictions of the held-out runs ({flow}): {s['n_runs']} runs, "
              f"{s['n_predicted']} of {s['n_quantities']} quantities predicted{bare}; "
              "verdicts:", file=out)
        for line in s["verdict_lines"]:
            print(f"  {line}", file=out)


def cmd_sweep(args: argparse.Namespace) -> int:
    """``workbench sweep``: run what is missing of a sweep, collect, fit and print the summary (or
    JSON), or list its jobs with ``--dry-run``. Returns 1 when a job failed, else 0."""
    from ..pipeline import load_sweep, run_sweep
    from .run import writable_dir

    sweep = load_sweep(args.sweep)
    if args.target:
        from ..runner import parse_target

        for t in args.target:
            parse_target(t)
        sweep.target = list(args.target)
    if args.max_strain is not None:
        sweep.max_strain = args.max_strain
    if args.dry_run:  # what would run, and what is cached: nothing is launched
        from ..pipeline import plan_sweep

        entries = plan_sweep(sweep, Path(args.runs).resolve())
        rows = [{"job": e["job"].path.name, "state": e["state"], "case": e["case"].label()}
                for e in entries]
        if args.json:
            print_json(rows)
        else:
            n_pending = sum(r["state"] == "pending" for r in rows)
            print(f"sweep {sweep.name}: {len(rows)} jobs, {n_pending} to run, "
                  f"{len(rows) - n_pending} cached (dry run: nothing launched)")
            for r in rows:
                print(f"  {r['state']:<8} {r['job']:<32} {r['case']}")
        return 0
    writable_dir(Path(args.runs), "--runs")
    summary = run_sweep(sweep, runs=args.runs, jobs=args.jobs, np=args.np,
                        scheduler=args.scheduler, cluster_file=args.cluster, out=args.out,
                        progress=wants_progress(args), timeout=args.timeout)
    if args.json:
        print_json(summary)
    else:
        print_sweep(summary)
    return 1 if summary["jobs_failed"] else 0


def cmd_status(args: argparse.Namespace) -> int:
    """``workbench status``: list the jobs of a runs directory by state (or JSON); returns 0, a
    missing directory raises :class:`~workbench.core.fields.Refusal`."""
    from ..pipeline import format_states, job_states

    if not Path(args.runs).is_dir():
        raise Refusal(f"workbench status: {args.runs}: no such runs directory")
    rows = job_states(args.runs)
    if args.json:
        print_json(rows)
    else:
        print(format_states(rows))
    return 0


def register(sub) -> None:
    """Add the ``sweep`` and ``status`` subcommands to the subparsers ``sub``."""
    w = sub.add_parser("sweep", help="run a sweep (what is missing), collect, fit, report")
    w.add_argument("sweep", help="sweep TOML file, or a bundled sweep (demo, ci)")
    w.add_argument("--runs", default="runs", help="runs directory (default runs/)")
    w.add_argument("--out", help="report folder (default RUNS/report-<sweep name>)")
    w.add_argument("--jobs", type=positive_int, default=None,
                   help="concurrent jobs (default: cores / np)")
    w.add_argument("--np", type=positive_int, default=1, help="MPI ranks per job (default 1)")
    w.add_argument("--scheduler", help="Dask scheduler address, e.g. tcp://HOST:8786 "
                   "(pip install '.[cluster]')")
    w.add_argument("--cluster", help="dask-jobqueue cluster file (TOML: type, jobs, options; "
                   "pip install '.[jobqueue]')")
    w.add_argument("--timeout", type=positive_seconds, default=None, metavar="S",
                   help="wall-clock limit per job in seconds")
    w.add_argument("--target", action="append", metavar="NAME=ERR",
                   help="target accuracy for the shear jobs (as for run; overrides the file)")
    w.add_argument("--max-strain", type=positive_float, default=None, metavar="S",
                   help="averaging-window strain budget for --target")
    w.add_argument("--max-output-gb", type=positive_float, default=None, metavar="GB",
                   help="refuse scenes whose planned dumps exceed GB gigabytes (default "
                   "$WORKBENCH_MAX_OUTPUT_GB or 5)")
    w.add_argument("--dry-run", action="store_true", help="list the jobs (to run / cached) "
                   "and stop")
    w.add_argument("--json", action="store_true", help="print the summary (or the error) as "
                   "JSON")
    w.add_argument("--progress", action="store_true", help="progress bar even without a tty")
    w.set_defaults(func=cmd_sweep)

    st = sub.add_parser("status", help="list the jobs of a runs directory by state "
                        "(created, running, finished, failed, interrupted, corrupt)")
    st.add_argument("runs", nargs="?", default="runs", help="runs directory (default runs/)")
    st.add_argument("--json", action="store_true", help="one JSON array, an object per job")
    st.set_defaults(func=cmd_status)
