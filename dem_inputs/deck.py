"""Pieces shared by every LIGGGHTS deck: the deck text builder, materials and the contact law.

Only what a scene asks for is written: the rolling-friction and cohesion models and their
material properties appear only when ``effects.rolling_friction`` / ``effects.cohesion`` are
true.

Facts about Debian's LIGGGHTS 3.8.0 this relies on (re-checked when the templates were made):
``thermo_style`` resets earlier ``thermo_modify`` settings, so ``thermo_modify lost error`` is
written after each ``thermo_style``; a ``fix property/global`` redefined between runs takes
effect in the next run (used to prepare at zero friction); material properties are not
stored in restart files.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any


@dataclass
class Deck:
    """Accumulates the lines of an input deck."""

    lines: list[str] = field(default_factory=list)

    def section(self, title: str) -> None:
        self.lines.extend(["", f"# ---- {title} " + "-" * max(0, 70 - len(title))])

    def comment(self, text: str) -> None:
        self.lines.append(f"# {text}")

    def add(self, *commands: str) -> None:
        self.lines.extend(commands)

    def text(self) -> str:
        return "\n".join(self.lines).lstrip("\n") + "\n"


@dataclass(frozen=True)
class Rendered:
    """What a template writes for one run: file name -> content, plus the run plan."""

    files: dict[str, str]
    plan: dict[str, Any]
    deck_name: str = "in.deck"


def fmt(x: float) -> str:
    """Shortest round-trip text for a float (stable, so golden files do not drift)."""
    return repr(float(x))


def _pair_matrix(n: int, value: float) -> str:
    return f"peratomtypepair {n} " + " ".join([fmt(value)] * (n * n))


def material_lines(scene: dict[str, Any], n_types: int, *, fix_id: str = "mat",
                   friction: float | None = None, rolling: float | None = None,
                   cohesion: float | None = None) -> list[str]:
    """``fix property/global`` lines for ``n_types`` identical grain types.

    ``friction`` / ``rolling`` / ``cohesion`` override the scene's values (preparation stages
    use zero friction and no cohesion).
    """
    c, eff = scene["contact"], scene["effects"]
    mu = c["friction"] if friction is None else friction
    out = [
        f"fix {fix_id}E all property/global youngsModulus peratomtype "
        + " ".join([fmt(c["youngs_modulus"])] * n_types),
        f"fix {fix_id}nu all property/global poissonsRatio peratomtype "
        + " ".join([fmt(c["poisson_ratio"])] * n_types),
        f"fix {fix_id}e all property/global coefficientRestitution "
        + _pair_matrix(n_types, c["restitution"]),
        f"fix {fix_id}mu all property/global coefficientFriction " + _pair_matrix(n_types, mu),
    ]
    if eff["rolling_friction"]:
        rmu = c["rolling_friction"] if rolling is None else rolling
        out.append(f"fix {fix_id}rmu all property/global coefficientRollingFriction "
                   + _pair_matrix(n_types, rmu))
    if eff["cohesion"]:
        ced = c["cohesion_energy_density"] if cohesion is None else cohesion
        out.append(f"fix {fix_id}coh all property/global cohesionEnergyDensity "
                   + _pair_matrix(n_types, ced))
    if c["model"] == "hooke":
        out.append(f"fix {fix_id}vc all property/global characteristicVelocity scalar "
                   + fmt(c["characteristic_velocity"]))
    return out


def contact_models(scene: dict[str, Any]) -> str:
    """The model chain shared by ``pair_style gran`` and ``fix wall/gran``.

    LIGGGHTS wants the order model, tangential, cohesion, rolling_friction.
    """
    c, eff = scene["contact"], scene["effects"]
    parts = [f"model {c['model']}", "tangential history"]
    if eff["cohesion"]:
        parts.append("cohesion sjkr")
    if eff["rolling_friction"]:
        parts.append(f"rolling_friction {c['rolling_model']}")
    return " ".join(parts)


def preamble(deck: Deck, scene: dict[str, Any], boundary: str, data_file: str,
             skin: float, dt: float, restart: str | None = None) -> None:
    """Units, atom style, the data file (or a restart file), neighbour list and timestep."""
    deck.section("system (SI units: m, kg, s, Pa)")
    deck.add("units si", "atom_style granular", "atom_modify map array")
    if restart is None:
        deck.add(f"boundary {boundary}", "newton off", "communicate single vel yes",
                 f"read_data {data_file}")
    else:  # the box, its boundaries and the grains come from the restart file
        deck.add("newton off", "communicate single vel yes", f"read_restart {restart}")
    deck.add(f"neighbor {fmt(skin)} bin", "neigh_modify delay 0", f"timestep {fmt(dt)}")


def thermo_lines(every: int, extra: str = "") -> list[str]:
    """Thermo output; ``lost error`` must follow ``thermo_style`` (which resets it)."""
    return [f"thermo_style custom step atoms ke{(' ' + extra) if extra else ''} cpu",
            f"thermo {every}", "thermo_modify lost error norm no flush yes"]
