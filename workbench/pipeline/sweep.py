"""Sweep files: a base scene plus a grid and/or explicit lists of overrides, and seeds.

A sweep file (TOML) holds one study at the top level, or several ``[[study]]`` tables::

    [sweep]
    name = "rates"                      # names the report folder
    description = "phi x rate grid"
    target = ["mu=0.01"]                # optional: extend shear jobs to this accuracy
    max_strain = 40.0                   # optional: their averaging-window strain budget

    [[study]]
    base = "ci-shear"                   # a preset name or a scene file (relative to the sweep)
    set = {"protocol.strain" = 6.0}     # overrides applied to every case
    grid = {"protocol.shear_rate" = [25.0, 50.0], "protocol.volume_fraction" = [0.55, 0.58]}
    cases = [{"protocol.cessation" = true}]   # explicit override sets (after the grid)
    seeds = [1, 2]                      # replicas: numerics.seed
    optional = false                    # true: skip the study if its engine is not installed
    held_out = false                    # true: not fitted; predicted from the others' material

Keys are the dotted keys of ``workbench run --set``. A study expands to the Cartesian product
of its grid, times each of its cases (or one empty case), times its seeds. Every expanded
scene is validated before anything runs; all problems are reported at once, each naming the
study, the case and the key. A job (one scene) that a fitted and a held-out study both
expand is refused: it would be fitted or held out by whichever came first. So is a held-out
job whose steady state is a fitted job's (scenes equal but for what happens after the steady
window, :mod:`workbench.pipeline.steady`: a held-out cessation run at a fitted grid point):
its steady numbers would be predicted from a fit of themselves, and only its cessation part
would be a test. A cessation case beside a grid (``cases = [{}, {"protocol.cessation" =
true}]``) adds only its cessation to the fit: the fits take the shared steady state once
(:mod:`comparisons.duplicates`).

>>> sw = sweep_from_mapping({"base": "ci-shear", "grid": {"protocol.shear_rate": [25, 50]},
...                          "seeds": [1, 2]})
>>> [(c.overrides["protocol.shear_rate"], c.scene.get("numerics.seed")) for c in sw.cases]
[(25, 1), (25, 2), (50, 1), (50, 2)]
"""

from __future__ import annotations

import itertools
import math
import tomllib
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

from dem_inputs import get_engine
from workbench.core.fields import MISSING
from workbench.core.names import name_problem
from workbench.scenes import Scene, SceneError
from workbench.scenes.load import (
    apply_overrides,
    is_file,
    read_raw,
    read_text_file,
    scene_from_mapping,
)
from workbench.scenes.validate import Problem

SWEEP_KEYS = {"name", "description", "target", "max_strain"}
STUDY_KEYS = {"base", "label", "set", "grid", "cases", "seeds", "optional", "held_out"}
SWEEP_PACKAGE = "workbench.pipeline"


class SweepError(SceneError):
    """A sweep file was refused; ``problems`` names every offending key and value."""


@dataclass(frozen=True)
class Case:
    """One expanded scene of a sweep."""

    study: str
    overrides: dict[str, Any]
    scene: Scene
    #: held back from the fit: predicted from the material of the other runs
    held_out: bool = False

    def label(self) -> str:
        """``study[key=value, ...]`` (the case's overrides), or the study's name alone when it has
        none."""
        parts = [f"{k}={v}" for k, v in self.overrides.items()]
        return f"{self.study}[{', '.join(parts)}]" if parts else self.study


@dataclass
class Sweep:
    """An expanded sweep: its name (the report folder's), description and ``source`` (the file's
    path, or ``sweep NAME`` for a bundled one), every case, the target accuracies and strain budget
    of its shear jobs, and the optional studies it skipped."""

    name: str
    description: str
    source: str
    cases: list[Case] = field(default_factory=list)
    #: target accuracies for the shear jobs, e.g. ["mu=0.01", "P=2%"] (see workbench run)
    target: list[str] = field(default_factory=list)
    max_strain: float | None = None
    #: studies left out because they are ``optional`` and their engine is not installed
    skipped: list[str] = field(default_factory=list)


def list_sweeps() -> list[str]:
    """The bundled sweeps (usable wherever a sweep file is)."""
    folder = resources.files(SWEEP_PACKAGE) / "sweeps"
    return sorted(p.name[:-5] for p in folder.iterdir() if p.name.endswith(".toml"))


def _read(path_or_name: str | Path) -> tuple[dict[str, Any], str, Path | None]:
    path = Path(path_or_name)
    if path.suffix == ".toml" or is_file(path) is not None:
        if not is_file(path):
            raise SweepError([Problem(str(path), None, "no such sweep file")], str(path))
        text, source, folder = read_text_file(path, "sweep file"), str(path), path.parent
    elif str(path_or_name) in list_sweeps():
        text = (resources.files(SWEEP_PACKAGE) / "sweeps" / f"{path_or_name}.toml").read_text()
        source, folder = f"sweep {path_or_name}", None
    else:
        raise SweepError([Problem(str(path_or_name), None, "neither a sweep file nor a bundled "
                                  "sweep; bundled: " + ", ".join(list_sweeps()))],
                         str(path_or_name))
    try:
        return tomllib.loads(text), source, folder
    except tomllib.TOMLDecodeError as exc:
        raise SweepError([Problem(source, None, f"not valid TOML: {exc}")], source) from exc


def load_sweep(path_or_name: str | Path) -> Sweep:
    """Read, expand and validate a sweep file or a bundled sweep (``demo``, ``ci``)."""
    raw, source, folder = _read(path_or_name)
    return sweep_from_mapping(raw, source, folder)


def _check_overrides(table: Any, where: str, problems: list[Problem], listed: bool = False
                     ) -> dict[str, Any]:
    if not isinstance(table, dict):
        problems.append(Problem(where, table, "must be a table of dotted keys"))
        return {}
    for key, value in table.items():
        if key.count(".") != 1:
            problems.append(Problem(f"{where}.{key}", value, "keys are section.name, e.g. "
                                    "protocol.shear_rate (quote them in TOML)"))
        if listed and (not isinstance(value, list) or not value):
            problems.append(Problem(f"{where}.{key}", value, "a grid axis must be a non-empty "
                                    "list of values"))
    return table


def sweep_from_mapping(raw: dict[str, Any], source: str = "sweep",
                       folder: Path | None = None) -> Sweep:
    """Expand a parsed sweep mapping; raise :class:`SweepError` listing every problem."""
    problems: list[Problem] = []
    if not isinstance(raw, dict):
        raise SweepError([Problem("<top>", raw, "a sweep must be a table")], source)
    head = raw.get("sweep", {})
    if not isinstance(head, dict):
        raise SweepError([Problem("sweep", head, "must be a table ([sweep])")], source)
    for key in head:
        if key not in SWEEP_KEYS:
            problems.append(Problem(f"sweep.{key}", head[key], "unknown key; allowed: "
                                    + ", ".join(sorted(SWEEP_KEYS))))
    studies = raw.get("study")
    top = {k: v for k, v in raw.items() if k not in ("sweep", "study")}
    if studies is None:
        studies = [top]
    elif top:
        problems.append(Problem(", ".join(top), None, "put these keys inside a [[study]] table "
                                "(or drop [[study]] for a single study)"))
    if not isinstance(studies, list) or not studies or \
            not all(isinstance(s, dict) for s in studies):
        raise SweepError([Problem("study", studies, "needs at least one study table")], source)

    name = head.get("name", Path(source.split()[-1]).stem)
    reason = name_problem(name)
    if reason:
        problems.append(Problem("sweep.name", name, reason + (
            "" if "name" in head else " (it defaults to the sweep file's name: set [sweep] name)")))
    description = head.get("description", "")
    if not isinstance(description, str):
        problems.append(Problem("sweep.description", description, "must be a string"))
    target = head.get("target", [])
    if not isinstance(target, list) or not all(isinstance(t, str) for t in target):
        problems.append(Problem("sweep.target", target, "a list of NAME=ERR strings, e.g. "
                                "[\"mu=0.01\"]"))
        target = []
    max_strain = head.get("max_strain")
    if max_strain is not None and (isinstance(max_strain, bool) or not isinstance(
            max_strain, (int, float)) or not math.isfinite(max_strain) or max_strain <= 0):
        problems.append(Problem("sweep.max_strain", max_strain, "allowed a number > 0"))
        max_strain = None
    if problems:
        raise SweepError(problems, source)
    sweep = Sweep(name, description, source, target=list(target), max_strain=max_strain)
    from workbench.runner.extend import parse_target

    for t in sweep.target:
        try:
            parse_target(t)
        except ValueError as exc:
            problems.append(Problem("sweep.target", t, str(exc)))
    for i, study in enumerate(studies):
        where = f"study[{i}]"
        unknown = [k for k in study if k not in STUDY_KEYS]
        for key in unknown:
            problems.append(Problem(f"{where}.{key}", study[key], "unknown key; allowed: "
                                    + ", ".join(sorted(STUDY_KEYS))))
        if "base" not in study:
            problems.append(Problem(f"{where}.base", None, "missing; a preset name or a scene "
                                    "file"))
            continue
        base = study["base"]
        if not isinstance(base, str) or not base:
            problems.append(Problem(f"{where}.base", base, "a preset name or a scene file "
                                    "(a string)"))
            continue
        if folder is not None and is_file(folder / base):
            base = folder / base
        try:
            base_raw, base_source = read_raw(base)
        except SceneError as exc:
            problems.extend(Problem(f"{where}.base", p.value, p.message) for p in exc.problems)
            continue
        label = study.get("label", Path(str(study["base"])).stem)
        if not isinstance(label, str):
            problems.append(Problem(f"{where}.label", label, "must be a string"))
            label = str(label)
        fixed = _check_overrides(study.get("set", {}), f"{where}.set", problems)
        grid = _check_overrides(study.get("grid", {}), f"{where}.grid", problems, listed=True)
        cases = study.get("cases", [{}])
        cases = cases if cases != [] else [{}]
        if not isinstance(cases, list):
            problems.append(Problem(f"{where}.cases", cases, "must be a list of tables"))
            cases = [{}]
        cases = [_check_overrides(c, f"{where}.cases[{j}]", problems)
                 for j, c in enumerate(cases)]
        seeds = study.get("seeds", [None])
        if not isinstance(seeds, list) or not seeds or not all(
                s is None or (isinstance(s, int) and not isinstance(s, bool) and s >= 0)
                for s in seeds):
            problems.append(Problem(f"{where}.seeds", seeds, "a non-empty list of integers "
                                    ">= 0"))
            seeds = [None]
        optional = study.get("optional", False)
        if not isinstance(optional, bool):
            problems.append(Problem(f"{where}.optional", optional, "true or false"))
        held_out = study.get("held_out", False)
        if not isinstance(held_out, bool):
            problems.append(Problem(f"{where}.held_out", held_out, "true or false"))
        if problems:
            continue
        axes = list(grid)
        for point in itertools.product(*(grid[a] for a in axes)):
            for case in cases:
                for seed in seeds:
                    over = {**fixed, **dict(zip(axes, point, strict=True)), **case}
                    if seed is not None:
                        over["numerics.seed"] = seed
                    try:
                        scene = scene_from_mapping(apply_overrides(base_raw, over), base_source)
                    except SceneError as exc:
                        shown = ", ".join(f"{k}={v!r}" for k, v in over.items())
                        problems.extend(Problem(p.key, p.value, f"{p.message} (in {where} "
                                                f"{label}: {shown})") for p in exc.problems)
                        continue
                    if optional and not get_engine(scene.engine).available():
                        note = (f"{label}: {scene.engine} is not installed "
                                f"({get_engine(scene.engine).install_hint})")
                        if note not in sweep.skipped:
                            sweep.skipped.append(note)
                        continue
                    sweep.cases.append(Case(label, over, scene, held_out))
    problems += held_out_conflicts(sweep.cases)
    if problems:
        raise SweepError(problems, source)
    return sweep


def held_out_conflicts(cases: list[Case]) -> list[Problem]:
    """One problem per job (one scene: the same scene is the same job) that a fitted and a
    held-out study both expand, naming the studies and the cases; and one per group of
    held-out jobs whose steady state is a fitted job's (the same
    :func:`workbench.pipeline.steady.steady_group`, another scene).

    >>> sw = sweep_from_mapping({"base": "ci-shear", "label": "fit"})
    >>> again = Case("held", {}, sw.cases[0].scene, held_out=True)
    >>> print(held_out_conflicts(sw.cases + [again])[0])  # doctest: +ELLIPSIS
    study.held_out: the job of scene ci-shear is in the fitted study 'fit' (fit) and in the ...
    """
    from workbench.kinds import get_kind

    from .steady import steady_group

    problems = []
    for same in _grouped(cases, lambda c: c.scene.digest()):
        fitted, held = [c for c in same if not c.held_out], [c for c in same if c.held_out]
        if fitted and held:
            problems.append(Problem("study.held_out", MISSING, (
                f"the job of scene {same[0].scene.name} is in the fitted {_named(fitted)} and "
                f"in the held-out {_named(held)}: a job is fitted or held out, not both (drop "
                "it from one of them)")))
    for same in _grouped(cases, lambda c: steady_group(c.scene.data)):
        fitted = [c for c in same if not c.held_out]
        jobs = {c.scene.digest() for c in fitted}
        held = [c for c in same if c.held_out and c.scene.digest() not in jobs]  # above
        if not (fitted and held):
            continue
        keys = [k for k in get_kind(held[0].scene.kind).after_steady
                if held[0].scene.get(k) != fitted[0].scene.get(k)]
        problems.append(Problem("study.held_out", MISSING, (
            f"the held-out {_named(held)} has the steady state of the fitted "
            f"{_named(fitted)}: the scenes differ only in {', '.join(keys)}, which change "
            "what a run does after its steady window, so its steady numbers would be "
            "predicted from a fit of themselves (only its cessation would be a test); hold "
            "out both, or give the held-out one another rate, phi or seed")))
    return problems


def _grouped(cases: list[Case], key) -> list[list[Case]]:
    by_key: dict[str, list[Case]] = {}
    for case in cases:
        by_key.setdefault(key(case), []).append(case)
    return list(by_key.values())


def _named(group: list[Case]) -> str:
    studies = ", ".join(f"'{s}'" for s in dict.fromkeys(c.study for c in group))
    return (f"stud{'ies' if ',' in studies else 'y'} {studies} "
            f"({'; '.join(c.label() for c in group)})")
