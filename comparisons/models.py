"""Model functions fitted to DEM data. Units: SI; ``I`` is the inertial number
``gamma_dot d / sqrt(P / rho_p)``, ``v_s = |v*_ij| = gamma_dot / sqrt(2)`` in simple shear.

Friction conventions: the mu(I) law is written for ``tau / P``; GSH's eq. gsh-mu for
``sigma_s / P`` (``= sqrt(2) tau / P`` in simple shear). The fits keep the column they were
given and say which.
"""

from __future__ import annotations

import numpy as np


def mu_of_I(inertial, mu1, mu2, I0):
    """mu(I) rheology (Jop, Forterre & Pouliquen): ``mu1 + (mu2 - mu1) / (1 + I0 / I)``."""
    inertial = np.asarray(inertial, dtype=float)
    return mu1 + (mu2 - mu1) / (1.0 + I0 / inertial)


def gsh_mu_of_I(inertial, mu1, c2):
    """GSH's eq. gsh-mu written in I: ``mu = mu1 + c2 I^2``.

    With ``I^2 = gamma_dot^2 d^2 rho_p / P = 2 v_s^2 d^2 rho_p / P`` (simple shear),
    ``I_hat = e_p v_s^2 / P = (I/I0)^2`` exactly, ``I0^2 = 2 d^2 rho_p / e_p``, so
    ``mu = mu1 + (mu2 - mu1) (I/I0)^2``: from mu(I) data alone only ``c2 = (mu2 - mu1)/I0^2``
    is identified (mu2 and I0 are degenerate; a 3-parameter fit has a singular covariance).
    mu2 needs I_hat, i.e. e_p from the fits of P against v_s^2 (``gsh_mu_of_Ihat``). Exact at
    one density; across densities only if e_p does not depend on it."""
    return mu1 + c2 * np.asarray(inertial, dtype=float) ** 2


def gsh_mu_of_Ihat(I_hat, mu1, mu2):
    """eq. gsh-mu: ``mu = mu1 + (mu2 - mu1) I_hat``."""
    return mu1 + (mu2 - mu1) * np.asarray(I_hat, dtype=float)


def small_I_power(inertial, mu1, c, alpha):
    """``mu - mu1 = c I^alpha`` (GSH: alpha = 2, mu(I): alpha = 1)."""
    return mu1 + c * np.asarray(inertial, dtype=float) ** alpha


def power_law(x, c, n):
    """``c x^n`` (e.g. T_k = c v_s^n, GSH/Bagnold: n = 2)."""
    return c * np.asarray(x, dtype=float) ** n


def quadratic_offset(x, a0, a2):
    """``a0 + a2 x^2`` (eq. 27: P = P_c + e_p v_s^2, sigma_s = pi_c + e_s v_s^2)."""
    return a0 + a2 * np.asarray(x, dtype=float) ** 2


def haff(t, T0, tau, m):
    """Cooling after cessation: ``T0 / (1 + t/tau)^m`` (GSH eq. 3b-10 with pi_s = 0 and
    T_k ~ T_g^2: m = 2; Haff's law for a free granular gas: m = 2)."""
    return T0 / (1.0 + np.asarray(t, dtype=float) / tau) ** m


def inverse_log_compaction(n, phi_f, dphi, B, tau):
    """Knight et al., PRE 51, 3957 (1995): ``phi_f - dphi / (1 + B ln(1 + n / tau))``."""
    return phi_f - dphi / (1.0 + B * np.log1p(np.asarray(n, dtype=float) / tau))


def carnahan_starling_g0(phi):
    """Radial distribution at contact, ``(1 - phi/2) / (1 - phi)^3``."""
    phi = np.asarray(phi, dtype=float)
    return (1 - phi / 2) / (1 - phi) ** 3


def kinetic_theory_pressure(phi, T, rho_p, e):
    """``P = rho_p phi T [1 + 2 (1 + e) phi g0(phi)]`` with ``T`` the velocity variance per
    unit mass (m^2/s^2)."""
    phi = np.asarray(phi, dtype=float)
    return rho_p * phi * T * (1 + 2 * (1 + e) * phi * carnahan_starling_g0(phi))
