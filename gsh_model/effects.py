"""The effects a GSH right-hand side is assembled from.

======================  ======================================================================
``elasticity``           the elastic stress pi_ij in the Cauchy stress (and P_Delta in P)
``seismic_pressure``     the fluid pressure P_T = g_p T_g^2
``viscous``              the viscous stress -eta1 T_g v*_ij
``dilatancy``            the alpha1 u*_ij v*_ij source of Delta (eq. eqD2)
``diffusion``            T_g diffusion xi_T^2 nabla^2 T_g (1-D models only)
``agitation``            external agitation T_e^2 in the T_g balance (eq. Tg1, TE)
``density_variation``    rho follows continuity (or the pressure constraint)
``objective``            the co-rotational (Jaumann) terms of the u*_ij derivative
======================  ======================================================================

A disabled effect's term is not assembled at all (it is not multiplied by zero). By default
every effect but ``objective`` is on.

>>> sorted(resolve(["dilatancy"]))
['dilatancy']
>>> "objective" in resolve(None), "objective" in resolve({"objective": True})
(False, True)
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping

ALL = ("elasticity", "seismic_pressure", "viscous", "dilatancy", "diffusion", "agitation",
       "density_variation", "objective")
DEFAULT = frozenset(ALL) - {"objective"}


def resolve(effects: Iterable[str] | Mapping[str, bool] | None) -> frozenset[str]:
    """The set of enabled effects: ``None`` = default, an iterable = exactly those, a mapping =
    default with the given switches."""
    if effects is None:
        return DEFAULT
    if isinstance(effects, Mapping):
        bad = [k for k in effects if k not in ALL]
        if bad:
            raise ValueError(f"unknown effect(s) {bad}; allowed: {', '.join(ALL)}")
        return frozenset((DEFAULT | {k for k, v in effects.items() if v})
                         - {k for k, v in effects.items() if not v})
    chosen = frozenset(effects)
    bad = sorted(chosen - set(ALL))
    if bad:
        raise ValueError(f"unknown effect(s) {bad}; allowed: {', '.join(ALL)}")
    return chosen
