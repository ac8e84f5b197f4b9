"""What a scene kind registers, in one record (:class:`SceneKind`): its schema tables, its
template per engine, its summarizer, the rows it contributes to the sweep tables, its report
sections, its presets, how its progress is followed and how its summary is shown.

Outside the registry no code compares a kind to a string: it asks the kind's record.
"""

from __future__ import annotations

import re
from collections.abc import Callable
from dataclasses import dataclass, field
from importlib.resources.abc import Traversable
from pathlib import Path
from typing import Any

from workbench.core.fields import Field, Problem

Scene = dict[str, Any]


def _no_problems(scene: Scene, given: set[str]) -> list[Problem]:
    return []


@dataclass(frozen=True)
class Template:
    """One engine's template for a kind: ``render(scene) -> Rendered`` and its version (which
    enters the job hash); ``extend(scene, k, steps, restart) -> Rendered`` when the kind's
    averaging window can be lengthened (``--target``)."""

    render: Callable[[Scene], Any]
    version: str
    extend: Callable[[Scene, int, int, str], Any] | None = None
    #: why a rendered plan cannot be extended (None: it can)
    extend_refusal: Callable[[Any], str | None] | None = None
    #: what a scene will cost (``dem_inputs.plans.Budget``), without rendering it
    budget: Callable[[Scene], Any] | None = None
    #: what this engine's template cannot do for a scene (refused before anything runs)
    check: Callable[[Scene], list[Problem]] | None = None


@dataclass(frozen=True)
class Progress:
    """How a run's progress is followed: ``unit`` and either the engine's thermo step
    (``marker`` None) or a regex whose group 1 counts the units (plus ``offset``)."""

    unit: str = "step"
    marker: re.Pattern[str] | None = None
    offset: int = 0


@dataclass(frozen=True)
class TableSpec:
    """A table the kind contributes to a sweep report: ``rows(job)`` gives a DataFrame (or
    None) for one finished job (a :class:`workbench.jobs.JobRecord`); the rows of all jobs are
    concatenated, passed through ``check`` and written as CSV (and Parquet)."""

    name: str
    rows: Callable[[Any], Any]
    check: Callable[[Any], Any] | None = None
    parquet: bool = False


@dataclass(frozen=True)
class SceneKind:
    """One scene kind, as registered (:func:`workbench.kinds.register`): its name and description,
    its ``[geometry]`` and ``[protocol]`` tables, its observables, its template per engine, its plan
    and summary record types, its summarizer and cross-key check, the effects it turns on or needs,
    its tables and report sections, its presets, how its progress is followed, how ``workbench run``
    shows its summary and how ``workbench cg`` reads its job directory."""

    name: str
    description: str
    #: the kind's own scene tables: ``[geometry]`` and ``[protocol]``
    geometry: dict[str, Field]
    protocol: dict[str, Field]
    observables: tuple[str, ...]
    default_observables: tuple[str, ...]
    #: engine name -> its template
    templates: dict[str, Template]
    #: the record types of its ``plan.json`` and ``summary.json``
    plan_type: type
    summary_type: type
    #: ``summarize(job_dir, plan) -> summary`` (what a run measured, SI, with errors)
    summarize: Callable[[Path, Any], Any]
    #: checks across keys that only this kind has
    check: Callable[[Scene, set[str]], list[Problem]] = _no_problems
    #: effects on by default for this kind (``effects.gravity`` unset), and effects it needs
    effect_defaults: dict[str, bool] = field(default_factory=dict)
    required_effects: tuple[str, ...] = ()
    tables: tuple[TableSpec, ...] = ()
    #: report sections (``comparisons.sections.Section``) run on the collected tables
    report: tuple[Any, ...] = ()
    #: a folder of ``<preset>.toml`` files
    presets: Traversable | Path | None = None
    progress: Progress = Progress()
    #: the lines ``workbench run`` prints for a summary
    format_summary: Callable[[Any], list[str]] = lambda summary: []
    #: ``workbench cg JOB``: ``cg_source(job) -> workbench.cg.tool.Source`` (None: refused)
    cg_source: Callable[[Any], Any] | None = None
    #: dotted scene keys that change only what a run does after its steady window (simple
    #: shear: the cessation): runs whose scenes differ only in these have one steady state
    #: (:func:`workbench.pipeline.steady.steady_group`)
    after_steady: tuple[str, ...] = ()

    def template(self, engine: str) -> Template:
        """The kind's template for ``engine``; a :class:`KeyError` naming the engines it has
        otherwise."""
        try:
            return self.templates[engine]
        except KeyError:
            raise KeyError(f"scene kind {self.name!r} has no template for engine {engine!r}; "
                           f"engines: {', '.join(self.templates)}") from None

    def preset_names(self) -> list[str]:
        """The names of the kind's presets (the ``.toml`` files of ``presets``, without the suffix),
        sorted; empty without a presets folder."""
        if self.presets is None:
            return []
        return sorted(p.name[:-5] for p in self.presets.iterdir() if p.name.endswith(".toml"))

    def preset_text(self, name: str) -> str:
        """The TOML text of the kind's preset ``name``."""
        assert self.presets is not None
        return (self.presets / f"{name}.toml").read_text()
