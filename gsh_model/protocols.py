"""Loading protocols for homogeneous (0-D) GSH.

A protocol prescribes either the velocity gradient ``grad_v(t)`` (``grad_v[i, j] =
dv_j/dx_i``, the paper's ``nabla_i v_j``) or the shear stress, optionally an external
agitation ``T_e(t)`` (1/s), and either constant density (the default; a velocity gradient
with a trace then changes rho by continuity) or constant pressure ``P`` (the volumetric rate
is then whatever keeps ``P_Delta + P_T = P``).

Simple shear along x with gradient along y has ``nabla_y v_x = gamma_dot``; its
``v_s = |v*_ij| = gamma_dot / sqrt(2)``, so ``shear_rate(v_s)`` uses ``gamma_dot = sqrt(2)
v_s``.

>>> p = shear_rate(2.0)
>>> bool(p.grad_v(0.0)[1, 0] == 2.0 * 2 ** 0.5)
True
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

Scalar = float | Callable[[float], float]


def _fn(x: Scalar | None) -> Callable[[float], float] | None:
    if x is None:
        return None
    if callable(x):
        return x
    value = float(x)
    return lambda t: value


def _simple_shear(gamma_dot: float) -> np.ndarray:
    g = np.zeros((3, 3))
    g[1, 0] = gamma_dot
    return g


@dataclass(frozen=True)
class Protocol:
    name: str
    grad_v: Callable[[float], np.ndarray] | None = None
    pi_s: float | None = None  # stress-controlled (sta2) when set
    T_e: Callable[[float], float] | None = None
    pressure: float | None = None

    @property
    def stress_controlled(self) -> bool:
        return self.pi_s is not None


def velocity_gradient(func: Callable[[float], np.ndarray], *, pressure: float | None = None,
                      T_e: Scalar | None = None, name: str = "velocity_gradient") -> Protocol:
    """Any prescribed velocity gradient ``func(t) -> 3x3``."""
    return Protocol(name, grad_v=func, T_e=_fn(T_e), pressure=pressure)


def shear_rate(v_s: float, *, pressure: float | None = None, T_e: Scalar | None = None
               ) -> Protocol:
    """Steady simple shear at ``v_s = |v*_ij|`` (gamma_dot = sqrt(2) v_s)."""
    g = _simple_shear(math.sqrt(2.0) * v_s)
    return Protocol("shear_rate", grad_v=lambda t: g, T_e=_fn(T_e), pressure=pressure)


def cessation(*, pressure: float | None = None, T_e: Scalar | None = None) -> Protocol:
    """No deformation: T_g and the stresses relax (shear cessation)."""
    g = np.zeros((3, 3))
    return Protocol("cessation", grad_v=lambda t: g, T_e=_fn(T_e), pressure=pressure)


def cyclic(amplitude: float, period: float, *, pressure: float | None = None,
           T_e: Scalar | None = None) -> Protocol:
    """Cyclic simple shear: the strain ``eps_s(t) = amplitude sin(2 pi t / period)``
    (``eps_s = integral of v*_xy sqrt(2)``), i.e. ``v_s(t) = amplitude (2 pi/period)
    cos(2 pi t/period)`` with sign."""
    omega = 2 * math.pi / period

    def grad(t: float) -> np.ndarray:
        return _simple_shear(math.sqrt(2.0) * amplitude * omega * math.cos(omega * t))

    return Protocol("cyclic", grad_v=grad, T_e=_fn(T_e), pressure=pressure)


def triaxial(rate: float, *, pressure: float | None = None, T_e: Scalar | None = None
             ) -> Protocol:
    """Isochoric triaxial (pure-shear) compression along z at axial strain rate ``rate``:
    ``v = rate diag(1/2, 1/2, -1)`` (irrotational)."""
    g = np.diag([0.5 * rate, 0.5 * rate, -rate])
    return Protocol("triaxial", grad_v=lambda t: g, T_e=_fn(T_e), pressure=pressure)


def shear_stress(pi_s: float, *, pressure: float | None = None, T_e: Scalar | None = None
                 ) -> Protocol:
    """Constant shear stress (eq. sta2): the elastic strain is held at the values that carry
    ``pi_s`` on the stationary manifold, ``u_s = u_c sqrt(pi_s/pi_c)``,
    ``Delta = Delta_c pi_s/pi_c``; T_g relaxes (or runs away for pi_s > pi_c) and the shear
    rate follows as ``v_s = lam T_g u_s = T_g sqrt(pi_s/pi_c) / f``."""
    if pi_s < 0:
        raise ValueError(f"pi_s = {pi_s!r} must be >= 0")
    if pressure is not None:
        raise ValueError("shear_stress is implemented at constant density only (eq. sta2 holds "
                         "the elastic strain and the density)")
    return Protocol("shear_stress", pi_s=float(pi_s), T_e=_fn(T_e), pressure=pressure)


def agitation(T_e: Scalar, *, pressure: float | None = None) -> Protocol:
    """External agitation ``T_e(t)`` without shear (tapping, sound; eqs. TE, gc5, DRelax)."""
    g = np.zeros((3, 3))
    return Protocol("agitation", grad_v=lambda t: g, T_e=_fn(T_e), pressure=pressure)
