"""The scene schema: every key a scene file may hold, its type, unit, default and allowed range.

A scene is a TOML file of tables (``[scene]``, ``[particles]``, ``[contact]``, ``[geometry]``,
``[protocol]``, ``[effects]``, ``[outputs]``, ``[numerics]``). The tables ``geometry`` and
``protocol`` depend on ``scene.kind``; the others are shared. All quantities are SI (m, kg, s,
Pa) unless a key's name says otherwise: lengths ending in ``_d`` are in mean particle
diameters.

>>> FIELDS["protocol"]["simple_shear"]["volume_fraction"].describe_range()
'0 < value < 0.74'
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

KINDS = ("simple_shear", "tapping")

#: observables measured when a scene names none
DEFAULT_OBSERVABLES = {
    "simple_shear": ("stress", "wall_stress", "velocity_profile", "T_k", "phi"),
    "tapping": ("phi",),
}

#: the timestep is refused above this fraction of the Rayleigh time (see docs/ and the notes:
#: at ~0.7 a Hertz shear runs without error but gives a pressure ~2.7x too low).
MAX_TIMESTEP_FRACTION = 0.35

OBSERVABLES = {
    "simple_shear": ("stress", "wall_stress", "velocity_profile", "T_k", "phi", "contacts"),
    "tapping": ("phi", "stress", "contacts"),
}


@dataclass(frozen=True)
class Field:
    """One scene key: its type, unit, default and allowed values."""

    type: type | tuple[type, ...]
    default: Any
    doc: str
    unit: str = ""
    lo: float | None = None
    hi: float | None = None
    lo_open: bool = False
    hi_open: bool = False
    choices: tuple[Any, ...] | None = None
    item_choices: tuple[str, ...] | None = None  # for lists of strings

    def describe_range(self) -> str:
        """Human-readable allowed range, as used in error messages."""
        if self.choices is not None:
            return "one of " + ", ".join(repr(c) for c in self.choices)
        if self.item_choices is not None:
            return "a list of " + ", ".join(repr(c) for c in self.item_choices)
        parts = []
        if self.lo is not None:
            parts.append(f"{_fmt(self.lo)} {'<' if self.lo_open else '<='} ")
        parts.append("value")
        if self.hi is not None:
            parts.append(f" {'<' if self.hi_open else '<='} {_fmt(self.hi)}")
        return "".join(parts)

    def in_range(self, value: float) -> bool:
        if isinstance(value, float) and not math.isfinite(value):
            return False
        if self.lo is not None and (value <= self.lo if self.lo_open else value < self.lo):
            return False
        if self.hi is not None and (value >= self.hi if self.hi_open else value > self.hi):
            return False
        return True


def _fmt(x: float) -> str:
    return f"{x:g}"


NUM = (int, float)

SCENE = {
    "kind": Field(str, None, "what is simulated", choices=KINDS),
    "name": Field(str, "unnamed", "a short name used in file names and reports"),
    "description": Field(str, "", "free text"),
}

PARTICLES = {
    "count": Field(int, 1000, "number of grains", lo=10, hi=10_000_000),
    "diameter": Field(NUM, 0.002, "mean grain diameter", "m", lo=0, hi=1.0, lo_open=True),
    "size_distribution": Field(str, "uniform", "'mono' or a uniform spread of diameters",
                               choices=("mono", "uniform")),
    "size_width": Field(NUM, 0.2, "full relative width of the uniform distribution: diameters in "
                        "[1 - w/2, 1 + w/2] * diameter", lo=0, hi=0.8),
    "size_classes": Field(int, 5, "number of discrete diameters used for 'uniform'", lo=2, hi=20),
    "density": Field(NUM, 2500.0, "grain material density rho_p", "kg/m^3",
                     lo=0, hi=1e5, lo_open=True),
}

CONTACT = {
    "model": Field(str, "hertz", "normal contact law", choices=("hertz", "hooke")),
    "youngs_modulus": Field(NUM, 1e7, "Young's modulus (LIGGGHTS refuses < 5e6 Pa in SI)", "Pa",
                            lo=5e6, hi=1e13),
    "poisson_ratio": Field(NUM, 0.3, "Poisson ratio", lo=0, hi=0.5, hi_open=True),
    "restitution": Field(NUM, 0.5, "normal coefficient of restitution", lo=0, hi=1, lo_open=True),
    "friction": Field(NUM, 0.5, "Coulomb sliding friction coefficient", lo=0, hi=10),
    "rolling_friction": Field(NUM, 0.0, "rolling friction coefficient (needs "
                              "effects.rolling_friction = true)", lo=0, hi=10),
    "rolling_model": Field(str, "cdt", "LIGGGHTS rolling-friction model", choices=("cdt", "epsd2")),
    "cohesion_energy_density": Field(NUM, 0.0, "SJKR cohesion energy density (needs "
                                     "effects.cohesion = true)", "J/m^3", lo=0, hi=1e10),
    "characteristic_velocity": Field(NUM, 1.0, "velocity scale of the Hooke law's stiffness "
                                     "(model = 'hooke' only)", "m/s", lo=0, hi=1e4, lo_open=True),
}

GEOMETRY = {
    "simple_shear": {
        "lx_d": Field(NUM, 8.0, "periodic extent along the flow (x)", "d", lo=3, hi=1000),
        "lz_d": Field(NUM, 8.0, "periodic extent along the vorticity (z)", "d", lo=3, hi=1000),
        "wall_layer_d": Field(NUM, 1.2, "thickness of the rigidly moving grain layer at each wall",
                              "d", lo=0.8, hi=5),
    },
    "tapping": {
        "lx_d": Field(NUM, 8.0, "periodic lateral extent (x)", "d", lo=3, hi=1000),
        "ly_d": Field(NUM, 8.0, "periodic lateral extent (y)", "d", lo=3, hi=1000),
    },
}

PROTOCOL = {
    "simple_shear": {
        "volume_fraction": Field(NUM, None, "target solid volume fraction (constant volume); "
                                 "give this or 'pressure'", lo=0, hi=0.74, lo_open=True,
                                 hi_open=True),
        "pressure": Field(NUM, None, "normal load on the free top wall (pressure control); "
                          "give this or 'volume_fraction'", "Pa", lo=0, hi=1e10, lo_open=True),
        "initial_volume_fraction": Field(NUM, 0.55, "packing prepared before a "
                                         "pressure-controlled run", lo=0.05, hi=0.66),
        "shear_rate": Field(NUM, 50.0, "nominal shear rate: wall speed difference / gap", "1/s",
                            lo=0, hi=1e6, lo_open=True),
        "strain": Field(NUM, 8.0, "total nominal shear strain", lo=0, hi=1e4, lo_open=True),
        "steady_strain": Field(NUM, 2.0, "strain discarded as transient before averaging",
                               lo=0, hi=1e4),
        "grow_steps": Field(int, 8000, "timesteps to grow the grains to the target packing",
                            lo=100, hi=10_000_000),
        "relax_steps": Field(int, 4000, "timesteps to relax the grown packing", lo=0,
                             hi=10_000_000),
        "cessation": Field(bool, False, "after the averaging window the walls stop and T_k(t) "
                           "is recorded (shear cessation; constant volume only)"),
        "cessation_time": Field(NUM, 10.0, "how long the cessation is followed, in units of "
                                "1/shear_rate", "1/shear_rate", lo=0, hi=1e5, lo_open=True),
        "cessation_frames": Field(int, 100, "snapshots after the walls stop, at intervals "
                                  "doubling in four stages (roughly log-spaced)", lo=8,
                                  hi=100_000),
    },
    "tapping": {
        "gamma": Field(NUM, 3.0, "tap intensity Gamma = a omega^2 / g", lo=0, hi=100,
                       lo_open=True),
        "frequency": Field(NUM, 30.0, "frequency of the half-sine pulse, omega = 2 pi f", "Hz",
                           lo=0, hi=1e4, lo_open=True),
        "taps": Field(int, 10, "number of taps", lo=1, hi=1_000_000),
        "ke_threshold": Field(NUM, 1e-5, "a tap ends when the kinetic energy is below this "
                              "fraction of N m g d", lo=0, hi=1, lo_open=True),
        "max_relax_time": Field(NUM, 1.0, "longest relaxation allowed after one tap", "s",
                                lo=0, hi=1e4, lo_open=True),
        "settle_friction": Field(NUM, 1.0, "friction while the initial column settles (a high "
                                 "value gives a loose start)", lo=0, hi=10),
        "check_steps": Field(int, 500, "timesteps between kinetic-energy checks while relaxing",
                             lo=10, hi=1_000_000),
    },
}

EFFECTS = {
    "gravity": Field(bool, None, "gravity along -z (tapping) or -y (shear); default: on for "
                     "tapping, off for simple shear"),
    "rolling_friction": Field(bool, False, "include a rolling-friction model"),
    "cohesion": Field(bool, False, "include SJKR cohesion"),
}

OUTPUTS = {
    "observables": Field(list, None, "what to measure; default: all but 'contacts' "
                         "(simple shear), 'phi' (tapping)"),
    "frames": Field(int, 80, "particle snapshots in the averaging window (shear)", lo=5,
                    hi=1_000_000),
    "profile_bins": Field(int, 0, "bins across the gap for profiles; 0 = one per diameter",
                          lo=0, hi=10_000),
    "thermo_every": Field(int, 1000, "timesteps between LIGGGHTS thermo lines", lo=10,
                          hi=10_000_000),
    "dump_format": Field(str, "binary", "particle snapshots of shear runs: 'binary' (exact "
                         "doubles, no cost to the DEM; read by the workbench) or 'text' "
                         "(readable by MDAnalysis, OVITO; writing and reading it cost ~10 % "
                         "of the DEM each)",
                         choices=("binary", "text")),
    "contact_columns": Field(str, "stress", "contact dump (observable 'contacts'): 'stress' "
                             "= pos id force (12 values), 'all' = every pair/gran/local "
                             "value (35)", choices=("stress", "all")),
}

NUMERICS = {
    "timestep_fraction": Field(NUM, 0.2, "timestep as a fraction of the Rayleigh time",
                               lo=0, hi=MAX_TIMESTEP_FRACTION, lo_open=True),
    "seed": Field(int, 12345, "seed of the initial configuration", lo=0, hi=2**63 - 1),
    "skin_d": Field(NUM, 0.2, "neighbour-list skin", "d", lo=0.01, hi=2.0),
}

#: section -> fields, or section -> kind -> fields for kind-dependent sections
FIELDS: dict[str, Any] = {
    "scene": SCENE,
    "particles": PARTICLES,
    "contact": CONTACT,
    "geometry": GEOMETRY,
    "protocol": PROTOCOL,
    "effects": EFFECTS,
    "outputs": OUTPUTS,
    "numerics": NUMERICS,
}

KIND_DEPENDENT = ("geometry", "protocol")


def fields_for(section: str, kind: str) -> dict[str, Field]:
    """The fields of one section for a scene kind."""
    spec = FIELDS[section]
    return spec[kind] if section in KIND_DEPENDENT else spec
