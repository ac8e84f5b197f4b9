"""``workbench cg``: coarse-grain a job directory or a dump file."""

from __future__ import annotations

import argparse
from pathlib import Path

from ..core.fields import Refusal
from .common import positive_float, positive_int, print_json


def cg_source(args: argparse.Namespace):
    """What ``workbench cg`` reads: a job directory (through its scene kind) or a dump file
    (with the column aliases and contact sets of ``--engine``)."""
    import dataclasses

    from dem_inputs import get_engine

    from ..cg import tool
    from ..jobs import JobError, read_job
    from ..kinds import get_kind
    from ..readers import union_ids

    exclude = union_ids(*args.exclude_ids) if args.exclude_ids else None
    path = Path(args.dump)
    if path.is_dir():
        try:
            job = read_job(path)
        except JobError as exc:
            raise Refusal(str(exc)) from None
        make = get_kind(job.kind).cg_source
        if make is None:
            raise Refusal(f"{path}: a {job.kind!r} job is not coarse-grained from its "
                          "directory; give the dump file instead")
        src = make(job)
        if args.contacts:
            src = dataclasses.replace(src, contacts=Path(args.contacts))
        if args.no_contacts:
            src = dataclasses.replace(src, contacts=None, contact_columns=None)
        if args.dt is not None:
            src = dataclasses.replace(src, dt=args.dt)
        src = dataclasses.replace(src, reader=args.reader)
        return dataclasses.replace(src, exclude=exclude) if exclude is not None else src
    engine = get_engine(args.engine)
    return tool.source(path, contacts=args.contacts,
                       columns=args.columns.split() if args.columns else None, dt=args.dt,
                       exclude_ids=exclude, aliases=engine.dump.aliases,
                       contact_column_sets=engine.dump.contact_column_sets,
                       reader=args.reader)


def cmd_cg(args: argparse.Namespace) -> int:
    """``workbench cg``: coarse-grain the dump or job directory of ``args``, write the table (CSV;
    and VTK / netCDF when asked), print what was averaged (or JSON); returns the exit code 0. A
    refused input raises :class:`~workbench.core.fields.Refusal` (exit 2)."""
    from ..cg import tool
    from ..export.outputs import check_outputs, write_outputs

    check_outputs(vtk=args.vtk, netcdf=args.netcdf)  # refused before the CG runs
    src = cg_source(args)
    table, info = tool.coarse_grain(src, axis=args.axis, kernel=args.kernel, width=args.width,
                                    points=args.points, progress=args.progress)
    from ..core.atomic import atomic_csv

    out = atomic_csv(table, args.out)
    info["table"] = str(out)
    info.update(write_outputs(table, info, vtk=args.vtk, netcdf=args.netcdf))
    if args.json:
        print_json(info)
    else:
        print(f"{info['frames_averaged']} of {info['frames_total']} frames averaged (steady from "
              f"frame {info['steady_start_frame']}, >= {info['n_blocks_min']} blocks); "
              f"{len(table)} row(s) -> "
              + ", ".join(str(info[k]) for k in ("table", "vtk", "netcdf") if info.get(k)))
        why = "" if info["contact_stress"] != "none" else (
            " (kinetic stress only: the dump has no per-atom virial c_sp[1..6] and no "
            "--contacts was given)")
        print(f"contact stress: {info['contact_stress']}{why}; {info['units']}")
    return 0


def register(sub) -> None:
    """Add the ``cg`` subcommand and its options to the subparsers ``sub``."""
    c = sub.add_parser("cg", help="coarse-grain a dump (or a shear job directory): profile "
                       "or box average with errors, as CSV")
    c.add_argument("dump", help="a dump custom file (.bin = binary) or a shear job directory")
    c.add_argument("--contacts", help="the matching pair/gran/local dump (contact stress)")
    c.add_argument("--no-contacts", action="store_true", help="a job directory: take the "
                   "contact stress from the per-atom virial even where contacts were dumped")
    c.add_argument("--columns", help="column names of a binary dump, space-separated")
    c.add_argument("--engine", default="liggghts", help="the engine that wrote a dump file "
                   "(its column names and contact sets; default liggghts)")
    c.add_argument("--reader", default="auto", choices=["auto", "numpy", "mdanalysis", "binary"],
                   help="particle dump reader: auto (binary for a binary dump, else numpy), "
                   "numpy (text, float64), mdanalysis (text, float32 positions), binary")
    c.add_argument("--dt", type=positive_float, help="timestep in s (times only; default 1)")
    c.add_argument("--axis", default="y", choices=["x", "y", "z", "none"],
                   help="resolved direction (default y), or none for the box average "
                   "(velocity fluctuations then about the box-mean velocity)")
    c.add_argument("--kernel", default="lucy", choices=["lucy", "gaussian", "heaviside"],
                   help="coarse-graining kernel (default lucy)")
    c.add_argument("--width", type=positive_float,
                   help="kernel width in m (default: the job's mean diameter)")
    c.add_argument("--points", type=positive_int, help="grid points (default 4 per width)")
    c.add_argument("--exclude-ids", action="append", help="a dump of ids left out of the "
                   "particle terms, repeatable (a job directory excludes its wall layers)")
    c.add_argument("--out", default="cg.csv", help="output CSV (default cg.csv)")
    c.add_argument("--vtk", help="also write the fields as a VTK grid for ParaView: .vti "
                   "(image data, even spacing) or .vtr (rectilinear); needs the vtk package")
    c.add_argument("--netcdf", help="also write the fields as netCDF with units and "
                   "conventions (for xarray); needs xarray")
    c.add_argument("--json", action="store_true", help="print what was averaged as JSON")
    c.add_argument("--progress", action="store_true", help="show a progress bar over the "
                   "frames")
    c.set_defaults(func=cmd_cg)
