"""``workbench profiles``: 1-D GSH against the plane-shear profiles of finished runs, with a
fitted material."""

from __future__ import annotations

import argparse
import math
from pathlib import Path

from .common import print_json


def _xi_text(row: dict) -> str:
    xi = row.get("xi_T_d")
    if xi is not None and math.isfinite(xi):
        return f"xi_T = {xi:.3g} +- {row['xi_T_err_d']:.2g} d"
    if row.get("xi_T_depends_on"):
        return f"xi_T not determined (depends on {row['xi_T_depends_on']})"
    return f"xi_T not determined ({row.get('xi_T_error', '')})"


def _phi_text(row: dict) -> str:
    if row.get("phi_status") == "predicted":
        return f"phi(y) z rms {row['z_rms_phi']:.2g}"
    if row.get("phi_depends_on"):
        return f"phi(y) not predicted (depends on {row['phi_depends_on']})"
    return f"phi(y) not predicted ({row.get('phi_reason', '')})"


def cmd_profiles(args: argparse.Namespace) -> int:
    """``workbench profiles``: the 1-D comparison of the finished wall-shear jobs of RUNS
    (selected by ``--select``) with ``--material`` into ``--out`` (default ``profiles/``):
    ``profiles_1d.csv``/``.md``/``.tex``, ``profiles_1d.png``, ``profiles_1d_reports.json``;
    one line per run (or the summary as JSON). Returns 0; bad input raises
    :class:`~workbench.core.fields.Refusal` (exit 2)."""
    from ..pipeline.predict import parse_select
    from ..pipeline.profiles_1d import profiles_of_runs

    res = profiles_of_runs(Path(args.runs), Path(args.material), Path(args.out or "profiles"),
                           parse_select(args.select))
    if args.json:
        print_json(res)
        return 0
    for row in res["rows"]:
        if "error" in row:
            print(f"{row['run_id']}: not compared ({row['error']})")
            continue
        print(f"{row['run_id']} (phi {row['phi']:.3g}, {row['shear_rate_nominal']:g}/s): "
              f"ell = {row['ell_d']:.3g} +- {row['ell_err_d']:.2g} d, {_xi_text(row)}; "
              f"v_x(y) z rms {row['z_rms_vx']:.2g}; {_phi_text(row)}")
    if res["needs"]:
        print("not determined by the material, and what would determine each (the table has "
              "the whole reasons):")
        for name, need in res["needs"].items():
            print(f"  {name}: {need}")
    if res["skipped"]:
        print(f"skipped (not plane shear between walls): {', '.join(res['skipped'])}")
    print(f"wrote {', '.join(Path(f).name for f in res['files'])} in "
          f"{Path(res['files'][0]).parent} (material {res['material']})")
    return 0


def register(sub) -> None:
    """Add the ``profiles`` subcommand and its options to the subparsers ``sub``."""
    p = sub.add_parser("profiles", help="1-D GSH against the wall-shear profiles of finished "
                       "runs: the T_g diffusion length xi_T from T_k(y), v_x(y) and phi(y) "
                       "predicted, with a fitted material")
    p.add_argument("runs", help="a runs directory (its finished plane-shear jobs), or a "
                   "sweep's report folder (that sweep's jobs)")
    p.add_argument("--material", required=True,
                   help="one flow's material.toml written by 'workbench fit --material'")
    p.add_argument("--select", action="append", metavar="KEY.PATH=VALUE",
                   help="compare only the jobs with this scene value (dotted keys as in "
                   "'workbench run --set'); repeatable")
    p.add_argument("--out", help="output folder (default profiles/)")
    p.add_argument("--json", action="store_true", help="print the summary as JSON")
    p.set_defaults(func=cmd_profiles)
