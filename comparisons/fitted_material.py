"""A fitted material as the predictions use it: the coefficients ``material.toml`` determines
(value and standard error), those fixed by assumption, and placeholders for the ones it
does not determine, so that a full :class:`gsh_model.Material` can be built and every
prediction tested for its sensitivity to what the data did not fix.

A placeholder is never a result: :mod:`comparisons.predict` evaluates each quantity with
every undetermined coefficient moved to two alternatives (:meth:`FittedMaterial.variants`)
and reports the quantity as *not predicted* (naming the coefficient and the run that would
determine it, :data:`comparisons.material_fit.NEEDS`) when it moves by more than a small
fraction of the DEM error.

Placeholders and their alternatives (SI; ``rho`` in kg/m^3):

* transport coefficients and ``B0``, ``xi_T``, ``Delta_c``: ``Material.default()``'s value,
  alternatives x0.5 and x2;
* ``rho_cp``, ``rho_lp``: ``Material.default()``'s packing fractions (0.64, 0.58) times
  ``rho_p``, widened to hold every density to be predicted (``rho_bar`` and ``rho_cp`` at
  least 0.01 ``rho_p`` away from it); alternatives halve and double that margin;
* the shape of ``b(rho)`` (``b0``, ``b1``, ``a``): ``Material.default()``'s shape, rescaled
  so that ``b(rho_ref) = eta1 / (R_T rho_ref)`` (the gauge ``f(rho_ref) = 1`` the fit is
  written in) with the material's own ``eta1`` and ``R_T``: the fitted ``b_ref``, and the
  gauge kept where ``eta1`` or ``R_T`` is moved by its error or is a placeholder (so that
  what does not depend on them, e.g. ``mu_s`` at ``rho_ref``, does not move with them);
  alternatives x0.5 and x2 of each (``a`` kept below 1), rescaled the same way.

>>> from gsh_model.material import B_OVER_A_PAPER
>>> fm = FittedMaterial.from_values({"lam": 9.0, "lam1": 2.0, "Delta_c": 0.05, "R_T": 5.0,
...                                  "eta1": 0.3, "B_over_A": B_OVER_A_PAPER}, rho_p=2500.0,
...                                  rho_ref=1575.0)
>>> sorted(fm.undetermined)[:3], round(fm.material([1500.0, 1575.0]).f(1575.0), 12)
(['B0', 'a', 'b0'], 1.0)
"""

from __future__ import annotations

import math
import re
import tomllib
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from gsh_model.material import Material, MaterialError, rho_bar_of, rho_lp_of

from .fitted_toml import parameter_tables, read_values
from .material_fit import ASSUMED, DETERMINED, NEEDS

#: the coefficients a full Material needs (``alpha1`` is written as ``Delta_c``)
COEFFICIENTS = ("B0", "B_over_A", "rho_lp", "rho_cp", "b0", "b1", "a", "lam", "lam1", "R_T",
                "xi_T", "eta1", "Delta_c")
_SHAPE = ("b0", "b1", "a")
#: packing fractions of the placeholder window (Material.default(): 1450, 1600 at 2500)
PHI_LP, PHI_CP = 0.58, 0.64
#: the least distance (in packing fraction) of rho_bar and rho_cp from a predicted density
MARGIN = 0.01

_NEEDS_MORE = {"b0": "steady shear at >= 3 densities (the shape of b(rho), eq. 2b-5)",
               "b1": "steady shear at >= 3 densities (the shape of b(rho), eq. 2b-5)",
               "a": "steady shear at >= 3 densities (the shape of b(rho), eq. 2b-5)",
               "xi_T": "a flow with a T_g gradient (a shear band, a 1D column)",
               "B_over_A": "a run that separates shear from compressional stiffness"}


class FittedMaterialError(ValueError):
    """A file that is not a fitted material, or one that lacks what the predictions need."""


@dataclass
class FittedMaterial:
    """``values``: the determined and assumed coefficients; ``errors``: standard errors of the
    determined ones; ``status``/``needs``: per coefficient, from ``[parameters.<name>]``;
    ``rho_p`` (kg/m^3) and ``rho_ref`` (the gauge's density) where known."""

    values: dict[str, float]
    errors: dict[str, float]
    status: dict[str, str]
    needs: dict[str, str]
    rho_p: float | None
    rho_ref: float | None
    path: str = ""
    table: dict[str, Any] = field(default_factory=dict)

    @classmethod
    def from_values(cls, values: dict[str, float], errors: dict[str, float] | None = None,
                    rho_p: float | None = None, rho_ref: float | None = None
                    ) -> FittedMaterial:
        """From plain numbers (every given coefficient counts as determined)."""
        errors = dict(errors or {})
        status = {n: DETERMINED if n in values else "not determined" for n in COEFFICIENTS}
        return cls(dict(values), errors, status, {}, rho_p, rho_ref)

    @classmethod
    def from_toml(cls, path: str | Path, rho_p: float | None = None) -> FittedMaterial:
        """A ``material.toml`` written by ``workbench fit --material``
        (:func:`comparisons.material_fit.write_material`); ``rho_p`` (kg/m^3) from the
        ``results.csv`` beside it unless given. Raises :class:`FittedMaterialError`, one line
        naming the key and its range (:mod:`comparisons.fitted_toml`)."""
        path = Path(path)
        if not path.is_file():
            raise FittedMaterialError(f"{path}: no such material file")
        try:
            data = tomllib.loads(path.read_text())
        except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError) as exc:
            raise FittedMaterialError(f"{path}: not a TOML material ({exc})") from None
        table = data.get("material")
        if not isinstance(table, dict):
            raise FittedMaterialError(f"{path}: no [material] table: not a material file")
        unknown = sorted(set(table) - set(Material.__dataclass_fields__))
        if unknown:
            raise FittedMaterialError(f"{path}: unknown material key(s) {unknown}")
        try:
            values = read_values(table, COEFFICIENTS)
            params = parameter_tables(data)
        except ValueError as exc:
            raise FittedMaterialError(f"{path}: {exc}") from None
        errors, status, needs = {}, {}, {}
        for name in COEFFICIENTS:
            p = params.get(name, {})
            status[name] = p.get("status", DETERMINED if name in values else "not determined")
            if name in values and p.get("error") is not None:
                errors[name] = float(p["error"])
            if name not in values:
                needs[name] = p.get("needs") or NEEDS.get(name) or _NEEDS_MORE.get(name, "")
        rho_ref = _rho_ref(params)
        if rho_p is None:
            from .material_fit import rho_p_of

            rho_p = rho_p_of(path.parent)
        b_ref = params.get("b_ref", {}).get("value")
        out = cls(values, errors, status, needs, rho_p, rho_ref, str(path), params)
        if b_ref is not None:
            out.table["b_ref_value"] = float(b_ref)
        return out

    # ---- what is known ----------------------------------------------------------------
    @property
    def undetermined(self) -> list[str]:
        """Coefficients without a value (each gets a placeholder and two alternatives)."""
        return [n for n in COEFFICIENTS if n not in self.values]

    @property
    def determined(self) -> list[str]:
        """Coefficients with a value and a standard error (propagated into predictions)."""
        return [n for n in COEFFICIENTS if n in self.values and self.status.get(n) !=
                ASSUMED and self.errors.get(n, 0.0) > 0]

    def need(self, name: str) -> str:
        """What run would determine ``name``."""
        return self.needs.get(name) or NEEDS.get(name) or _NEEDS_MORE.get(name, "")

    @property
    def b_ref(self) -> float | None:
        """``b(rho_ref)`` of the gauge, from the table or from ``eta1 / (R_T rho_ref)``."""
        if "b_ref_value" in self.table:
            return self.table["b_ref_value"]
        v = self.values
        if "eta1" in v and "R_T" in v and self.rho_ref:
            return v["eta1"] / (v["R_T"] * self.rho_ref)
        return None

    # ---- full materials -----------------------------------------------------------------
    def _window(self, rhos: list[float], scale: dict[str, float]) -> dict[str, float]:
        rp = self.rho_p or 2500.0
        # the gauge density too: a window without it would leave f(rho_ref) undefined
        rhos = [*rhos, self.rho_ref] if self.rho_ref else list(rhos)
        lo, hi = min(rhos) / rp, max(rhos) / rp
        out = {}
        cp = self.values.get("rho_cp")
        if cp is None:
            margin = max(PHI_CP - hi, MARGIN) * scale.get("rho_cp", 1.0)
            cp = (hi + margin) * rp
            out["rho_cp"] = cp
        if "rho_lp" not in self.values:
            phi_cp = cp / rp
            bar = min(rho_bar_of(PHI_LP, PHI_CP), lo - MARGIN)
            margin = (lo - bar) * scale.get("rho_lp", 1.0)
            bar = lo - margin
            out["rho_lp"] = rho_lp_of(bar, phi_cp) * rp
        return out

    def material(self, rhos: list[float], scale: dict[str, float] | None = None) -> Material:
        """A full Material: the fitted values, placeholders for the rest (module docstring),
        each undetermined coefficient's placeholder multiplied by ``scale[name]`` (the densities:
        their margin to ``rhos``, the densities to be predicted)."""
        scale = scale or {}
        d = Material.default()
        vals: dict[str, Any] = {}
        for name in COEFFICIENTS:
            if name in self.values:
                vals[name] = self.values[name]
            elif name not in ("rho_lp", "rho_cp"):
                vals[name] = getattr(d, name) * scale.get(name, 1.0)
        if vals["a"] >= 1.0:
            vals["a"] = 0.5 * (1.0 + d.a)
        vals.update(self._window(rhos, scale))
        # the gauge f(rho_ref) = 1 in every variant: b(rho_ref) = eta1 / (R_T rho_ref) with
        # this material's eta1 and R_T (fitted, moved by an error, or placeholders)
        b_ref = vals["eta1"] / (vals["R_T"] * self.rho_ref) if self.rho_ref else None
        if b_ref and any(n in self.undetermined for n in _SHAPE):
            trial = Material(**vals, dilatancy_stress=False)
            s = b_ref / trial.b(self.rho_ref) if self.rho_ref < trial.rho_cp else 1.0
            for n in ("b0", "b1"):
                if n in self.undetermined:
                    vals[n] *= s
        return Material(**vals, dilatancy_stress=False)

    def variants(self) -> Iterator[tuple[str, dict[str, float]]]:
        """``(name, scale)`` for each undetermined coefficient and alternative (x0.5, x2)."""
        for name in self.undetermined:
            for factor in (0.5, 2.0):
                yield name, {name: factor}

    def shifted(self, name: str, sign: float) -> FittedMaterial:
        """A copy with the determined ``name`` moved by ``sign`` standard errors."""
        vals = dict(self.values)
        vals[name] = vals[name] + sign * self.errors[name]
        return FittedMaterial(vals, self.errors, self.status, self.needs, self.rho_p,
                              self.rho_ref, self.path, self.table)


def _rho_ref(params: dict[str, Any]) -> float | None:
    """The gauge density: ``[parameters.rho_ref]``, or the number in ``f``'s note (older
    files)."""
    p = params.get("rho_ref")
    if isinstance(p, dict) and p.get("value") is not None:
        return float(p["value"])
    f = params.get("f")
    text = f.get("assumption", "") if isinstance(f, dict) else ""
    m = re.search(r"rho_ref = ([0-9.eE+-]+) kg/m\^3", text)
    return float(m.group(1)) if m else None


def check_material(fm: FittedMaterial) -> None:
    """Refuse a fitted material that cannot be used (a value that breaks the Material's own
    checks), naming why."""
    try:
        fm.material([fm.rho_ref or PHI_LP * (fm.rho_p or 2500.0) + 1.0])
    except (MaterialError, ValueError) as exc:
        raise FittedMaterialError(f"{fm.path or 'material'}: {exc}") from None
    for k, e in fm.errors.items():
        if not math.isfinite(e):
            raise FittedMaterialError(f"{fm.path}: error of {k} is not finite")


__all__ = ["COEFFICIENTS", "FittedMaterial", "FittedMaterialError", "check_material"]
