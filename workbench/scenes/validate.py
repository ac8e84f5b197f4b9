"""Validation of a raw scene mapping against the schema, before anything is launched.

Every problem is collected (not only the first) and reported with the dotted key, the value
and the allowed range. The result is the complete scene with defaults filled in.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass
from typing import Any

from dem_inputs.timescales import contact_time_hooke, rayleigh_time

from .schema import (
    DEFAULT_OBSERVABLES,
    FIELDS,
    KIND_DEPENDENT,
    KINDS,
    NUM,
    OBSERVABLES,
    Field,
    fields_for,
)


@dataclass(frozen=True)
class Problem:
    key: str
    value: Any
    message: str

    def __str__(self) -> str:
        shown = "" if self.value is _MISSING else f" = {self.value!r}"
        return f"{self.key}{shown}: {self.message}"


class SceneError(ValueError):
    """A scene was refused; ``problems`` lists every offending key."""

    def __init__(self, problems: list[Problem], source: str = "scene"):
        self.problems = problems
        self.source = source
        lines = "\n".join(f"  - {p}" for p in problems)
        super().__init__(f"{source}: refused ({len(problems)} problem(s)):\n{lines}")


_MISSING = object()


def _type_ok(field: Field, value: Any) -> bool:
    if isinstance(value, bool):
        return field.type is bool
    if field.type is NUM:
        return isinstance(value, (int, float))
    if field.type is int:
        return isinstance(value, int)
    if field.type is list:
        return isinstance(value, list) and all(isinstance(v, str) for v in value)
    return isinstance(value, field.type)


def _type_name(field: Field) -> str:
    return {bool: "true or false", int: "an integer", str: "a string",
            list: "a list of strings"}.get(field.type, "a number")  # type: ignore[arg-type]


def validate(raw: dict[str, Any], source: str = "scene") -> tuple[dict[str, Any], set[str]]:
    """Check ``raw`` and return ``(full_scene, explicit_keys)``.

    ``explicit_keys`` are the dotted keys the user gave (the rest are defaults).
    Raises :class:`SceneError` naming every bad key.

    >>> scene, given = validate({"scene": {"kind": "tapping"}, "protocol": {"gamma": 2.0}})
    >>> scene["protocol"]["gamma"], scene["effects"]["gravity"], "protocol.gamma" in given
    (2.0, True, True)
    >>> validate({"scene": {"kind": "tapping"}, "protocol": {"gamma": -1}})
    Traceback (most recent call last):
    ...
    workbench.scenes.validate.SceneError: scene: refused (1 problem(s)):
      - protocol.gamma = -1: out of range; allowed 0 < value <= 100
    """
    problems: list[Problem] = []
    if not isinstance(raw, dict):
        raise SceneError([Problem("<top>", raw, "a scene must be a table")], source)

    kind = raw.get("scene", {}).get("kind", _MISSING) if isinstance(raw.get("scene"), dict) \
        else _MISSING
    if kind is _MISSING:
        raise SceneError([Problem("scene.kind", _MISSING, "missing; allowed one of "
                                  + ", ".join(repr(k) for k in KINDS))], source)
    if kind not in KINDS:
        raise SceneError([Problem("scene.kind", kind, "unknown kind; allowed one of "
                                  + ", ".join(repr(k) for k in KINDS))], source)

    out: dict[str, Any] = {}
    given: set[str] = set()
    for section in raw:
        if section not in FIELDS:
            problems.append(Problem(section, _MISSING, "unknown section; allowed: "
                                    + ", ".join(FIELDS)))
    for section in FIELDS:
        spec = fields_for(section, kind)
        table = raw.get(section, {})
        if not isinstance(table, dict):
            problems.append(Problem(section, table, "must be a table"))
            table = {}
        values: dict[str, Any] = {}
        for key, value in table.items():
            dotted = f"{section}.{key}"
            if key not in spec:
                where = f"[{section}] for kind {kind!r}" if section in KIND_DEPENDENT \
                    else f"[{section}]"
                problems.append(Problem(dotted, value, f"unknown key; allowed in {where}: "
                                        + ", ".join(spec)))
                continue
            field = spec[key]
            if not _type_ok(field, value):
                problems.append(Problem(dotted, value, f"wrong type; expected {_type_name(field)}"))
                continue
            if field.choices is not None and value not in field.choices:
                problems.append(Problem(dotted, value, "not allowed; allowed "
                                        + field.describe_range()))
                continue
            if field.type in (NUM, int) and not field.in_range(value):
                problems.append(Problem(dotted, value, "out of range; allowed "
                                        + field.describe_range()))
                continue
            values[key] = float(value) if field.type is NUM else copy.deepcopy(value)
            given.add(dotted)
        for key, field in spec.items():
            values.setdefault(key, copy.deepcopy(field.default))
        out[section] = values

    if not problems:
        problems.extend(_cross_checks(out, given, kind))
    if problems:
        raise SceneError(problems, source)
    return out, given


def _cross_checks(s: dict[str, Any], given: set[str], kind: str) -> list[Problem]:
    """Rules that involve more than one key."""
    p: list[Problem] = []
    prot, eff, con, part = s["protocol"], s["effects"], s["contact"], s["particles"]

    # effects: only what the scene asks for, and nothing asked for without its parameters
    if eff["gravity"] is None:
        eff["gravity"] = kind == "tapping"
    if kind == "tapping" and not eff["gravity"]:
        p.append(Problem("effects.gravity", False, "tapping needs gravity; allowed true"))
    for effect, key in (("rolling_friction", "rolling_friction"),
                        ("cohesion", "cohesion_energy_density")):
        if con[key] > 0 and not eff[effect]:
            p.append(Problem(f"contact.{key}", con[key], f"set, but effects.{effect} is false; "
                             f"enable the effect or remove the key"))
        if eff[effect] and con[key] <= 0:
            p.append(Problem(f"contact.{key}", con[key], f"effects.{effect} is true; allowed "
                             "value > 0"))
    if "contact.characteristic_velocity" in given and con["model"] != "hooke":
        p.append(Problem("contact.characteristic_velocity", con["characteristic_velocity"],
                         "only used with contact.model = 'hooke'"))
    if con["model"] == "hooke" and eff["cohesion"]:
        p.append(Problem("contact.model", "hooke", "SJKR cohesion is used with 'hertz' here"))

    obs = s["outputs"]["observables"]
    allowed = OBSERVABLES[kind]
    if obs is None:
        s["outputs"]["observables"] = list(DEFAULT_OBSERVABLES[kind])
    else:
        bad = [o for o in obs if o not in allowed]
        if bad or not obs:
            p.append(Problem("outputs.observables", obs, "allowed a non-empty list of "
                             + ", ".join(repr(a) for a in allowed)))

    if kind == "simple_shear":
        has_phi, has_p = prot["volume_fraction"] is not None, prot["pressure"] is not None
        if has_phi == has_p:
            p.append(Problem("protocol.volume_fraction", prot["volume_fraction"],
                             "give exactly one of protocol.volume_fraction (constant volume) "
                             "and protocol.pressure (pressure control)"))
        if prot["steady_strain"] >= prot["strain"]:
            p.append(Problem("protocol.steady_strain", prot["steady_strain"],
                             f"must be below protocol.strain = {prot['strain']:g}; allowed "
                             f"0 <= value < {prot['strain']:g}"))
        if prot["cessation"] and has_p:
            p.append(Problem("protocol.cessation", True, "shear cessation is run at constant "
                             "volume; use protocol.volume_fraction, or set cessation = false"))
        for key in ("cessation_time", "cessation_frames"):
            if f"protocol.{key}" in given and not prot["cessation"]:
                p.append(Problem(f"protocol.{key}", prot[key], "only used with "
                                 "protocol.cessation = true"))
        if not has_p and "protocol.initial_volume_fraction" in given:
            p.append(Problem("protocol.initial_volume_fraction", prot["initial_volume_fraction"],
                             "only used with protocol.pressure"))
        if not p:
            from dem_inputs.geometry import shear_box

            box = shear_box(s)
            need = 2 * s["geometry"]["wall_layer_d"] + 4.0
            if box.gap_d < need:
                p.append(Problem("particles.count", part["count"],
                                 f"gives a gap of {box.gap_d:.2f} d between the walls; need at "
                                 f"least {need:.1f} d (raise the count or lower geometry.lx_d / "
                                 "geometry.lz_d)"))

    # timestep: the Rayleigh fraction is range-checked by the schema; the Hooke law has its own
    # collision time, which must be resolved by at least 20 steps.
    frac = s["numerics"]["timestep_fraction"]
    d_min = part["diameter"] * (1 - (part["size_width"] / 2
                                     if part["size_distribution"] == "uniform" else 0.0))
    t_r = rayleigh_time(d_min / 2, part["density"], con["youngs_modulus"], con["poisson_ratio"])
    if con["model"] == "hooke":
        t_c = contact_time_hooke(d_min / 2, part["density"], con["youngs_modulus"],
                                 con["poisson_ratio"], con["restitution"],
                                 con["characteristic_velocity"])
        if frac * t_r > t_c / 20:
            p.append(Problem("numerics.timestep_fraction", frac,
                             f"gives dt = {frac * t_r:.3g} s, above 1/20 of the Hooke contact "
                             f"time {t_c:.3g} s; allowed value <= {t_c / 20 / t_r:.3g}"))
    return p
