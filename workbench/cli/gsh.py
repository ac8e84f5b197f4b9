"""``workbench gsh``: integrate a continuum (GSH) scene."""

from __future__ import annotations

import argparse
from pathlib import Path

from ..core.fields import Refusal
from ..core.layout import SUMMARY
from .common import print_json


def cmd_gsh(args: argparse.Namespace) -> int:
    """``workbench gsh``: integrate a continuum scene, write ``timeseries.csv``, ``timeseries.png``
    and ``summary.json`` into ``--out`` (default ``runs/gsh-<name>``) and print the final state (or
    JSON). Returns 1 when the integration failed, else 0; a scene refused when it is read and
    checked (before anything runs) raises :class:`~workbench.core.fields.Refusal` (exit 2). An
    error raised once the integration has started is not a refusal: it propagates (exit 1)."""
    from gsh_model import scene as gsh_scene

    from ..core.atomic import atomic_write_json

    try:  # reading and checking the scene: every error here is a refusal
        built = gsh_scene.build(gsh_scene.load(args.scene))
    except ValueError as exc:  # ContinuumSceneError, ProtocolError, a bad material value
        raise Refusal(str(exc)) from None
    result, summary = gsh_scene.integrate_built(built)
    out = Path(args.out or f"runs/gsh-{Path(args.scene).stem}")
    summary["files"] = gsh_scene.write_outputs(result, out)
    atomic_write_json(out / SUMMARY, summary)
    if args.json:
        print_json(summary)
    else:
        f = summary["final"]
        print(f"GSH {summary['protocol']}: {summary['status']} after {summary['n_rhs']} "
              f"right-hand-side evaluations")
        print(f"  final: T_g = {f['T_g']:.6g} 1/s, u_s = {f['u_s']:.6g}, Delta = "
              f"{f['Delta']:.6g}, rho = {f['rho']:.6g} kg/m^3, P = {f['P']:.6g} Pa, "
              f"sigma_s = {f['sigma_s']:.6g} Pa")
        print(f"  wrote {summary['files']['csv']} and {summary['files']['png']}")
    return 0 if summary["success"] or summary["status"] != "failed" else 1


def register(sub) -> None:
    """Add the ``gsh`` subcommand and its options to the subparsers ``sub``."""
    g = sub.add_parser("gsh", help="integrate a continuum (GSH) scene: CSV, PNG and a summary")
    g.add_argument("scene", help="continuum scene TOML, or a bundled example "
                   "(critical-approach, creep)")
    g.add_argument("--out", help="output folder (default runs/gsh-<name>)")
    g.add_argument("--json", action="store_true", help="print the summary as JSON")
    g.set_defaults(func=cmd_gsh)
