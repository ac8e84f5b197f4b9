"""Runs that share one steady state: scenes that differ only in what their kind does after
the steady window (``SceneKind.after_steady``; simple shear: ``protocol.cessation``,
``cessation_time``, ``cessation_frames``). A cessation run is the grid run of the same scene
otherwise, with the walls stopped after its averaging window: the same simulation up to
there, so the same steady numbers (to every digit, with the same seed). Such runs share
:func:`steady_group`; the collected results table carries it (column ``steady_group``), so
that the fits take that steady state once (:mod:`comparisons.duplicates`), and a sweep
refuses to fit one of them while holding out the other
(:func:`workbench.pipeline.sweep.held_out_conflicts`).
"""

from __future__ import annotations

import copy
import hashlib
import json
from typing import Any

from workbench.kinds import get_kind


def steady_group(scene: dict[str, Any]) -> str:
    """The key (12 hex digits) that runs share when their scenes (full mappings) differ
    only in their kind's ``after_steady`` keys; the seed counts (another seed, another
    steady state).

    >>> from workbench.scenes import load_scene
    >>> grid = load_scene("ci-shear").data
    >>> ces = load_scene("ci-shear", {"protocol.cessation": True,
    ...                               "protocol.cessation_time": 5.0}).data
    >>> seed = load_scene("ci-shear", {"protocol.cessation": True, "numerics.seed": 7}).data
    >>> steady_group(grid) == steady_group(ces), steady_group(grid) == steady_group(seed)
    (True, False)
    """
    sc = copy.deepcopy(scene)
    for dotted in get_kind(sc["scene"]["kind"]).after_steady:
        section, key = dotted.split(".", 1)
        sc.get(section, {}).pop(key, None)
    return hashlib.sha256(json.dumps(sc, sort_keys=True).encode()).hexdigest()[:12]


__all__ = ["steady_group"]
