"""The density of the fitted material's gauge ``f(rho_ref) = 1`` and the runs measured there
(:mod:`comparisons.material_fit`).

In steady shear ``T_g = f v_s`` with ``f(rho)^2 = eta1 / (R_T b(rho) rho)`` (eq. ath-f,
:meth:`gsh_model.Material.f`). What the runs measure is a coefficient times ``f`` at *their*
density: ``lambda f``, ``lambda1 f`` (transients), ``R_T f = 1 / (tau v_s0)`` (cessation),
``e_s = eta1 f`` (eq. 27). In the gauge these are ``lam``, ``lam1``, ``R_T``, ``eta1`` only
where ``f = 1``, i.e. at ``rho_ref``; a run at another density ``rho_X`` gives the coefficient
times ``f(rho_X) / f(rho_ref)``, a ratio fixed by the shape of ``b(rho)``, which the fit does
not determine. So only runs within :data:`PHI_TOLERANCE` (in packing fraction) of
``rho_ref`` are used for those four coefficients; the others are named in the table's note.

Every density compared here is a *measured* one: a transient's or a cessation's ``phi``, and
an eq.-27 row's ``phi``, the mean measured phi of the runs of its group
(:func:`comparisons.rheology.fit_per_phi` groups them by their target, ``phi_target``, which
a DEM slab misses by 0.006 and more). A run that is one of an eq.-27 group's runs
(``run_ids``: its steady state entered that fit, itself or as a steady duplicate) counts as
at that group's density whatever its distance from the mean: the group's ``e_s`` is measured
on it.

``rho_ref`` is the density where the most of the three kinds of run (transients,
cessations, eq.-27 densities) lie within the tolerance, so that the most coefficients are
determined; ties go to the density with the most transients, then to the transients' order,
then the cessations', then the eq.-27 densities' from the middle one outwards.

>>> def rows(*phis): return [{"phi": p} for p in phis]
>>> reference(rows(0.6), rows(0.61), rows(0.59, 0.6, 0.61)).phi   # tie 2 : 2, the transients'
0.6
>>> reference(rows(0.6), rows(0.61), rows(0.61)).phi              # 2 kinds at 0.61, 1 at 0.6
0.61
>>> reference([], [], rows(0.59, 0.6, 0.61)).phi
0.6
>>> ces = [{"phi": 0.581, "run_id": "c"}]            # one of the group's runs, 0.007 off
>>> group = [{"phi": 0.574, "run_ids": ["a", "b", "c"]}]
>>> ref = reference([], ces, group)
>>> ref.phi, [len(split(k, ref)[0]) for k in (ces, group)]
(0.581, [1, 1])
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

#: the packing-fraction tolerance within which a run counts as at ``rho_ref`` (its ``f`` is
#: taken as ``f(rho_ref) = 1``). Across it ``f`` itself may change by some per cent, by how
#: much depends on the undetermined shape of ``b(rho)`` (0.5 % for ``Material.default()``,
#: 2.4 % for the steeper b(rho) of tests/test_material_fit_density.py); it is the scatter of
#: the measured phi of runs prepared at one target that it has to absorb
PHI_TOLERANCE = 0.005


def near(phi: float, ref: float, tol: float = PHI_TOLERANCE) -> bool:
    """Whether packing fraction ``phi`` lies within ``tol`` of ``ref``."""
    return abs(phi - ref) <= tol + 1e-12


@dataclass(frozen=True)
class Reference:
    """The density of the gauge: its measured ``phi`` and the runs measured there by
    construction (the candidate's own: a run, or an eq.-27 group's runs)."""

    phi: float
    runs: frozenset[str] = frozenset()


def runs_of(row: dict[str, Any]) -> frozenset[str]:
    """The runs a row was measured on: an eq.-27 row's ``run_ids`` (replica means ``a+b``
    split), else its own ``run_id``."""
    ids = row.get("run_ids")
    ids = ids if ids is not None else ([row["run_id"]] if row.get("run_id") is not None
                                       else [])
    return frozenset(part for r in ids for part in str(r).split("+"))


def at(row: dict[str, Any], ref: Reference | None, tol: float = PHI_TOLERANCE) -> bool:
    """Whether ``row`` counts as at ``ref``: its measured phi within ``tol``, or one of its
    runs among ``ref``'s (module docstring)."""
    return ref is not None and (near(row["phi"], ref.phi, tol) or bool(runs_of(row) & ref.runs))


def reference(transients: Sequence[dict[str, Any]], cessations: Sequence[dict[str, Any]],
              eq27: Sequence[dict[str, Any]], tol: float = PHI_TOLERANCE) -> Reference | None:
    """The density of ``rho_ref`` from the rows (each with a measured ``phi``) of the
    transients, the cessations and the eq.-27 fits (module docstring); None without any."""
    kinds = [list(transients), list(cessations), list(eq27)]
    mid = sorted(range(len(eq27)), key=lambda i: (abs(i - len(eq27) // 2), i))
    candidates = [Reference(r["phi"], runs_of(r))
                  for r in [*transients, *cessations, *[eq27[i] for i in mid]]]
    if not candidates:
        return None

    def score(c: Reference) -> tuple[int, int]:
        return (sum(any(at(r, c, tol) for r in k) for k in kinds),
                sum(at(r, c, tol) for r in transients))

    return max(candidates, key=score)   # the first of the best: the order breaks ties


def split(rows: Sequence[dict[str, Any]], ref: Reference | None, tol: float = PHI_TOLERANCE
          ) -> tuple[list[dict[str, Any]], list[dict[str, Any]]]:
    """``rows`` (each with a measured ``phi``) at ``ref`` (:func:`at`) and elsewhere."""
    inside = [at(r, ref, tol) for r in rows]
    return ([r for r, i in zip(rows, inside, strict=True) if i],
            [r for r, i in zip(rows, inside, strict=True) if not i])


def elsewhere(what: str, rows: Sequence[dict[str, Any]], show: Callable[[dict], str],
              ref: Reference, tol: float = PHI_TOLERANCE) -> str:
    """The note on the runs not at ``rho_ref``: what they measured and why it is not used
    (empty without any)."""
    if not rows:
        return ""
    items = ", ".join(f"{show(r)} at phi {r['phi']:.4g}" for r in rows)
    return (f"not used: {what} {items} (measured phi not within {tol:g} of phi_ref "
            f"{ref.phi:.4g}; converting to the gauge needs f(rho)/f(rho_ref), i.e. the shape "
            "of b(rho), which is not determined)")


__all__ = ["PHI_TOLERANCE", "Reference", "at", "elsewhere", "near", "reference", "runs_of",
           "split"]
