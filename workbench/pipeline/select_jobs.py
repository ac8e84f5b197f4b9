"""``--select key=value``: the finished jobs of a runs directory chosen by scene values (also
``workbench fit --hold-out``: the refusals name the option given as ``option``).

A key that no finished job has (a typo) is refused naming the closest keys (or the keys of its
section, or the sections); a known key whose value matches nothing is refused listing the
values the finished jobs have. Both are a :class:`~workbench.core.fields.Refusal` (exit 2).
"""

from __future__ import annotations

import difflib
import tomllib
from pathlib import Path
from typing import Any

import pandas as pd

from workbench.core import layout
from workbench.core.fields import Refusal

#: at most this many values of a key are listed when a value matches no job
SHOWN_VALUES = 12


def parse_select(items: list[str] | None, option: str = "--select") -> dict[str, Any]:
    """``key=value`` strings (dotted scene keys; values as TOML, else strings).

    >>> parse_select(["protocol.shear_rate=8", "numerics.engine=lammps"])
    {'protocol.shear_rate': 8, 'numerics.engine': 'lammps'}
    """
    out: dict[str, Any] = {}
    for item in items or []:
        key, sep, text = item.partition("=")
        if not sep or not key.strip() or "." not in key:
            raise Refusal(f"{option} {item!r}: expected a dotted scene key and a value, e.g. "
                          "protocol.shear_rate=8")
        try:
            value = tomllib.loads(f"v = {text}")["v"]
        except tomllib.TOMLDecodeError:
            value = text
        out[key.strip()] = value
    return out


def unknown_key(key: str, keys: list[str], where: str, option: str = "--select") -> str:
    """The refusal of a ``--select`` key that is not among ``keys`` (the scene keys of the
    finished jobs of ``where``): the closest keys (its section, or the nearest section, and
    the names nearest its name), else that section's keys, else the sections.

    >>> keys = ["protocol.shear_rate", "protocol.strain", "numerics.seed"]
    >>> unknown_key("protocol.shear_rat", keys, "runs")
    '--select protocol.shear_rat: not a scene key of the finished jobs of runs (closest: protocol.shear_rate)'
    >>> unknown_key("protocl.x", keys, "runs")
    '--select protocl.x: not a scene key of the finished jobs of runs (the protocol keys: protocol.shear_rate, protocol.strain)'
    >>> unknown_key("nosuch.seed", keys, "runs")
    '--select nosuch.seed: not a scene key of the finished jobs of runs (the sections: numerics, protocol)'
    """  # noqa: E501
    sections = sorted({k.split(".", 1)[0] for k in keys})
    section, _, name = key.partition(".")
    if section not in sections:
        near = difflib.get_close_matches(section, sections, n=1, cutoff=0.6)
        if not near:
            return (f"{option} {key}: not a scene key of the finished jobs of {where} (the "
                    f"sections: {', '.join(sections)})")
        section = near[0]
    names = sorted(k.split(".", 1)[1] for k in keys if k.startswith(section + "."))
    close = difflib.get_close_matches(name, names, n=3, cutoff=0.6)
    hint = ("closest: " + ", ".join(f"{section}.{n}" for n in close) if close else
            f"the {section} keys: " + ", ".join(f"{section}.{n}" for n in names))
    return f"{option} {key}: not a scene key of the finished jobs of {where} ({hint})"


def _shown(v: Any) -> str:
    if isinstance(v, float):
        return f"{v:g}"
    return repr(v) if isinstance(v, str) else str(v)


def values_of(table: pd.DataFrame, key: str) -> str:
    """The distinct values of ``key`` in ``table`` (sorted, at most :data:`SHOWN_VALUES`).

    >>> values_of(pd.DataFrame({"k": [50.0, 25.0, 50.0, None]}), "k")
    '25, 50'
    """
    vals = [v.item() if hasattr(v, "item") else v for v in table[key].dropna().unique()]
    vals = sorted(vals, key=lambda v: (0, float(v), "") if isinstance(v, (int, float))
                  and not isinstance(v, bool) else (1, 0.0, str(v)))
    more = len(vals) - SHOWN_VALUES
    return ", ".join(_shown(v) for v in vals[:SHOWN_VALUES]) + (f", ... ({more} more)"
                                                                if more > 0 else "")


def selected_jobs(runs: Path, select: dict[str, Any], option: str = "--select") -> list[Path]:
    """The finished job directories of ``runs`` whose scene values match ``select``
    (refusals name ``option``)."""
    from workbench.results import open_runs

    if not runs.is_dir():
        raise Refusal(f"{runs}: no such runs directory")
    dirs = sorted(p.parent for p in runs.glob(f"*/{layout.SUMMARY}"))
    if not dirs:
        raise Refusal(f"{runs}: no finished jobs (no */{layout.SUMMARY})")
    if not select:
        return dirs
    finished = open_runs(runs).finished
    keys = sorted(c for c in finished.table.columns if "." in c)
    for key in select:
        if key not in keys:
            raise Refusal(unknown_key(key, keys, str(runs), option))
    found = finished.find(**{k.replace(".", "__"): v for k, v in select.items()})
    names = set(found.table["job"]) if len(found) else set()
    chosen = [d for d in dirs if d.name in names]
    if not chosen:
        shown = ", ".join(f"{k}={v!r}" for k, v in select.items())
        have = "; ".join(f"{k} has {values_of(finished.table, k)}" for k in select)
        raise Refusal(f"{option} {shown}: no finished job of {runs} matches (the finished "
                      f"jobs: {have})")
    return chosen


__all__ = ["parse_select", "selected_jobs", "unknown_key", "values_of"]
