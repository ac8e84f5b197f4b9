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

``rho_ref`` is the density where the most of the three kinds of run (transients,
cessations, eq.-27 densities) lie within the tolerance, so that the most coefficients are
determined; ties go to the density with the most transients, then to the transients' order,
then the cessations', then the eq.-27 densities' from the middle one outwards.

>>> reference_phi([0.6], [0.61], [0.59, 0.6, 0.61])   # tie 2 : 2, the transients' density
0.6
>>> reference_phi([0.6], [0.61], [0.61])              # 2 kinds at 0.61, 1 at 0.6
0.61
>>> reference_phi([], [], [0.59, 0.6, 0.61])
0.6
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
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


def reference_phi(transients: Sequence[float], cessations: Sequence[float],
                  eq27: Sequence[float], tol: float = PHI_TOLERANCE) -> float | None:
    """The packing fraction of ``rho_ref`` from the densities of the transients, the
    cessations and the eq.-27 rows (module docstring); None without any."""
    kinds = [list(transients), list(cessations), list(eq27)]
    mid = sorted(range(len(eq27)), key=lambda i: (abs(i - len(eq27) // 2), i))
    candidates = [*transients, *cessations, *[eq27[i] for i in mid]]
    if not candidates:
        return None

    def score(c: float) -> tuple[int, int]:
        return (sum(any(near(p, c, tol) for p in k) for k in kinds),
                sum(near(p, c, tol) for p in transients))

    return max(candidates, key=score)   # the first of the best: the order breaks ties


def split(rows: Sequence[dict[str, Any]], ref: float | None, tol: float = PHI_TOLERANCE
          ) -> tuple[list[dict[str, Any]], list[dict[str, Any]]]:
    """``rows`` (each with a ``phi``) at ``ref`` (within ``tol``) and elsewhere."""
    inside = [ref is not None and near(r["phi"], ref, tol) for r in rows]
    return ([r for r, i in zip(rows, inside, strict=True) if i],
            [r for r, i in zip(rows, inside, strict=True) if not i])


def elsewhere(what: str, rows: Sequence[dict[str, Any]], show: Callable[[dict], str],
              ref: float, tol: float = PHI_TOLERANCE) -> str:
    """The note on the runs not at ``rho_ref``: what they measured and why it is not used
    (empty without any)."""
    if not rows:
        return ""
    items = ", ".join(f"{show(r)} at phi {r['phi']:.4g}" for r in rows)
    return (f"not used: {what} {items} (not within {tol:g} of phi_ref {ref:.4g}; converting "
            "to the gauge needs f(rho)/f(rho_ref), i.e. the shape of b(rho), which is not "
            "determined)")


__all__ = ["PHI_TOLERANCE", "elsewhere", "near", "reference_phi", "split"]
