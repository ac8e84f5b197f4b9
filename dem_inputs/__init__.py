"""LIGGGHTS input templates: scene -> deck (+ data files) and the run plan.

Each template module has ``render(scene) -> Rendered`` and a ``TEMPLATE_VERSION`` that enters
the job hash, so a changed template never reuses an old run.
"""

from __future__ import annotations

from typing import Any

from . import shear, tapping
from .deck import Rendered

TEMPLATES = {"simple_shear": shear, "tapping": tapping}


def render(scene: dict[str, Any]) -> Rendered:
    """Render the files of a validated scene."""
    return TEMPLATES[scene["scene"]["kind"]].render(scene)


def template_version(kind: str) -> str:
    return TEMPLATES[kind].TEMPLATE_VERSION


__all__ = ["Rendered", "render", "template_version", "TEMPLATES"]
