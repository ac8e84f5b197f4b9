"""``workbench predict``: GSH predictions of finished DEM runs from a fitted material."""

from __future__ import annotations

import argparse
from pathlib import Path

from .common import print_json


def cmd_predict(args: argparse.Namespace) -> int:
    """``workbench predict``: predict the finished jobs of RUNS (selected by ``--select``) from
    ``--material`` into ``--out`` (default ``predict/``): ``predictions.csv``/``.md``,
    ``series.csv``, ``verdicts.md``, ``predict.json``, ``plots/<run>.png``; print the verdicts
    (or the summary as JSON). Returns 0; bad input raises
    :class:`~workbench.core.fields.Refusal` (exit 2)."""
    from ..pipeline.predict import parse_select, predict_runs

    summary = predict_runs(Path(args.runs), Path(args.material), Path(args.out or "predict"),
                           parse_select(args.select), plots=not args.no_plots)
    if args.json:
        print_json(summary)
        return 0
    parts = summary["flows"] or {summary.get("flow", "all"): summary}
    for flow, s in parts.items():
        if "error" in s:
            print(f"{flow}: {s['error']}")
            continue
        bare = (f", {s['n_no_dem_error']} without a DEM error (compared without a z)"
                if s.get("n_no_dem_error") else "")
        print(f"{flow}: {s['n_runs']} runs, {s['n_predicted']} of {s['n_quantities']} "
              f"quantities predicted{bare} (material {s['material']})")
        for line in s["verdict_lines"]:
            print(f"  {line}")
        print(f"  wrote {', '.join(Path(f).name for f in s['files'])} and "
              f"{len(s['plots'])} plots in {Path(s['files'][0]).parent}")
    return 0


def register(sub) -> None:
    """Add the ``predict`` subcommand and its options to the subparsers ``sub``."""
    p = sub.add_parser("predict", help="predict finished DEM runs from a fitted GSH material: "
                       "z-scores, plots, one verdict per claim")
    p.add_argument("runs", help="a runs directory (its finished jobs)")
    p.add_argument("--material", required=True,
                   help="a material.toml written by 'workbench fit --material' (its fits.json "
                   "and results.csv beside it give the verdicts), or a fit folder with one "
                   "<engine>-<geometry>/material.toml per flow")
    p.add_argument("--select", action="append", metavar="KEY.PATH=VALUE",
                   help="predict only the jobs with this scene value (dotted keys as in "
                   "'workbench run --set'); repeatable")
    p.add_argument("--out", help="output folder (default predict/)")
    p.add_argument("--no-plots", action="store_true", help="skip the per-run plots")
    p.add_argument("--json", action="store_true", help="print the summary as JSON")
    p.set_defaults(func=cmd_predict)
