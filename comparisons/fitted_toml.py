"""The checks of a ``material.toml`` read for predictions
(:meth:`comparisons.fitted_material.FittedMaterial.from_toml`): each refusal is one line
naming the key and the range it must lie in.

* ``[material]``: every coefficient a finite number in its range (:data:`RANGES`; ``rho_lp``
  below ``rho_cp``), at least one of them;
* ``[parameters]``: a table of tables (``[parameters.<name>]``); a ``status`` one of the
  identifiability table's; a ``value`` a finite number (positive for ``rho_ref``, ``b_ref``,
  ``strain_ratio``, which the predictions use); an ``error`` a finite number >= 0 (0: taken
  as exact, not propagated; a negative one was taken as exact without a word).

>>> read_values({"rho_cp": -5.0, "rho_lp": 1450.0}, ("rho_lp", "rho_cp"))
Traceback (most recent call last):
...
ValueError: [material] rho_cp = -5.0 must be > 0 (kg/m^3)
>>> parameter_tables({"parameters": {"R_T": {"error": -1.0}}})
Traceback (most recent call last):
...
ValueError: [parameters.R_T] error = -1.0 must be a finite number >= 0 (0: exact)
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

from .material_params import ASSUMED, DERIVED, DETERMINED, NOT_DETERMINED

#: per coefficient: (lower bound, whether it is excluded, upper bound excluded or None, units)
RANGES: dict[str, tuple[float, bool, float | None, str]] = {
    "B0": (0.0, True, None, "Pa"), "B_over_A": (0.0, True, None, ""),
    "rho_lp": (0.0, True, None, "kg/m^3"), "rho_cp": (0.0, True, None, "kg/m^3"),
    "b0": (0.0, False, None, "Pa s^2 m^3/kg"), "b1": (0.0, False, None, "Pa s^2 m^6/kg^2"),
    "a": (0.0, True, 1.0, ""), "lam": (0.0, True, None, ""), "lam1": (0.0, True, None, ""),
    "R_T": (0.0, True, None, ""), "xi_T": (0.0, False, None, "m"),
    "eta1": (0.0, True, None, "Pa s^2"), "Delta_c": (0.0, True, 1.0, ""),
}
#: the densest packing fraction rho_cp / rho_p may reach (fcc/hcp spheres: 0.7405)
MAX_PHI_CP = 0.7405
#: the rows whose value the predictions use, each positive
POSITIVE_ROWS = ("rho_ref", "b_ref", "strain_ratio")
STATUSES = (DETERMINED, ASSUMED, NOT_DETERMINED, DERIVED)


def _number(v: Any) -> bool:
    return not isinstance(v, bool) and isinstance(v, (int, float)) and math.isfinite(v)


def _rule(name: str) -> str:
    lo, open_lo, hi, units = RANGES[name]
    text = f"{'>' if open_lo else '>='} {lo:g}" + (f" and < {hi:g}" if hi is not None else "")
    return text + (f" ({units})" if units else "")


def read_values(table: dict[str, Any], names: Sequence[str]) -> dict[str, float]:
    """The coefficients of a ``[material]`` table that are among ``names``, checked (module
    docstring); ValueError naming the first that is not."""
    values: dict[str, float] = {}
    for k, v in table.items():
        if k not in names:
            continue
        if not _number(v):
            raise ValueError(f"[material] {k} = {v!r} must be a finite number")
        if k in RANGES:
            lo, open_lo, hi, _ = RANGES[k]
            if (v <= lo if open_lo else v < lo) or (hi is not None and v >= hi):
                raise ValueError(f"[material] {k} = {v!r} must be {_rule(k)}")
        values[k] = float(v)
    if not values:
        raise ValueError("[material] holds no coefficient: nothing to predict from")
    if "rho_lp" in values and "rho_cp" in values and not values["rho_lp"] < values["rho_cp"]:
        raise ValueError(f"[material] rho_lp = {values['rho_lp']!r} must be below rho_cp = "
                         f"{values['rho_cp']!r} (kg/m^3)")
    return values


def parameter_tables(data: dict[str, Any]) -> dict[str, dict[str, Any]]:
    """The ``[parameters.<name>]`` tables of a material file, checked (module docstring);
    ValueError naming the first key that is not."""
    params = data.get("parameters", {})
    if not isinstance(params, dict):
        raise ValueError(f"parameters = {params!r} must be a table of [parameters.<name>] "
                         "tables")
    for name, p in params.items():
        if not isinstance(p, dict):
            raise ValueError(f"[parameters] {name} = {p!r} must be a table "
                             f"([parameters.{name}] with status, value, error)")
        where = f"[parameters.{name}]"
        status = p.get("status")
        if status is not None and status not in STATUSES:
            raise ValueError(f"{where} status = {status!r} must be one of "
                             + ", ".join(repr(s) for s in STATUSES))
        for key in ("value", "error"):
            v = p.get(key)
            if v is None:
                continue
            if key == "error" and not (_number(v) and v >= 0):
                raise ValueError(f"{where} error = {v!r} must be a finite number >= 0 "
                                 "(0: exact)")
            if key == "value" and not _number(v):
                raise ValueError(f"{where} value = {v!r} must be a finite number")
            if key == "value" and name in POSITIVE_ROWS and not v > 0:
                raise ValueError(f"{where} value = {v!r} must be > 0")
    return params


def cross_check(table: dict[str, Any], values: dict[str, float],
                params: dict[str, dict[str, Any]], rho_p: float | None) -> None:
    """What the two halves of a material file must agree on; ValueError naming the key:

    * ``[parameters.<name>] value``, where given, equals ``[material] <name>``;
    * a coefficient in ``[material]`` is not ``status = "not determined"``, and one that is
      ``"determined"`` has an ``error`` (a determined value without one would be taken as
      exact);
    * ``rho_cp / rho_p`` at most :data:`MAX_PHI_CP` (with the grain density known);
    * ``dilatancy_stress`` false or absent: the fits assume the paper's minimal model;
    * where ``b0``, ``b1``, ``a`` and ``rho_cp`` are all given, with the gauge rows
      ``[parameters.rho_ref]`` and ``[parameters.b_ref]``: ``b(rho_ref)`` (eq. 2b-5) equals
      ``b_ref`` within two of its errors, i.e. ``f(rho_ref) = 1``, the gauge ``lam``, ``lam1``,
      ``R_T`` and ``eta1`` were fitted in (a hand-edited ``b0`` that made ``f(rho_ref)`` 0.83
      was accepted; review of 2026-12-24).

    >>> cross_check({"lam": 5.0}, {"lam": 5.0}, {"lam": {"status": "determined",
    ...              "value": 5.0}}, None)
    Traceback (most recent call last):
    ...
    ValueError: [parameters.lam] is determined but has no error (it would be taken as exact)
    """
    for name, v in values.items():
        p = params.get(name, {})
        given = p.get("value")
        if given is not None and not math.isclose(given, v, rel_tol=1e-9, abs_tol=0.0):
            raise ValueError(f"[parameters.{name}] value = {given!r} disagrees with [material] "
                             f"{name} = {v!r}")
        if p.get("status") == NOT_DETERMINED:
            raise ValueError(f"[material] {name} = {v!r} is given, but [parameters.{name}] "
                             f"says status = {NOT_DETERMINED!r}: remove one")
        if p.get("status") == DETERMINED and p.get("error") is None:
            raise ValueError(f"[parameters.{name}] is determined but has no error (it would "
                             "be taken as exact)")
    if rho_p and "rho_cp" in values and values["rho_cp"] > MAX_PHI_CP * rho_p:
        raise ValueError(f"[material] rho_cp = {values['rho_cp']!r} must be <= "
                         f"{MAX_PHI_CP:g} rho_p = {MAX_PHI_CP * rho_p:.6g} kg/m^3 (no packing "
                         "of spheres is denser)")
    dil = table.get("dilatancy_stress", False)
    if dil is not False:
        raise ValueError(f"[material] dilatancy_stress = {dil!r} must be false: the fits and "
                         "the predictions assume the paper's minimal model")
    _check_gauge(values, params)


def _check_gauge(values: dict[str, float], params: dict[str, dict[str, Any]]) -> None:
    """``b(rho_ref) = b_ref`` within two errors where the file gives b(rho)'s whole shape."""
    from gsh_model.material import b_of_rho

    shape = ("b0", "b1", "a", "rho_cp")
    rho_ref = params.get("rho_ref", {}).get("value")
    b_ref = params.get("b_ref", {}).get("value")
    if not all(k in values for k in shape) or not _number(rho_ref) or not _number(b_ref):
        return
    if not rho_ref < values["rho_cp"]:
        raise ValueError(f"[material] rho_cp = {values['rho_cp']!r} must exceed the gauge's "
                         f"rho_ref = {rho_ref!r} kg/m^3")
    b = float(b_of_rho(float(rho_ref), *(values[k] for k in shape)))
    tol = max(2.0 * float(params["b_ref"].get("error") or 0.0), 1e-9 * abs(b_ref))
    if abs(b - b_ref) > tol:
        raise ValueError(f"[material] b0, b1, a, rho_cp give b(rho_ref = {rho_ref:.6g} kg/m^3) "
                         f"= {b:.4g}, but [parameters.b_ref] = {b_ref:.4g} (within {tol:.2g}) "
                         f"is the gauge f(rho_ref) = 1 lam, lam1, R_T, eta1 were fitted in "
                         f"(here f(rho_ref) = {(b_ref / b) ** 0.5 if b > 0 else math.nan:.3g})")


__all__ = ["MAX_PHI_CP", "RANGES", "STATUSES", "cross_check", "parameter_tables",
           "read_values"]
