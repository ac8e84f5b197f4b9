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

* ``B0`` where the data give its scale -- the start-up transients' ``B(rho)`` of the fit
  summary beside the material (:func:`comparisons.fitted_inputs.anchors_of`) -- is *anchored*
  to it: ``B0`` is the weighted mean of ``B / B_shape(rho; rho_lp, rho_cp)`` over the
  transients inside the window, with that material's ``rho_lp`` and ``rho_cp`` (fitted,
  moved by an error or placeholders; the window holds the transients' densities), as the
  material fit makes it. It then has no alternatives of its own: ``B`` at the transients'
  density is measured (and moved by its error in the predictive error), and what the data do
  not fix, ``B`` elsewhere, moves with the alternatives of the window. (With
  ``Material.default()``'s 7e9 Pa against a fitted 1e6 Pa, halving or doubling ``B0`` could
  not reveal a sensitivity: the static stresses dwarfed the rate terms whatever the factor,
  and ``mu_s`` at 1000/s came out 'predicted' 0.409 +- 0.012 against 0.360.) Transients that
  all lie outside a fitted window give only a scale: ``B0`` is their ``B``'s geometric mean,
  alternatives x0.1 and x10 (``B_shape`` is of order one inside the window, and a decade
  either way spans where the rate terms of eq. 27 go from negligible to dominant). Without a
  transient ``B0`` is ``Material.default()``'s, alternatives x0.5 and x2: then ``Delta_c``,
  ``lam`` and ``lam1`` (the transients' too) are placeholders, and every stress depends on
  them;
* transport coefficients, ``xi_T``, ``Delta_c``: ``Material.default()``'s value,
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
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

from gsh_model.material import Material, MaterialError, rho_bar_of, rho_lp_of

from .fitted_inputs import Inputs, anchors_of, b0_of, inputs_of, summary_beside
from .fitted_toml import cross_check, parameter_tables, read_values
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


#: undetermined coefficients whose placeholder (Material.default()'s) may lie orders of
#: magnitude from the truth, so that x0.5 / x2 about it can miss a quantity's dependence on
#: them: the demo's start-up sigma_s came out "predicted" at 29 Pa against the DEM's 6386 Pa
#: (z 16), the placeholder Delta_c = 1e-4 with the anchored B0 = 3.6e4 Pa making the elastic
#: stress vanish, so that halving or doubling Delta_c moved nothing; they are also moved by
#: :data:`WIDE_FACTORS`
WIDE = ("Delta_c", "lam", "lam1", "R_T", "eta1", "xi_T")
WIDE_FACTORS = (0.01, 100.0)


class FittedMaterialError(ValueError):
    """A file that is not a fitted material, or one that lacks what the predictions need."""


@dataclass
class FittedMaterial:
    """``values``: the determined and assumed coefficients; ``errors``: standard errors of the
    determined ones; ``status``/``needs``: per coefficient, from ``[parameters.<name>]``;
    ``rho_p`` (kg/m^3) and ``rho_ref`` (the gauge's density) where known; ``summary``: the
    fit summary (``fits.json``) the material was made from, whose primaries the predictive
    errors move (:mod:`comparisons.fitted_inputs`); ``anchors``: ``(rho, B, B_err)`` of its
    transients (None: the summary's), which an undetermined ``B0`` is anchored to."""

    values: dict[str, float]
    errors: dict[str, float]
    status: dict[str, str]
    needs: dict[str, str]
    rho_p: float | None
    rho_ref: float | None
    path: str = ""
    table: dict[str, Any] = field(default_factory=dict)
    summary: dict[str, Any] | None = None
    anchors: tuple[tuple[float, float, float], ...] | None = None
    _inputs: dict[Any, Inputs] = field(default_factory=dict, init=False, repr=False,
                                       compare=False)

    @classmethod
    def from_values(cls, values: dict[str, float], errors: dict[str, float] | None = None,
                    rho_p: float | None = None, rho_ref: float | None = None,
                    summary: dict[str, Any] | None = None) -> FittedMaterial:
        """From plain numbers (every given coefficient counts as determined); ``summary``: a
        fit summary that made them (its transients anchor an undetermined ``B0``)."""
        errors = dict(errors or {})
        status = {n: DETERMINED if n in values else "not determined" for n in COEFFICIENTS}
        return cls(dict(values), errors, status, {}, rho_p, rho_ref, summary=summary)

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
        try:
            cross_check(table, values, params, rho_p)
        except ValueError as exc:
            raise FittedMaterialError(f"{path}: {exc}") from None
        b_ref = params.get("b_ref", {}).get("value")
        out = cls(values, errors, status, needs, rho_p, rho_ref, str(path), params,
                  summary=summary_beside(path))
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

    def inputs(self) -> Inputs:
        """The primary quantities the predictive errors move, and the materials they make
        (:func:`comparisons.fitted_inputs.inputs_of`; cached while the values, errors and
        densities stay)."""
        key = (self.rho_p, self.rho_ref, id(self.summary), tuple(sorted(self.values.items())),
               tuple(sorted(self.errors.items())))
        if key not in self._inputs:
            self._inputs.clear()
            self._inputs[key] = inputs_of(self)
        return self._inputs[key]

    def anchor_list(self) -> tuple[tuple[float, float, float], ...]:
        """``(rho, B, B_err)`` of the transients an undetermined ``B0`` is anchored to."""
        return self.anchors if self.anchors is not None else anchors_of(self.summary,
                                                                        self.rho_p)

    def b0_mode(self) -> str:
        """How an undetermined ``B0`` is placed (module docstring): ``"anchored"``,
        ``"scale"`` (transients outside the fitted window only) or ``"default"``."""
        anchors = self.anchor_list()
        if not anchors:
            return "default"
        lp, cp = self.values.get("rho_lp"), self.values.get("rho_cp")
        if lp is None or cp is None:
            return "anchored"
        bar = rho_bar_of(lp, cp)
        return "anchored" if any(bar < rho < cp for rho, _, _ in anchors) else "scale"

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
        # the gauge density too: a window without it would leave f(rho_ref) undefined; and
        # the densities of the transients an undetermined B0 is anchored to
        rhos = [*rhos, self.rho_ref] if self.rho_ref else list(rhos)
        if "B0" not in self.values:
            cp = self.values.get("rho_cp")
            rhos += [rho for rho, _, _ in self.anchor_list() if cp is None or rho < cp]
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
        if "B0" not in self.values:
            vals["B0"] = self._b0(vals["rho_lp"], vals["rho_cp"]) * scale.get("B0", 1.0)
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

    def shifted(self, name: str, sign: float) -> FittedMaterial:
        """A copy with the determined coefficient ``name`` alone moved by ``sign`` standard
        errors (the predictive errors move the primaries instead: :meth:`inputs`)."""
        return replace(self, values={**self.values,
                                     name: self.values[name] + sign * self.errors[name]})

    def _b0(self, rho_lp: float, rho_cp: float) -> float:
        """The placeholder of an undetermined ``B0`` in the window ``rho_lp``, ``rho_cp``
        (module docstring)."""
        anchors = self.anchor_list()
        b0 = b0_of(anchors, rho_lp, rho_cp) if anchors else None
        if b0 is not None:
            return b0
        if anchors:
            return math.exp(sum(math.log(b) for _, b, _ in anchors) / len(anchors))
        return Material.default().B0

    def variants(self) -> Iterator[tuple[str, dict[str, float]]]:
        """``(name, scale)`` for each undetermined coefficient and alternative (x0.5, x2;
        the scale coefficients of :data:`WIDE` also x0.01 and x100; ``B0``: none where
        anchored, x0.1 and x10 where only scaled by the transients)."""
        for name in self.undetermined:
            factors = (0.5, 2.0) + (WIDE_FACTORS if name in WIDE else ())
            if name == "B0":
                factors = {"anchored": (), "scale": (0.1, 10.0)}.get(self.b0_mode(), factors)
            for factor in factors:
                yield name, {name: factor}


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
