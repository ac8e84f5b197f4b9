"""The scene schema as JSON Schema (draft 2020-12), for editors that check TOML files against a
JSON Schema as they are typed (e.g. taplo, "Even Better TOML"): ``workbench schema --json``.

Each key carries its type, default, allowed range or choices and its description with the
unit; ``[geometry]`` and ``[protocol]`` depend on ``scene.kind`` (one ``if``/``then`` per
registered kind). The workbench's own validation stays the reference: it also checks rules
across keys that JSON Schema does not express (e.g. exactly one of ``volume_fraction`` and
``pressure``).

>>> s = scene_json_schema()
>>> s["properties"]["contact"]["properties"]["restitution"]["exclusiveMinimum"]
0
"""

from __future__ import annotations

from typing import Any

from workbench.core.fields import NUM, Field
from workbench.core.names import NAME_PATTERN
from workbench.kinds import all_kinds

from .schema import KIND_DEPENDENT, SECTIONS, SHARED


def field_schema(f: Field) -> dict[str, Any]:
    """One key: its JSON type, range, choices, default and description."""
    out: dict[str, Any] = {"description": f.doc + (f" [{f.unit}]" if f.unit else "")}
    if f.type is bool:
        out["type"] = "boolean"
    elif f.type is int:
        out["type"] = "integer"
    elif f.type is NUM:
        out["type"] = "number"
    elif f.type is list:
        out["type"] = "array"
        out["items"] = {"type": "string"}
        if f.item_choices:
            out["items"]["enum"] = list(f.item_choices)
    else:
        out["type"] = "string"
    if f.choices is not None:
        out["enum"] = list(f.choices)
    if f.lo is not None:
        out["exclusiveMinimum" if f.lo_open else "minimum"] = f.lo
    if f.hi is not None:
        out["exclusiveMaximum" if f.hi_open else "maximum"] = f.hi
    if f.default is not None:
        out["default"] = f.default
    return out


def _table(fields: dict[str, Field]) -> dict[str, Any]:
    return {"type": "object", "additionalProperties": False,
            "properties": {k: field_schema(f) for k, f in fields.items()}}


def scene_json_schema() -> dict[str, Any]:
    """The scene schema as a JSON Schema (draft 2020-12) mapping: one object per section with every
    key's type, range, default and description; ``[geometry]`` and ``[protocol]`` per registered
    kind (``if``/``then`` on ``scene.kind``)."""
    kinds = all_kinds()
    props: dict[str, Any] = {}
    for section in SECTIONS:
        if section in KIND_DEPENDENT:
            props[section] = {"type": "object"}
        else:
            props[section] = _table(SHARED[section])
    props["scene"]["properties"]["kind"]["enum"] = [k.name for k in kinds]
    props["scene"]["properties"]["name"]["pattern"] = f"^{NAME_PATTERN}$"
    props["scene"]["required"] = ["kind"]
    # the observables a scene may ask for depend on its kind: the union here, each kind's own
    # in its if/then below (the workbench's validation says which kind lacks one)
    props["outputs"]["properties"]["observables"]["items"]["enum"] = sorted(
        {o for k in kinds for o in k.observables})
    return {
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "$id": "https://granular-workbench.invalid/scene.schema.json",
        "title": "Granular workbench scene", "type": "object",
        "additionalProperties": False, "required": ["scene"], "properties": props,
        "allOf": [{"if": {"properties": {"scene": {"properties": {"kind": {"const": k.name}}}}},
                   "then": {"properties": {s: _table(getattr(k, s)) for s in KIND_DEPENDENT}}}
                  for k in kinds],
    }
