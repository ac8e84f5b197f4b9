"""The simple-shear scene kind: plane shear between rough grain walls (LIGGGHTS, LAMMPS) or
homogeneous Lees-Edwards shear (LAMMPS); its schema, templates, summary, tables, report
sections and presets, registered as one record."""

from __future__ import annotations

from importlib import resources

from comparisons import sections
from comparisons.columns import check as check_results
from dem_inputs.lammps import shear as lammps_shear
from dem_inputs.liggghts import shear as liggghts_shear
from dem_inputs.plans import ShearPlan
from workbench.measure.homogeneous import summarize_homogeneous
from workbench.measure.shear import summarize_shear
from workbench.measure.summaries import ShearSummary

from ..spec import Progress, SceneKind, TableSpec, Template
from . import display, schema, tables


def summarize(job_dir, plan: ShearPlan) -> ShearSummary:
    """Plane shear between walls: the central slab; Lees-Edwards: every grain."""
    if plan.geometry == "lees_edwards":
        return summarize_homogeneous(job_dir, plan)
    return summarize_shear(job_dir, plan)


KIND = SceneKind(
    name="simple_shear",
    description="plane simple shear between rough walls of grains",
    geometry=schema.GEOMETRY, protocol=schema.PROTOCOL,
    observables=schema.OBSERVABLES, default_observables=schema.DEFAULT_OBSERVABLES,
    templates={"liggghts": Template(liggghts_shear.render, liggghts_shear.TEMPLATE_VERSION,
                                    liggghts_shear.extension,
                                    liggghts_shear.extension_refusal,
                                    liggghts_shear.budget, liggghts_shear.check),
               "lammps": Template(lammps_shear.render, lammps_shear.TEMPLATE_VERSION,
                                  budget=lammps_shear.budget, check=lammps_shear.check)},
    plan_type=ShearPlan, summary_type=ShearSummary, summarize=summarize,
    check=schema.check,
    tables=(TableSpec("results", tables.results_rows, check=check_results, parquet=True),
            TableSpec("cessation", tables.cessation_rows),
            TableSpec("transients", tables.transient_rows)),
    report=(sections.RHEOLOGY, sections.COOLING, sections.TRANSIENTS),
    presets=resources.files(__name__) / "presets",
    progress=Progress("step"), format_summary=display.format_summary,
    cg_source=tables.cg_source,
    after_steady=("protocol.cessation", "protocol.cessation_time", "protocol.cessation_frames"))
