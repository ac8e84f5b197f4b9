"""The stationary (critical) state and the rheology it implies (eqs. allProp, cs, TgVs, 27,
gsh-mu).

In steady simple shear at constant density: ``T_g = f v_s``, ``u_s = u_c = 1/(lam f)``,
``Delta = Delta_c``; the critical stresses ``P_c = P_Delta(Delta_c, u_c)`` and
``pi_c = 2 A sqrt(Delta_c) u_c`` are rate-independent. With the fluid pressure and the viscous
stress (eq. 27)::

    P = P_c + e_p v_s^2,          e_p = g_p f^2 = -(f^2 rho^2 / 2) db/drho
    sigma_s = pi_c + e_s v_s^2,   e_s = eta1 f

(the viscous stress ``eta1 T_g v*_ij`` has norm ``eta1 f v_s^2`` and is parallel to ``pi*``).
The paper writes ``e_p = f^2 rho^2 (db/drho) / 2`` without the sign; ``db/drho < 0``.
Then ``mu = sigma_s / P = mu1 + (mu2 - mu1) I_hat`` with ``mu1 = pi_c/P_c``,
``mu2 = e_s/e_p`` and ``I_hat = e_p v_s^2 / P`` (eq. gsh-mu). ``mu`` here is the paper's
``sigma_s / P``; the mu(I) literature's ``tau / P`` is ``mu / sqrt(2)`` for simple shear.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .material import Material
from .thermo import pressure_delta, shear_stress_delta


@dataclass(frozen=True)
class CriticalState:
    rho: float
    f: float
    u_c: float
    Delta_c: float
    P_c: float
    pi_c: float
    e_p: float
    e_s: float
    sigma_alpha: float = 0.0  # dilatancy stress alpha1 P_c u_c (dilatancy_stress=True only)

    @property
    def sigma_c(self) -> float:
        """Rate-independent part of the Cauchy shear stress: ``pi_c + sigma_alpha``."""
        return self.pi_c + self.sigma_alpha

    @property
    def mu1(self) -> float:
        """``sigma_c / P_c`` (``pi_c / P_c`` in the paper's minimal model)."""
        return self.sigma_c / self.P_c

    @property
    def mu2(self) -> float:
        return self.e_s / self.e_p

    def P(self, v_s):
        """Steady pressure at shear rate ``v_s = |v*_ij|`` (eq. 27)."""
        return steady_pressure(v_s, self.P_c, self.e_p)

    def sigma_s(self, v_s):
        """Steady ``sigma_s = |sigma*_ij|`` at ``v_s`` (eq. 27)."""
        return steady_shear_stress(v_s, self.sigma_c, self.e_s)

    def T_g(self, v_s):
        """Steady granular temperature ``f v_s`` (eq. TgVs), 1/s."""
        return steady_T_g(v_s, self.f)

    def I_hat(self, v_s):
        """``I_hat = e_p v_s^2 / P`` (eq. gsh-mu)."""
        return self.e_p * v_s**2 / self.P(v_s)

    def mu(self, v_s):
        """``sigma_s / P = mu1 + (mu2 - mu1) I_hat`` (eq. gsh-mu)."""
        return mu_of_I_hat(self.I_hat(v_s), self.mu1, self.mu2)


def steady_pressure(v_s, P_c, e_p):
    """eq. 27: ``P = P_c + e_p v_s^2`` (Pa; ``v_s = |v*_ij|`` in 1/s; floats or arrays)."""
    return P_c + e_p * v_s**2


def steady_shear_stress(v_s, sigma_c, e_s):
    """eq. 27: ``sigma_s = sigma_c + e_s v_s^2`` (``sigma_c = pi_c`` in the minimal model)."""
    return sigma_c + e_s * v_s**2


def steady_T_g(v_s, f):
    """eq. TgVs: ``T_g = f v_s`` in steady uniform shear."""
    return f * v_s


def mu_of_I_hat(I_hat, mu1, mu2):
    """eq. gsh-mu: ``sigma_s / P = mu1 + (mu2 - mu1) I_hat``, ``I_hat = e_p v_s^2 / P``.

    Written in the inertial number ``I = gamma_dot d / sqrt(P / rho_p)`` of simple shear
    (``gamma_dot = sqrt(2) v_s``), ``I_hat = (I / I0)^2`` exactly, ``I0^2 = 2 d^2 rho_p / e_p``
    (:func:`I0_of_e_p`); the fits of ``mu`` against ``I`` use this.

    >>> mu_of_I_hat(0.5, 0.5, 0.9)
    0.7
    """
    return mu1 + (mu2 - mu1) * I_hat


def mu1_of_strain_ratio(r, B_over_A):
    """``mu1 = pi_c / P_c`` of the minimal model as a function of ``r = u_c / Delta_c``:
    with eq. 2b-2b, ``pi_c / P_c = 2 r / k / (1 + r^2 / (2 k))``, ``k = B/A``; it rises to
    ``sqrt(2/k)`` at ``r = sqrt(2 k)``, the edge of the convex region (eq. 2b-3).

    >>> round(mu1_of_strain_ratio(strain_ratio_of_mu1(0.55, 5 / 3), 5 / 3), 12)
    0.55
    """
    return 2.0 * r / B_over_A / (1.0 + r * r / (2.0 * B_over_A))


def convex_strain_ratio_limit(B_over_A):
    """The largest ``u_s / Delta`` of the convex region (eq. 2b-3), ``sqrt(2 B/A)``, where
    :func:`mu1_of_strain_ratio` peaks.

    >>> round(convex_strain_ratio_limit(2.0), 12)
    2.0
    """
    return math.sqrt(2.0 * B_over_A)


def steady_T_k_coefficient(eta1, R_T, rho):
    """``c_T`` of the steady ``T_k = c_T v_s^2``: ``T_g = f v_s`` (eq. TgVs) with
    ``f^2 = eta1 / (R_T b rho)`` (eq. ath-f) and ``T_k = b T_g^2 / 3``
    (:func:`gsh_model.thermo.kinetic_temperature`), so ``c_T = b f^2 / 3 = eta1 / (3 R_T rho)``:
    ``b`` drops out.

    >>> round(steady_T_k_coefficient(0.3, 2.0, 1500.0) * 1e5, 9)
    3.333333333
    """
    return eta1 / (3.0 * R_T * rho)


def strain_ratio_of_mu1(mu1, B_over_A):
    """The inverse of :func:`mu1_of_strain_ratio` on the convex branch
    (``r <= sqrt(2 B/A)``): ``r = (2 - sqrt(4 - 2 k mu1^2)) / mu1``; ``mu1`` must lie in
    ``(0, sqrt(2 A/B)]``."""
    k = B_over_A
    if not 0 < mu1 <= math.sqrt(2.0 / k):
        raise ValueError(f"mu1 = {mu1:g} outside (0, sqrt(2 A/B) = {math.sqrt(2.0 / k):.4g}]: "
                         "no convex critical state has it")
    return (2.0 - math.sqrt(max(4.0 - 2.0 * k * mu1 * mu1, 0.0))) / mu1


def I0_of_e_p(e_p, d, rho_p):
    """The inertial number at which ``I_hat = 1``: ``I0 = d sqrt(2 rho_p / e_p)`` (``d`` the
    grain diameter in m, ``rho_p`` the grain density in kg/m^3, ``e_p`` in Pa s^2)."""
    return d * np.sqrt(2.0 * rho_p / np.asarray(e_p, dtype=float))


def critical_state(material: Material, rho: float) -> CriticalState:
    """The rate-independent critical state at density ``rho`` and its rate coefficients.

    >>> cs = critical_state(Material.default(), 1500.0)
    >>> round(cs.mu1, 3), round(cs.Delta_c, 6)
    (0.553, 0.0001)
    """
    f = material.f(rho)
    u_c = material.u_c(rho)
    d_c = material.Delta_crit(rho)
    p_c = pressure_delta(material, d_c, u_c, rho)
    s_a = material.coeff("alpha1", rho) * p_c * u_c if material.dilatancy_stress else 0.0
    return CriticalState(rho=rho, f=f, u_c=u_c, Delta_c=d_c, P_c=p_c,
                         pi_c=shear_stress_delta(material, d_c, u_c, rho),
                         e_p=material.g_p(rho) * f * f, e_s=material.coeff("eta1", rho) * f,
                         sigma_alpha=s_a)


def simple_shear_rate(v_s: float) -> float:
    """The shear rate ``gamma_dot`` of simple shear with ``v_s = |v*_ij|``: ``sqrt(2) v_s``."""
    return math.sqrt(2.0) * v_s
