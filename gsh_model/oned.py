"""One-dimensional GSH at a given shear stress: T_g diffusion, shear bands, solid-liquid
boundary (eqs. sta2, nsb2, cr1, cr2).

Along one coordinate x (the gradient direction) the shear stress is uniform. With the elastic
strain at its stationary value for the local ``r(x) = pi_s / pi_c(x)``, eq. Tg1 with
``f v_s = T_g sqrt(r)`` gives::

    dT_g/dt = R_T T_g [xi_T^2 d^2T_g/dx^2 - (1 - r) T_g] + R_T T_e^2

(The paper's eq. sta2 prints ``+ xi_T^2 nabla^2 T_g`` on the left-hand side; derived from
Tg1 the diffusion term enters with the sign above, the one that makes T_g diffuse.)

Steady states: for ``r < 1`` (solid), ``T_g = T_0 exp(-x / xi_cr)`` with
``xi_cr^2 = xi_T^2 / (1 - r)`` (cr1, cr2). For ``r > 1`` a band with ``T_g = 0`` at its edges:
``T_g = T_0 sin(x / xi_sb)``, ``xi_sb^2 = xi_T^2 / (r - 1)``, of width ``pi xi_sb``. (The paper
writes ``sin(pi x / xi_sb)`` on ``0 < x < xi_sb``, which does not solve its own
``nabla^2 T_g = -T_g / xi_sb^2``; its ``v_s^0 = Delta v / (2 xi_sb)`` agrees with the form used
here.) The shear rate is ``v_s = T_g sqrt(r) / f``.

Transients are integrated by the method of lines (second-order finite differences on a
uniform grid, stiff BDF with an analytic sparse Jacobian); steady states by
``scipy.integrate.solve_bvp``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from scipy.integrate import solve_bvp, solve_ivp


@dataclass
class OneDResult:
    x: np.ndarray
    t: np.ndarray
    T_g: np.ndarray  # (n_t, n_x)
    status: str
    message: str
    success: bool
    n_rhs: int
    n_jac: int


def shear_band_length(xi_T: float, r: float) -> float:
    """``xi_sb = xi_T / sqrt(r - 1)`` for ``r = pi_s/pi_c > 1``; the band is ``pi xi_sb`` wide."""
    if r <= 1:
        raise ValueError(f"a shear band needs pi_s/pi_c > 1, got {r!r}")
    return xi_T / np.sqrt(r - 1.0)


def solid_decay_length(xi_T: float, r: float) -> float:
    """``xi_cr = xi_T / sqrt(1 - r)`` for ``r = pi_s/pi_c < 1`` (eq. cr1)."""
    if r >= 1:
        raise ValueError(f"a quiescent solid needs pi_s/pi_c < 1, got {r!r}")
    return xi_T / np.sqrt(1.0 - r)


def simulate_1d(x: np.ndarray, T0: np.ndarray, r, xi_T: float, R_T: float, t_end: float,
                left=("dirichlet", 0.0), right=("dirichlet", 0.0), T_e: float = 0.0,
                effects=None, rtol: float = 1e-8, atol: float | None = None,
                t_eval=None, method: str = "BDF") -> OneDResult:
    """Integrate the 1-D T_g equation on the uniform grid ``x`` (boundary nodes included).

    ``r`` is ``pi_s/pi_c`` (scalar or per node). Boundaries: ``("dirichlet", value)`` or
    ``("neumann", 0.0)`` (no flux). With ``effects`` lacking 'diffusion' the xi_T term is not
    assembled; lacking 'agitation' neither is T_e.
    """
    from .effects import resolve

    eff = resolve(effects)
    x = np.asarray(x, dtype=float)
    h = x[1] - x[0]
    if not np.allclose(np.diff(x), h, rtol=1e-9, atol=0):
        raise ValueError("x must be a uniform grid")
    n = len(x)
    r = np.broadcast_to(np.asarray(r, dtype=float), (n,)).copy()
    diff = "diffusion" in eff
    te2 = T_e**2 if "agitation" in eff else 0.0
    D = R_T * xi_T**2 / h**2
    counts = {"rhs": 0, "jac": 0}

    def full(Ti: np.ndarray) -> np.ndarray:
        """Interior unknowns -> all nodes (boundary values filled in)."""
        T = np.empty(n)
        T[1:-1] = Ti
        T[0] = left[1] if left[0] == "dirichlet" else Ti[0]
        T[-1] = right[1] if right[0] == "dirichlet" else Ti[-1]
        return T

    def rhs(t, Ti):
        counts["rhs"] += 1
        T = full(Ti)
        out = -R_T * (1.0 - r[1:-1]) * Ti * Ti + R_T * te2
        if diff:
            out += D * Ti * (T[2:] - 2.0 * T[1:-1] + T[:-2])
        return out

    def jac(t, Ti):
        counts["jac"] += 1
        T = full(Ti)
        m = len(Ti)
        main = -2.0 * R_T * (1.0 - r[1:-1]) * Ti
        lower = np.zeros(m - 1)
        upper = np.zeros(m - 1)
        if diff:
            lap = T[2:] - 2.0 * T[1:-1] + T[:-2]
            main = main + D * (lap - 2.0 * Ti)
            upper = D * Ti[:-1]
            lower = D * Ti[1:]
            if left[0] == "neumann":
                main[0] += D * Ti[0]
            if right[0] == "neumann":
                main[-1] += D * Ti[-1]
        return sp.diags([lower, main, upper], [-1, 0, 1], format="csc")

    y0 = np.asarray(T0, dtype=float)[1:-1]
    if atol is None:
        atol = rtol * 1e-6 * max(float(np.max(np.abs(T0))), 1e-300)
    sol = solve_ivp(rhs, (0.0, t_end), y0, method=method, jac=jac, rtol=rtol, atol=atol,
                    t_eval=t_eval)
    T = np.array([full(sol.y[:, k]) for k in range(sol.y.shape[1])])
    return OneDResult(x, sol.t, T, "finished" if sol.success else "failed", sol.message,
                      bool(sol.success), counts["rhs"], counts["jac"])


def steady_profile(L: float, r: float, xi_T: float, T_left: float, T_right: float = 0.0,
                   n: int = 200, tol: float = 1e-10) -> tuple[np.ndarray, np.ndarray]:
    """Steady ``xi_T^2 T'' = (1 - r) T`` on ``[0, L]`` with Dirichlet ends (solve_bvp)."""
    k2 = (1.0 - r) / xi_T**2

    def fun(x, y):
        return np.vstack([y[1], k2 * y[0]])

    def bc(ya, yb):
        return np.array([ya[0] - T_left, yb[0] - T_right])

    x = np.linspace(0.0, L, n)
    guess = np.vstack([T_left + (T_right - T_left) * x / L, np.full(n, (T_right - T_left) / L)])
    sol = solve_bvp(fun, bc, x, guess, tol=tol, max_nodes=1_000_000)
    if not sol.success:
        raise RuntimeError(f"solve_bvp failed: {sol.message}")
    xs = np.linspace(0.0, L, 4 * n)
    return xs, sol.sol(xs)[0]
