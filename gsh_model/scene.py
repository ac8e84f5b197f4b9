"""Continuum scenes: a TOML file that names a material, a protocol, an initial state and the
integration settings, for ``workbench gsh``.

```toml
[material]            # overrides of Material.default(); rho in kg/m^3
# file = "fits/material.toml"   # or a fitted material (relative to this scene), the keys
                                # below then override it or fill what it left undetermined
lam1 = 2000.0
[protocol]
kind = "shear_rate"   # shear_rate | cessation | shear_stress | cyclic | agitation | triaxial
v_s = 10.0            # 1/s (|v*_ij|; simple shear has gamma_dot = sqrt(2) v_s)
# pressure = 8000.0   # Pa: constant pressure instead of constant density (then leave
#                     # initial.rho out to have the density that holds it solved)
# T_e = 5.0           # 1/s: external agitation
[initial]
T_g = 0.0
u_s = 0.0
Delta = 2e-4
rho = 1500.0
[run]
t_end = 0.01          # s; or t_end_strain = 5.0 (in units of the shear strain v_s t)
rtol = 1e-8
# method = "LSODA"    # default: the measured one for the protocol class
n_out = 400
effects = { objective = false }
```

``shear_stress`` takes ``pi_s`` (Pa) or ``pi_s_over_pi_c`` (``pi_s`` only with
``pressure``); ``cyclic`` takes ``amplitude`` and ``period``; ``agitation`` takes ``T_e``;
``triaxial`` takes ``rate``.

Every number is checked before anything runs (:func:`build`): a value that is not a finite
number in its range is refused with one line naming the field and what is allowed.

>>> build({"protocol": {"v_s": 10.0}, "run": {"t_end": 1.0, "rtol": -1.0}})  # doctest: +ELLIPSIS
Traceback (most recent call last):
...
gsh_model.scene.ContinuumSceneError: run.rtol = -1.0; allowed: a finite number with 1e-13 <= ...
>>> build({"protocol": {"v_s": 10.0}, "run": {"t_end": 1.0, "n_out": 0}})  # doctest: +ELLIPSIS
Traceback (most recent call last):
...
gsh_model.scene.ContinuumSceneError: run.n_out = 0; allowed: an integer with 2 <= n_out <= ...
"""

from __future__ import annotations

import math
import tomllib
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from . import protocols
from .critical import critical_state
from .dynamics import HomogeneousModel
from .effects import resolve as resolve_effects
from .homogeneous import HomogeneousResult, _initial_state, simulate_homogeneous
from .integrate import METHODS
from .material import Material

PROTOCOL_KEYS = {
    "shear_rate": {"v_s"}, "cessation": set(), "shear_stress": set(),
    "cyclic": {"amplitude", "period"}, "agitation": {"T_e"}, "triaxial": {"rate"},
}
OPTIONAL = {"pressure", "T_e", "pi_s", "pi_s_over_pi_c", "kind"}
RUN_KEYS = {"t_end", "t_end_strain", "rtol", "method", "n_out", "effects"}
INITIAL_KEYS = {"T_g", "u_s", "Delta", "rho"}

#: the allowed range of each number of a scene: ``(lo, hi, lo_open, hi_open)`` (None: no
#: bound); every number must also be finite. rtol: scipy's solvers raise anything below
#: 100 eps (with a warning) and a relative tolerance above 0.1 is no accuracy at all
RANGES: dict[str, tuple[float | None, float | None, bool, bool]] = {
    "protocol.v_s": (None, None, False, False), "protocol.amplitude": (None, None, False, False),
    "protocol.period": (0.0, None, True, False), "protocol.rate": (None, None, False, False),
    "protocol.T_e": (0.0, None, False, False), "protocol.pressure": (0.0, None, True, False),
    "protocol.pi_s": (0.0, None, True, False),
    "protocol.pi_s_over_pi_c": (0.0, None, True, False),
    "initial.T_g": (0.0, None, False, False), "initial.u_s": (0.0, None, False, False),
    "initial.Delta": (0.0, None, False, False), "initial.rho": (0.0, None, True, False),
    "run.t_end": (0.0, None, True, False), "run.t_end_strain": (0.0, None, True, False),
    "run.rtol": (1e-13, 0.1, False, False),
}
#: the number of output times: the start and the end at least (and a bound on the memory)
N_OUT_RANGE = (2, 1_000_000)
N_OUT_DEFAULT = 400
RTOL_DEFAULT = 1e-8


class ContinuumSceneError(ValueError):
    pass


def examples() -> list[str]:
    folder = resources.files("gsh_model") / "examples"
    return sorted(p.name[:-5] for p in folder.iterdir() if p.name.endswith(".toml"))


def _allowed(key: str) -> str:
    lo, hi, lo_open, hi_open = RANGES[key]
    name = key.split(".")[1]
    if lo is None and hi is None:
        return "a finite number"
    parts = ["a finite number with "]
    if lo is not None:
        parts.append(f"{lo:g} {'<' if lo_open else '<='} ")
    parts.append(name)
    if hi is not None:
        parts.append(f" {'<' if hi_open else '<='} {hi:g}")
    return "".join(parts)


def _number(key: str, value: Any) -> float:
    """``value`` as a float if it is a finite number in the range of ``key`` (:data:`RANGES`),
    else :class:`ContinuumSceneError` naming the field and the range."""
    lo, hi, lo_open, hi_open = RANGES[key]
    ok = isinstance(value, int | float) and not isinstance(value, bool)
    x = float(value) if ok else math.nan
    ok = ok and math.isfinite(x)
    if ok and lo is not None:
        ok = x > lo if lo_open else x >= lo
    if ok and hi is not None:
        ok = x < hi if hi_open else x <= hi
    if not ok:
        raise ContinuumSceneError(f"{key} = {value!r}; allowed: {_allowed(key)}")
    return x


def _check_numbers(section: str, values: dict[str, Any]) -> None:
    for key, value in values.items():
        if f"{section}.{key}" in RANGES and value is not None:
            _number(f"{section}.{key}", value)


def load(path_or_name: str | Path) -> dict[str, Any]:
    path = Path(path_or_name)
    if path.is_file():
        try:
            text = path.read_text(encoding="utf-8")
        except UnicodeDecodeError as exc:
            raise ContinuumSceneError(f"{path}: not a text (UTF-8) scene file: byte "
                                      f"{exc.start} cannot be decoded") from None
        except OSError as exc:
            raise ContinuumSceneError(f"{path}: cannot be read: {exc.strerror}") from None
    elif str(path_or_name) in examples():
        text = (resources.files("gsh_model") / "examples" / f"{path_or_name}.toml").read_text()
    else:
        raise ContinuumSceneError(f"{path_or_name}: no such file or example (examples: "
                                  f"{', '.join(examples())})")
    try:
        raw = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ContinuumSceneError(f"{path_or_name}: not valid TOML: {exc}") from exc
    mat = raw.get("material")
    if path.is_file() and isinstance(mat, dict) and isinstance(mat.get("file"), str):
        mat["file"] = str((path.parent / mat["file"]).resolve())  # relative to the scene
    return raw


def keeps_gauge(material: Material, source: str | Path, changed: list[str]) -> None:
    """A fitted material's coefficients hold in its gauge ``f(rho_ref) = 1``
    (``[parameters.rho_ref]``, ``[parameters.b_ref]`` of the file): overrides of ``b0``,
    ``b1``, ``a`` or ``rho_cp`` must keep ``b(rho_ref) = b_ref`` within two of its errors,
    or ``lam``, ``lam1``, ``R_T``, ``eta1`` no longer mean what was fitted; a
    :class:`ContinuumSceneError` naming the keys otherwise (they ran silently with
    ``f(rho_ref) = 0.108``, review of 2026-12-24). Without overrides the file's own
    ``b0``, ``b1``, ``a`` are checked the same way (a hand-edited ``b0`` gave
    ``f(rho_ref) = 0.83`` unnoticed). Files without the gauge rows: no check."""
    try:
        data = tomllib.loads(Path(source).read_text())
    except (OSError, tomllib.TOMLDecodeError):
        return
    params = data.get("parameters", {})
    if not changed:
        own = data.get("material", {})
        changed = [f"the file's {k}" for k in ("b0", "b1", "a") if k in own]
    ref, bref = (params.get(k, {}) if isinstance(params.get(k), dict) else {}
                 for k in ("rho_ref", "b_ref"))
    rho_ref, b_ref = ref.get("value"), bref.get("value")
    if not changed or not isinstance(rho_ref, int | float) or not isinstance(b_ref, int | float):
        return
    b = material.b(float(rho_ref))
    tol = max(2.0 * float(bref.get("error") or 0.0), 1e-9 * abs(b_ref))
    if abs(b - b_ref) > tol:
        raise ContinuumSceneError(
            f"material: {', '.join(changed)} give b(rho_ref = {rho_ref:.6g} kg/m^3) = {b:.4g}, "
            f"but the fitted material's gauge needs b_ref = {b_ref:.4g} (within {tol:.2g}): "
            f"f(rho_ref) = {material.f(float(rho_ref)):.3g}, not 1, and lam, lam1, R_T, eta1 "
            "would not mean what was fitted; choose them so that b(rho_ref) = b_ref")


def build(raw: dict[str, Any]):
    """``(material, protocol, initial, run_settings)`` from a raw continuum scene."""
    for section in raw:
        if section not in ("material", "protocol", "initial", "run", "scene"):
            raise ContinuumSceneError(f"unknown section [{section}]; allowed: material, "
                                      "protocol, initial, run")
    base = Material.default()
    mat_raw = dict(raw.get("material", {}))
    source = mat_raw.pop("file", None)
    unknown = set(mat_raw) - set(base.__dataclass_fields__)
    if unknown:
        raise ContinuumSceneError(f"material: unknown key(s) {sorted(unknown)}; allowed: file, "
                                  + ", ".join(base.__dataclass_fields__))
    flags = {k for k, f in base.__dataclass_fields__.items() if f.type in (bool, "bool")}
    for key, value in mat_raw.items():  # the ranges of each coefficient: Material checks them
        if key in flags:
            if not isinstance(value, bool):
                raise ContinuumSceneError(f"material.{key} = {value!r}; allowed: true or false")
        elif isinstance(value, bool) or not isinstance(value, int | float) or \
                not math.isfinite(value):
            raise ContinuumSceneError(f"material.{key} = {value!r}; allowed: a finite number")
    try:
        if source is not None:  # a fitted material (workbench fit --material), overrides on top
            material = Material.from_toml(source, **mat_raw)
        else:
            material = base.replace(**mat_raw) if mat_raw else base
    except ValueError as exc:  # MaterialError included
        where = "material.file" if source is not None else "material"
        raise ContinuumSceneError(f"{where}: {exc}") from None
    if source is not None:
        keeps_gauge(material, source, sorted(set(mat_raw) & {"b0", "b1", "a", "rho_cp"}))
    prot = dict(raw.get("protocol", {}))
    kind = prot.get("kind", "shear_rate")
    if kind not in PROTOCOL_KEYS:
        raise ContinuumSceneError(f"protocol.kind = {kind!r}; allowed: "
                                  + ", ".join(PROTOCOL_KEYS))
    missing = PROTOCOL_KEYS[kind] - set(prot)
    if missing:
        raise ContinuumSceneError(f"protocol: kind {kind!r} needs {sorted(missing)}")
    extra = set(prot) - PROTOCOL_KEYS[kind] - OPTIONAL
    if extra:
        raise ContinuumSceneError(f"protocol: unknown key(s) {sorted(extra)} for kind {kind!r}")
    _check_numbers("protocol", prot)
    # under pressure control the density is solved from the pressure unless given
    defaults = {"T_g": 0.0, "u_s": 0.0, "Delta": 1e-4}
    if prot.get("pressure") is None:
        defaults["rho"] = 1500.0
    initial = {**defaults, **raw.get("initial", {})}
    if set(initial) - INITIAL_KEYS:
        raise ContinuumSceneError(f"initial: unknown key(s) {sorted(set(initial) - INITIAL_KEYS)}")
    _check_numbers("initial", initial)
    common = {"pressure": prot.get("pressure"), "T_e": prot.get("T_e")}
    if kind == "shear_rate":
        protocol = protocols.shear_rate(prot["v_s"], **common)
    elif kind == "cessation":
        protocol = protocols.cessation(**common)
    elif kind == "cyclic":
        protocol = protocols.cyclic(prot["amplitude"], prot["period"], **common)
    elif kind == "agitation":
        protocol = protocols.agitation(prot["T_e"], pressure=prot.get("pressure"))
    elif kind == "triaxial":
        protocol = protocols.triaxial(prot["rate"], **common)
    else:
        if ("pi_s" in prot) == ("pi_s_over_pi_c" in prot):
            raise ContinuumSceneError("protocol: shear_stress needs one of pi_s, "
                                      "pi_s_over_pi_c")
        if "pi_s" in prot:
            protocol = protocols.shear_stress(prot["pi_s"], **common)
        else:  # the ratio goes to the protocol: 1 - ratio is formed without rounding pi_s
            protocol = protocols.shear_stress(ratio=prot["pi_s_over_pi_c"], **common)
    run = dict(raw.get("run", {}))
    if set(run) - RUN_KEYS:
        raise ContinuumSceneError(f"run: unknown key(s) {sorted(set(run) - RUN_KEYS)}")
    _check_numbers("run", run)
    if "t_end" not in run:
        if "t_end_strain" not in run or kind != "shear_rate":
            raise ContinuumSceneError("run: give t_end (s), or t_end_strain with shear_rate")
        v_s = abs(float(prot["v_s"]))
        if v_s == 0:
            raise ContinuumSceneError("run.t_end_strain needs protocol.v_s != 0; give run.t_end "
                                      "(s)")
        t_end = run["t_end_strain"] / v_s
        if not math.isfinite(t_end):
            raise ContinuumSceneError(f"run.t_end_strain = {run['t_end_strain']!r} over "
                                      f"protocol.v_s = {prot['v_s']!r} is no finite time; "
                                      "allowed: t_end_strain / |v_s| finite")
        run["t_end"] = t_end
    run["t_end"] = float(run["t_end"])
    run["rtol"] = float(run.get("rtol", RTOL_DEFAULT))
    n_out = run.get("n_out", N_OUT_DEFAULT)
    lo, hi = N_OUT_RANGE
    if isinstance(n_out, bool) or not isinstance(n_out, int) or not lo <= n_out <= hi:
        raise ContinuumSceneError(f"run.n_out = {n_out!r}; allowed: an integer with {lo} <= "
                                  f"n_out <= {hi}")
    run["n_out"] = n_out
    method = run.get("method")
    if method is not None and method not in METHODS:
        raise ContinuumSceneError(f"run.method = {method!r}; allowed: {', '.join(METHODS)}")
    try:
        resolve_effects(run.get("effects"))
    except (TypeError, ValueError) as exc:
        raise ContinuumSceneError(f"run.effects: {exc}") from None
    try:  # the initial state as the integration will build it (window, pressure match)
        _initial_state(HomogeneousModel(material, protocol, run.get("effects")), dict(initial))
    except ValueError as exc:
        raise ContinuumSceneError(f"initial: {exc}") from None
    return material, protocol, initial, run


def integrate(raw: dict[str, Any]) -> tuple[HomogeneousResult, dict[str, Any]]:
    """Build (:func:`build`, which refuses a bad scene) and run a raw continuum scene."""
    return integrate_built(build(raw))


def integrate_built(built) -> tuple[HomogeneousResult, dict[str, Any]]:
    """Run a scene that :func:`build` accepted: ``(result, summary)``."""
    material, protocol, initial, run = built
    t_end = run["t_end"]
    result = simulate_homogeneous(material, protocol, t_end, initial,
                                  effects=run.get("effects"), rtol=run["rtol"],
                                  method=run.get("method"),
                                  t_eval=np.linspace(0.0, t_end, run["n_out"]))
    cs = critical_state(material, float(result.rho[0]))
    summary = {
        "status": result.status, "message": result.message, "success": result.success,
        "n_rhs": result.n_rhs, "n_jac": result.n_jac, "t_end": float(result.t[-1]),
        "final": {"T_g": float(result.T_g[-1]), "u_s": float(result.u_s[-1]),
                  "Delta": float(result.Delta[-1]), "rho": float(result.rho[-1]),
                  "P": float(result.P[-1]), "sigma_s": float(result.sigma_s[-1]),
                  "mu_s": float(result.sigma_s[-1] / result.P[-1]) if result.P[-1] else None},
        "critical_state": {"rho": cs.rho, "P_c": cs.P_c, "pi_c": cs.pi_c, "u_c": cs.u_c,
                           "Delta_c": cs.Delta_c, "f": cs.f, "e_p": cs.e_p, "e_s": cs.e_s,
                           "mu1": cs.mu1, "mu2": cs.mu2},
        "effects": sorted(result.effects), "protocol": protocol.name,
    }
    return result, summary


def write_outputs(result: HomogeneousResult, out: Path) -> dict[str, str]:
    """``timeseries.csv`` (SI units in the column names) and ``timeseries.png``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import pandas as pd

    out.mkdir(parents=True, exist_ok=True)
    df = pd.DataFrame({"t_s": result.t, "T_g_per_s": result.T_g, "u_s": result.u_s,
                       "Delta": result.Delta, "rho_kg_m3": result.rho, "eps_s": result.eps_s,
                       "v_s_per_s": result.v_s, "P_Pa": result.P, "P_Delta_Pa": result.P_Delta,
                       "P_T_Pa": result.P_T, "sigma_s_Pa": result.sigma_s,
                       "pi_s_Pa": result.pi_s})
    from workbench.core.atomic import atomic_csv, atomic_path

    csv = atomic_csv(df, out / "timeseries.csv")
    fig, axes = plt.subplots(2, 2, figsize=(9, 6.5), sharex=True)
    for ax, (col, label) in zip(axes.flat, [("T_g_per_s", "T_g (1/s)"), ("u_s", "u_s"),
                                            ("Delta", "Delta"), ("P_Pa", "P, sigma_s (Pa)")],
                                strict=True):
        ax.plot(df.t_s, df[col], label=col)
        if col == "P_Pa":
            ax.plot(df.t_s, df.sigma_s_Pa, label="sigma_s_Pa")
            ax.legend()
        ax.set_ylabel(label)
    for ax in axes.flat:
        ax.ticklabel_format(axis="both", style="sci", scilimits=(-3, 4))
    for ax in axes[1]:
        ax.set_xlabel("t (s)")
    fig.suptitle(f"GSH homogeneous run: {result.status}")
    fig.tight_layout()
    png = out / "timeseries.png"
    with atomic_path(png) as tmp:
        fig.savefig(tmp, dpi=110, format="png")
    plt.close(fig)
    return {"csv": str(csv), "png": str(png)}
