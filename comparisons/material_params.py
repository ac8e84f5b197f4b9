"""The rows of the fitted material's identifiability table (:mod:`comparisons.material_fit`):
:class:`Parameter`, the statuses, what run would determine each coefficient
(:data:`NEEDS`) and the small helpers the rows share."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from gsh_model.material import rho_bar_of

DETERMINED, ASSUMED, NOT_DETERMINED, DERIVED = ("determined", "fixed by assumption",
                                                "not determined", "derived")


@dataclass
class Parameter:
    """One row of the identifiability table. ``low``/``high``: the 2-sigma interval
    (``interval`` says how it was made); ``note``: the assumption (``fixed by assumption``),
    what run would determine it (``not determined``), or how it follows from the data;
    ``phi``: the measured packing fraction of the runs that fixed a row tied to a density (the
    mean where several did), None for the others."""

    name: str
    status: str
    units: str
    value: float | None = None
    error: float | None = None
    low: float | None = None
    high: float | None = None
    interval: str = ""
    observable: str = ""
    note: str = ""
    phi: float | None = None

    def toml(self) -> dict[str, Any]:
        """The ``[parameters.<name>]`` table (no None values: TOML has none)."""
        out: dict[str, Any] = {"status": self.status, "units": self.units}
        for k in ("value", "error"):
            if getattr(self, k) is not None:
                out[k] = float(getattr(self, k))
        if self.low is not None and self.high is not None:
            out["interval_2sigma"] = [float(self.low), float(self.high)]
            out["interval"] = self.interval
        if self.phi is not None:
            out["phi"] = float(self.phi)
        if self.observable:
            out["observable"] = self.observable
        key = {ASSUMED: "assumption", NOT_DETERMINED: "needs"}.get(self.status, "note")
        if self.note:
            out[key] = self.note
        return out


def finite(x) -> bool:
    return x is not None and isinstance(x, (int, float)) and math.isfinite(x)


def linearised(p: Parameter) -> Parameter:
    p.low, p.high, p.interval = p.value - 2 * p.error, p.value + 2 * p.error, "linearised"
    return p


def join_notes(*parts: str) -> str:
    return "; ".join(p for p in parts if p)


def noted(p: Parameter, *parts: str) -> Parameter:
    """``p`` with ``parts`` appended to its note."""
    p.note = join_notes(p.note, *parts)
    return p


#: a fitted coefficient whose standard error exceeds this fraction of its value is reported
#: as not determined (its 2-sigma interval would reach zero or beyond); a density (rho_lp,
#: rho_cp) is judged against the window rho_cp - rho_lp instead (:func:`resolved_density`)
MAX_RELATIVE_ERROR = 0.5

#: what run would determine each coefficient the data left unresolved
NEEDS = {
    "rho_cp": "tapping runs (kind tapping) compacting towards phi_cp",
    "rho_lp": "tapping runs that start looser (phi0 nearer phi_bar) or run longer: phi_bar "
              "is fixed by the early, slow part of the compaction",
    "B0": "start-up transients (shear from rest, I <= 0.02) and tapping runs (rho_bar, rho_cp)",
    "Delta_c": "start-up transients (shear from rest) at I <= 0.02",
    "lam": "start-up transients (shear from rest) at I <= 0.02",
    "lam1": "start-up transients (shear from rest) at I <= 0.02",
    "R_T": "cessation runs (shear, then the walls stop)",
    "eta1": "steady shear at rates high enough that e_s v_s^2 stands out of the noise of "
            "sigma_s (eq. 27)",
    "a": "steady shear at more densities, or nearer rho_cp, where d ln b / d rho changes "
         "most (the shape of b(rho), eq. 2b-5)",
    "b0": "steady shear at more densities, or nearer rho_cp (the shape of b(rho), eq. 2b-5)",
    "b1": "steady shear at more densities, or at lower ones, where the b1 / rho term shows "
          "(the shape of b(rho), eq. 2b-5)",
}


def resolved(p: Parameter) -> Parameter:
    """``p`` itself, or ``not determined`` when its error is too large (see
    :data:`MAX_RELATIVE_ERROR`), keeping the unresolved value and error in the note."""
    if p.status == DETERMINED and not (p.value and p.error is not None and
                                       p.error <= MAX_RELATIVE_ERROR * abs(p.value)):
        return Parameter(p.name, NOT_DETERMINED, p.units, observable=p.observable,
                         note=f"the data do not resolve it ({p.value:.3g} +- {p.error:.2g}); "
                              + NEEDS.get(p.name, ""))
    return p


def resolved_density(p: Parameter, rho_lp: float, rho_cp: float, rho_p: float) -> Parameter:
    """``rho_lp`` or ``rho_cp`` (kg/m^3) itself, or ``not determined`` (the unresolved value,
    error and every reason in the note). A density is judged by what it is used for, not by
    its error relative to its own value (an absolute density of ~1500 kg/m^3 would pass
    ``MAX_RELATIVE_ERROR`` with an interval spanning every packing): it is determined only
    where

    * its error is at most :data:`MAX_RELATIVE_ERROR` of the window ``rho_cp - rho_lp`` (where
      ``B(rho)`` rises from ``rho_bar`` to its divergence at ``rho_cp``; ``rho_cp - rho_bar =
      (20/9) (rho_cp - rho_lp)``), and
    * its 2-sigma interval ``[low, high]`` is physical: for ``rho_lp``, ``rho_bar = (20 low -
      11 rho_cp) / 9 > 0`` (B vanishes at a positive density) and ``high < rho_cp``; for
      ``rho_cp``, ``low > rho_lp`` and ``high < rho_p`` (phi_cp < 1).

    >>> lp = Parameter("rho_lp", DETERMINED, "kg/m^3", 1483.0, 140.0, 680.0, 1483.0)
    >>> print(resolved_density(lp, 1483.0, 1513.0, 2500.0).note)  # doctest: +ELLIPSIS
    the data do not resolve it (1.48e+03 +- 1.4e+02): its error exceeds 0.5 of the window ...
    """
    if p.status != DETERMINED:
        return p
    low = p.low if p.low is not None else p.value - 2 * p.error
    high = p.high if p.high is not None else p.value + 2 * p.error
    window = rho_cp - rho_lp
    why = []
    if not window > 0:
        why.append(f"rho_lp {rho_lp:.4g} is not below rho_cp {rho_cp:.4g}")
    elif not p.error <= MAX_RELATIVE_ERROR * window:
        why.append(f"its error exceeds {MAX_RELATIVE_ERROR:g} of the window rho_cp - rho_lp "
                   f"= {window:.3g} kg/m^3")
    if p.name == "rho_lp":
        bar = rho_bar_of(low, rho_cp)
        if not bar > 0:
            why.append(f"its 2-sigma interval [{low:.4g}, {high:.4g}] reaches rho_bar = (20 "
                       f"rho_lp - 11 rho_cp) / 9 = {bar:.4g} <= 0 (phi_bar {bar / rho_p:.3g})")
        if not high < rho_cp:
            why.append(f"its 2-sigma interval reaches rho_cp ({high:.4g} >= {rho_cp:.4g})")
    else:
        if not low > rho_lp:
            why.append(f"its 2-sigma interval reaches rho_lp ({low:.4g} <= {rho_lp:.4g})")
        if not high < rho_p:
            why.append(f"its 2-sigma interval reaches phi = 1 ({high:.4g} >= rho_p "
                       f"{rho_p:.4g})")
    if not why:
        return p
    return Parameter(p.name, NOT_DETERMINED, p.units, observable=p.observable,
                     note=f"the data do not resolve it ({p.value:.3g} +- {p.error:.2g}): "
                          + "; ".join(why) + "; " + NEEDS.get(p.name, ""))


#: what the synthetic tests measured for the tapping intervals (tests/test_fits_gsh.py:
#: GSH compaction data made by gsh_model, 30 taps, the fit's own noise model)
TAP_COVERAGE = {
    "phi_cp": "the 2-sigma profile-likelihood interval of phi_cp covers the truth in "
              "91-96 % of synthetic tests (the linearised one in 89-96 %)",
    "phi_cp_linear": "per Gamma the linearised 2-sigma intervals of phi_cp cover the truth in "
                     "89-96 % of synthetic tests (the profile ones in 91-96 %)",
    "phi_lp": "the 2-sigma profile-likelihood interval of phi_lp covers the truth in 98-99 % "
              "of synthetic tests (the linearised one in only 85-86 %)",
    "phi_lp_linear": "per Gamma the linearised 2-sigma intervals of phi_lp cover the truth in "
                     "only 85-86 % of synthetic tests (the profile ones in 98-99 %)",
}


__all__ = ["ASSUMED", "DERIVED", "DETERMINED", "MAX_RELATIVE_ERROR", "NEEDS", "NOT_DETERMINED",
           "TAP_COVERAGE", "Parameter", "finite", "join_notes", "linearised", "noted",
           "resolved", "resolved_density"]
