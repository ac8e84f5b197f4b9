"""The parts of the fit report, as records the scene kinds register (``SceneKind.report``):
each names the tables it needs and how it runs. Importing this module imports no fitting
code (scipy, matplotlib): a kind's registration, and with it ``workbench run`` and
``workbench status``, stays cheap; the section's code is imported when it runs.

>>> RHEOLOGY.name, RHEOLOGY.needs
('rheology', ('results',))
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from importlib import import_module
from typing import Any

SectionRun = Callable[[dict[str, Any], Any, dict, dict], list[str]]


@dataclass(frozen=True)
class Section:
    """One part of the fit report: the tables it ``needs`` and ``run(tables, out, reports,
    summary) -> files``. Scene kinds list the sections of the tables they contribute."""

    name: str
    needs: tuple[str, ...]
    run: SectionRun


def _lazy(function: str) -> SectionRun:
    """``comparisons.report.<function>``, imported at the first call."""
    def run(tables, out, reports, summary):
        return getattr(import_module("comparisons.report"), function)(tables, out, reports,
                                                                       summary)
    run.__name__ = run.__qualname__ = function
    return run


RHEOLOGY = Section("rheology", ("results",), _lazy("_rheology_section"))
COOLING = Section("cooling", ("cessation",), _lazy("_cooling_section"))
TRANSIENTS = Section("transients", ("transients",), _lazy("_transients_section"))
COMPACTION = Section("compaction", ("tapping",), _lazy("_compaction_section"))
SECTIONS = (RHEOLOGY, COOLING, COMPACTION, TRANSIENTS)

__all__ = ["COMPACTION", "COOLING", "RHEOLOGY", "SECTIONS", "TRANSIENTS", "Section"]
