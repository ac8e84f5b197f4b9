"""The GSH laws the fits use, as functions of their fit parameters. Each one calls
``gsh_model`` for the physics (the formulas are written there once); this module only
chooses the parameters the data can fix and says how they map onto the model's.

Conventions: SI; ``v_s = |v*_ij| = gamma_dot / sqrt(2)`` in simple shear; ``sigma_s =
|sigma*_ij|`` (the paper's shear stress, ``sqrt(2) tau`` for simple shear); ``mu_s =
sigma_s / P`` for gsh-mu; ``T_k`` the velocity variance per unit mass (m^2/s^2).

>>> round(float(eq27_pressure(10.0, 100.0, 0.5)), 9)
150.0
>>> round(float(gsh_mu_of_I(0.1, 0.4, 10.0)), 9)   # mu1 + c2 I^2
0.5
"""

from __future__ import annotations

import numpy as np

from gsh_model import closed_forms, critical, thermo
from gsh_model import compaction as gsh_compaction

__all__ = ["eq27_pressure", "eq27_shear", "gsh_mu_of_Ihat", "gsh_mu_of_I", "gsh_T_k",
           "shape_b", "ep_over_cT", "stresses_3b6", "cooling_T_k", "compaction_phi",
           "phi_lp_of", "phi_bar_of"]


def eq27_pressure(v_s, P_c, e_p):
    """eq. 27, ``P = P_c + e_p v_s^2`` (:func:`gsh_model.critical.steady_pressure`)."""
    return critical.steady_pressure(np.asarray(v_s, dtype=float), P_c, e_p)


def eq27_shear(v_s, pi_c, e_s):
    """eq. 27, ``sigma_s = pi_c + e_s v_s^2`` (:func:`gsh_model.critical.steady_shear_stress`;
    ``pi_c`` stands for the rate-independent part, which includes the dilatancy stress when
    a material has ``dilatancy_stress=True``)."""
    return critical.steady_shear_stress(np.asarray(v_s, dtype=float), pi_c, e_s)


def gsh_mu_of_Ihat(I_hat, mu1, mu2):
    """eq. gsh-mu, ``mu_s = mu1 + (mu2 - mu1) I_hat`` (:func:`gsh_model.critical.mu_of_I_hat`)."""
    return critical.mu_of_I_hat(np.asarray(I_hat, dtype=float), mu1, mu2)


def gsh_mu_of_I(inertial, mu1, c2):
    """eq. gsh-mu written in I: ``I_hat = (I/I0)^2`` exactly at one density
    (:func:`gsh_model.critical.I0_of_e_p`), so ``mu = mu1 + c2 I^2`` with
    ``c2 = (mu2 - mu1) / I0^2``. From mu(I) data alone only ``c2`` is identified (mu2 and
    I0 are degenerate); mu2 needs ``I_hat``, i.e. e_p from the eq.-27 fits. Across densities
    exact only if e_p does not depend on the density. Evaluated as gsh-mu at
    ``I_hat = I^2`` and ``mu2 = mu1 + c2`` (``I0 = 1``)."""
    i = np.asarray(inertial, dtype=float)
    return critical.mu_of_I_hat(i * i, mu1, mu1 + c2)


def gsh_T_k(v_s, c_T):
    """Steady ``T_k = c_T v_s^2``: ``T_g = f v_s`` (eq. TgVs) and ``T_k = b T_g^2 / 3``
    (:func:`gsh_model.thermo.kinetic_temperature`), so ``c_T = b f^2 / 3 = eta1 / (3 R_T rho)``;
    evaluated with ``f = 1``, ``b = 3 c_T`` (only the product ``b f^2`` is identified)."""
    return thermo.kinetic_temperature(3.0 * c_T, critical.steady_T_g(np.asarray(v_s, float),
                                                                      1.0))


def shape_b(b_ref: float, s: float, a: float, rho_cp: float, rho_ref: float) -> tuple[float, float]:
    """``(b0, b1)`` of eq. 2b-5's ``b(rho) = b1/rho + b0 (1 - rho/rho_cp)^a`` in the fit's
    parameters: ``s`` the ratio of the ``b0`` term to the ``b1`` term at ``rho_ref`` and
    ``b_ref = b(rho_ref)``, so ``b1 = b_ref rho_ref / (1 + s)`` and
    ``b0 = s b1 / (rho_ref (1 - rho_ref/rho_cp)^a)``.

    >>> from gsh_model import Material
    >>> b0, b1 = shape_b(2.0, 3.0, 0.3, 1600.0, 1500.0)
    >>> m = Material.default().replace(b0=b0, b1=b1, a=0.3, rho_cp=1600.0)
    >>> round(m.b(1500.0), 12), round(b0 * (1 - 1500 / 1600) ** 0.3 / (b1 / 1500), 12)
    (2.0, 3.0)
    """
    b1 = b_ref * rho_ref / (1.0 + s)
    return s * b1 / (rho_ref * (1.0 - rho_ref / rho_cp) ** a), b1


def ep_over_cT(rho, s: float, a: float, rho_cp: float, rho_ref: float) -> np.ndarray:
    """``e_p / c_T`` of eq. 27 and GSH's steady ``T_k = c_T v_s^2`` at densities ``rho``
    (kg/m^3): ``e_p = g_p f^2`` (eq. 2b-5-2, :meth:`gsh_model.Material.g_p`) and
    ``c_T = b f^2 / 3`` (``T_k = b T_g^2 / 3``, :func:`gsh_model.thermo.kinetic_temperature`),
    so ``f`` cancels and the ratio ``3 g_p / b = -(3/2) rho^2 d ln b / d rho`` depends on the
    shape of ``b(rho)`` alone (``s``, ``a``, ``rho_cp``: :func:`shape_b`), not its scale.

    >>> r = ep_over_cT([1400.0, 1500.0], 0.0, 0.5, 1600.0, 1500.0)  # b = b1/rho: 3 rho / 2
    >>> [round(float(x), 6) for x in r]
    [2100.0, 2250.0]
    """
    from gsh_model.material import b_of_rho, db_drho_of_rho, g_p_of_rho

    b0, b1 = shape_b(1.0, s, a, rho_cp, rho_ref)
    x = np.atleast_1d(np.asarray(rho, float))
    g_p = g_p_of_rho(x, db_drho_of_rho(x, b0, b1, a, rho_cp))
    return 3.0 * g_p / b_of_rho(x, b0, b1, a, rho_cp)


def stresses_3b6(eps_s, B, b_over_a, Delta_c, Delta0, L, L1, u_c=None):
    """``(P, sigma_s)`` in Pa along the strain ``eps_s`` from an isotropic start: the state
    of eq. 3b-6 (:func:`gsh_model.closed_forms.approach_3b6`; ``u_c = 1/L`` unless given)
    in the stresses of eq. 2b-2b (:func:`gsh_model.thermo.elastic_pressure`,
    :func:`~gsh_model.thermo.elastic_shear_stress`) at one density, ``B`` in Pa and
    ``A = B / b_over_a``. ``P`` is ``P_Delta`` alone: the rate terms ``e_p v_s^2``,
    ``e_s v_s^2`` of eq. 27 are left out, which is right for the quasi-static runs the fit
    is for (``I_hat = (I/I0)^2`` below 1e-2 at I <= 0.02 for I0 ~ 0.3)."""
    delta, u_s = closed_forms.approach_3b6(eps_s, Delta_c, Delta0, L, L1, u_c=u_c)
    delta = np.maximum(delta, 1e-300)
    A = B / b_over_a
    return thermo.elastic_pressure(B, A, delta, u_s), thermo.elastic_shear_stress(A, delta, u_s)


def cooling_T_k(t, T_k0, tau):
    """``T_k(t)`` after cessation in GSH: ``T_g = T_g0 / (1 + R_T T_g0 t)``
    (:func:`gsh_model.closed_forms.cessation_T_g`) in ``T_k = b T_g^2 / 3``, i.e.
    ``T_k0 / (1 + t/tau)^2`` with ``tau = 1 / (R_T T_g0)`` and ``T_k0 = b T_g0^2 / 3``;
    evaluated with ``T_g0 = 1``, ``R_T = 1/tau``, ``b = 3 T_k0``."""
    return thermo.kinetic_temperature(3.0 * T_k0, closed_forms.cessation_T_g(t, 1.0, 1.0 / tau))


def compaction_phi(n, phi_lp, phi_cp, phi0, kappa, p_over_b0):
    """GSH compaction after ``n`` taps (:func:`gsh_model.compaction.packing_after_taps`)."""
    return gsh_compaction.packing_after_taps(n, phi_lp, phi_cp, phi0, kappa, p_over_b0)


def phi_lp_of(phi_bar, phi_cp):
    """``phi_lp`` of a ``phi_bar`` (eq. 2b-4, :func:`gsh_model.compaction.phi_lp_of`)."""
    return gsh_compaction.phi_lp_of(phi_bar, phi_cp)


def phi_bar_of(phi_lp, phi_cp):
    """``phi_bar`` of a ``phi_lp`` (eq. 2b-4, :func:`gsh_model.compaction.phi_bar`)."""
    return gsh_compaction.phi_bar(phi_lp, phi_cp)
