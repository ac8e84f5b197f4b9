"""The tapping scene kind: a column of grains under gravity on a tapped base (LIGGGHTS)."""

from __future__ import annotations

import re
from importlib import resources

from comparisons import sections
from dem_inputs.liggghts import tapping as liggghts_tapping
from dem_inputs.plans import TappingPlan
from workbench.measure.summaries import TappingSummary
from workbench.measure.tapping import summarize_tapping

from ..spec import Progress, SceneKind, TableSpec, Template
from . import schema, tables

KIND = SceneKind(
    name="tapping", description="compaction of a column by repeated taps of its base",
    geometry=schema.GEOMETRY, protocol=schema.PROTOCOL,
    observables=schema.OBSERVABLES, default_observables=schema.DEFAULT_OBSERVABLES,
    templates={"liggghts": Template(liggghts_tapping.render, liggghts_tapping.TEMPLATE_VERSION,
                                    budget=liggghts_tapping.budget)},
    plan_type=TappingPlan, summary_type=TappingSummary, summarize=summarize_tapping,
    effect_defaults={"gravity": True}, required_effects=("gravity",),
    tables=(TableSpec("tapping", tables.tapping_rows),),
    report=(sections.COMPACTION,),
    presets=resources.files(__name__) / "presets",
    progress=Progress("tap", marker=re.compile(r"^WB tap (\d+) "), offset=1),
    format_summary=tables.format_summary)
