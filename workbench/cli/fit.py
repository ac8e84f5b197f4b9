"""``workbench fit``: GSH and mu(I) fits of DEM results (tables and plots)."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

from ..core.fields import Refusal
from .common import print_json


def _held_out(runs: Path, items: list[str] | None) -> tuple[dict[str, Any], list[Path]]:
    """The ``--hold-out`` selection (as ``workbench predict --select``:
    :mod:`workbench.pipeline.select_jobs`) and the finished jobs of ``runs`` it picks."""
    from ..pipeline.select_jobs import parse_select, selected_jobs

    select = parse_select(items, "--hold-out")
    return select, (selected_jobs(runs, select, "--hold-out") if select else [])


def _record_held_out(summary: dict[str, Any], out: Path, select: dict[str, Any],
                     held: list[Path]) -> None:
    """Name the held-out jobs in the summary and in ``out/fits.json`` (the fitted tables
    beside the material lack them, so ``workbench predict`` takes them as held out)."""
    from ..core.atomic import atomic_write

    summary["held_out"] = {"select": select, "jobs": [d.name for d in held],
                           "paths": [str(d) for d in held]}
    path = out / "fits.json"
    if path.is_file():
        data = json.loads(path.read_text())
        data["held_out"] = summary["held_out"]
        atomic_write(path, json.dumps(data, indent=2, default=float) + "\n")


def cmd_fit(args: argparse.Namespace) -> int:
    """``workbench fit``: fit every table of a runs directory (its finished jobs; those matching a
    ``--hold-out`` left out and named in ``fits.json``) or a results table (CSV/Parquet) into
    ``--out`` (default ``fits/``) and print the headline numbers (or the summary as JSON); returns
    0. A missing path, a runs directory without finished jobs, a ``--hold-out`` that matches
    nothing or everything, or an unusable table raises :class:`~workbench.core.fields.Refusal`
    (exit 2)."""
    from comparisons import columns, report

    from ..core import layout

    out = Path(args.out or "fits")
    results = Path(args.results)
    if not results.exists():
        raise Refusal(f"{results}: no such runs directory or results table")
    if args.hold_out and not results.is_dir():
        raise Refusal(f"--hold-out picks jobs by their scene values: give a runs directory, not "
                      f"the table {results}")
    held: list[Path] = []
    try:
        if results.is_dir():  # a runs directory: every table it yields
            from ..pipeline.collect import collect
            from ..pipeline.run import fit_tables

            dirs = sorted(p.parent for p in results.glob(f"*/{layout.SUMMARY}"))
            if not dirs:
                raise Refusal(f"{results}: no finished jobs (no */{layout.SUMMARY})")
            select, held = _held_out(results, args.hold_out)
            dirs = [d for d in dirs if d not in held]
            if not dirs:
                raise Refusal(f"--hold-out {' '.join(args.hold_out)}: every finished job of "
                              f"{results} is held out, none is left to fit")
            summary = fit_tables(collect(dirs, out), out)
            if "error" in summary:
                raise columns.TableError(summary["error"])
            if held:
                _record_held_out(summary, out, select, held)
            n = len(dirs)
        else:
            from ..kinds import all_kinds

            table = columns.load(results)
            sections = tuple(dict.fromkeys(s for k in all_kinds() for s in k.report))
            summary = report.run_fits({"results": table}, out, sections)
            n = len(table)
    except columns.TableError as exc:  # named by its path once
        text = str(exc)
        raise Refusal(text if text.startswith(str(results)) else f"{results}: {text}") from None
    if args.material:
        from comparisons.material_fit import write_materials

        summary["material"] = write_materials(summary, out)
    if args.json:
        print_json(summary)
    else:
        print(f"{n} runs" + (f" fitted; {len(held)} held out ({', '.join(args.hold_out)}): "
                             f"{', '.join(d.name for d in held)}" if held else ""))
        print_fits(summary)
    return 0


def print_fits(summary: dict[str, Any], out=None) -> None:
    """Print the headline numbers of a fit summary (``report.run_fits``'s dict): rheology, Bagnold
    exponents, cooling, compaction, transients, as far as present; to ``out`` (default stdout)."""
    out = out or sys.stdout

    def pm(v, e, digits=3):
        if v is None:
            return "-"
        return f"{v:.{digits}g} ± {e:.2g}" if e is not None else f"{v:.{digits}g}"

    r = summary.get("rheology")
    if r:
        print(f"rheology ({r['convention']}): preferred {r['preferred']}, AIC mu(I) "
              f"{r['aic_mu_I']}, AIC GSH {r['aic_gsh']}", file=out)
        if r.get("alpha_verdict"):
            lo, hi = r["alpha_window"]
            value = pm(r["alpha"], r["alpha_err"]) if r["alpha"] is not None else \
                r["alpha_verdict"]
            print(f"  small-I exponent alpha = {value} on I = {lo:.2g}-{hi:.2g} "
                  f"({r['alpha_n_points']} runs; GSH 2, mu(I) 1)", file=out)
        h = r.get("mu_hat") or {}
        if h.get("mu1") is not None:
            print(f"  gsh-mu ({h['convention']}): mu1 = {pm(h['mu1'], h['mu1_err'])}, "
                  f"mu2 = {pm(h['mu2'], h['mu2_err'])}", file=out)
        from comparisons.claims_stats import P_FAIL

        for d in r.get("density_independence", []):
            if d["p_value"] is not None:  # decided as the claim decides it (comparisons.claims)
                print(f"  {d['quantity']} across {d['n_phi']} phi: mean "
                      f"{pm(d['mean'], d['mean_err'])}, chi2 {d['chi2']:.3g}, p = "
                      f"{d['p_value']:.3g} ("
                      f"{'depends' if d['p_value'] < P_FAIL else 'independent'} of density "
                      f"at p < {P_FAIL:g})", file=out)
    for b in summary.get("bagnold", []):
        n = pm(b["n"], b["n_err"]) if b["n"] is not None else b.get("n_verdict", "-")
        print(f"  phi {b['phi']:g}: T_k ~ v_s^n, n = {n}", file=out)
    for c in summary.get("cooling", []):
        if c["m"] is not None:
            print(f"cessation (phi {c['phi']:.3f}): T_k ~ (1+t/tau)^-m, m = "
                  f"{pm(c['m'], c['m_err'])} (GSH/Haff 2; z = {c['z_m_vs_2']:.2g})", file=out)
        elif c.get("m_verdict"):
            print(f"cessation (phi {c['phi']:.3f}): m {c['m_verdict']}", file=out)
    for c in summary.get("compaction", []):
        aics = ", ".join(f"{law} {c[f'aic_{law}']:.1f}" if c[f"aic_{law}"] is not None else
                         f"{law} failed" for law in ("inverse_log", "gsh"))
        print(f"compaction Gamma {c['gamma']:g}: phi {c['phi_initial']:.4f} -> "
              f"{c['phi_final']:.4f}; preferred {c['preferred']} (AIC {aics})", file=out)
    for t in summary.get("transients", []):
        if t["lambda_f"] is not None:
            print(f"3b-6 (phi {t['phi']:.3f}): lambda f = {pm(t['lambda_f'], t['lambda_f_err'])}"
                  f", lambda1 f = {pm(t['lambda1_f'], t['lambda1_f_err'])}", file=out)
    tables = summary["tables"]
    if tables:
        folder = Path(tables[0]).parent
        names = sorted({Path(t).stem for t in tables if t.endswith(".csv")})
        print(f"  tables (csv, md, tex) in {folder}: {', '.join(names)}; fit reports: "
              "fit_reports.json", file=out)
    if summary["plots"]:
        print(f"  plots: {', '.join(Path(p).name for p in summary['plots'])}", file=out)
    if summary.get("html"):
        print(f"  all on one page: {summary['html']}", file=out)
    if summary.get("material"):
        print(f"  fitted material: {', '.join(summary['material'])}", file=out)



def register(sub) -> None:
    """Add the ``fit`` subcommand and its options to the subparsers ``sub``."""
    f = sub.add_parser("fit", help="fit GSH and mu(I) to DEM results: tables and plots")
    f.add_argument("results", help="a runs directory (every table its finished jobs yield), "
                   "or a results table (.csv/.parquet, columns as in comparisons/columns.py)")
    f.add_argument("--out", help="output folder (default fits/)")
    f.add_argument("--json", action="store_true", help="print the fit summary as JSON")
    f.add_argument("--material", action="store_true",
                   help="also write material.toml (a gsh_model.Material of what the runs "
                   "determine, with errors, intervals and observables; a workbench gsh scene "
                   "reads it as [material] file = ...) and identifiability.csv/.md (per "
                   "coefficient: determined, fixed by assumption, or not determined and what "
                   "run would)")
    f.add_argument("--hold-out", action="append", metavar="KEY.PATH=VALUE",
                   help="leave the finished jobs with this scene value out of the fit (dotted "
                   "keys as in 'workbench predict --select'; repeatable: a job must match all); "
                   "fits.json names them and 'workbench predict' takes them as held out")
    f.set_defaults(func=cmd_fit)
