"""Homogeneous (0-D) GSH dynamics: eqs. Tg1, eqU2, eqD2 and continuity.

State ``y = [T_g, u*_xx, u*_yy, u*_zz, u*_xy, u*_xz, u*_yz, Delta, rho, eps_s]`` (the traceless
elastic strain in Voigt order; ``eps_s = integral of v_s dt``, the accumulated shear strain)::

    dT_g/dt  = -R_T [T_g^2 - f^2 v_s^2 - T_e^2]                       (Tg1, uniform)
    du*/dt   = v* - lam T_g u*  [- (Omega u* - u* Omega)]              (eqU2 [+ Jaumann])
    dDelta/dt = -v_ll + alpha1 u*:v* - lam1 T_g Delta                   (eqD2, Delta >= 0)
    drho/dt  = -rho v_ll                                                (continuity)

``Omega_ik = (nabla_i v_k - nabla_k v_i)/2``. ``Delta >= 0`` is kept as a complementarity
condition: at ``Delta = 0`` a dilating (or unloading) rate does not drive Delta negative, the
grains simply lose contact (e.g. on the reversible compaction branch when T_e is raised).
Under constant pressure the volumetric rate ``v_ll`` is the one that keeps
``P = P_Delta + P_T`` constant (obtained by differentiating the constraint, so it is exact up
to the integration error). Under a prescribed shear stress the
model is the paper's eq. sta2: the elastic strain is held at the stationary values that carry
``pi_s`` and only T_g (and the strain eps_s) evolve, with ``v_s = lam T_g u_s``, i.e.
``f v_s = T_g sqrt(pi_s/pi_c)``. (Solving instead for the v_s that keeps pi_s constant while
u_s and Delta move was tried: the constant-stress state is then unstable along the line
pi_s = const, at the elastic rate lam T_g, and the integration stalls.) The stress-controlled
protocol is implemented at constant density only.

The right-hand side is assembled from the enabled effects only (see ``effects``). The
integration is stiff (``Radau``/``BDF``/``LSODA``) with an analytic Jacobian for constant
coefficients (a finite-difference column only for rho); events stop a run that leaves the
model's domain with a named status instead of producing NaN.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy.integrate import solve_ivp

from .critical import critical_state
from .effects import resolve
from .material import DomainError, Material
from .protocols import Protocol

VOIGT = [(0, 0), (1, 1), (2, 2), (0, 1), (0, 2), (1, 2)]
W6 = np.array([1.0, 1.0, 1.0, 2.0, 2.0, 2.0])  # weights of the double contraction in Voigt
IT, IU, ID, IR, IE = 0, slice(1, 7), 7, 8, 9
NY = 10
RUNAWAY_FACTOR = 1e8
STRAIN_FLOOR = 1e-15  # strains below this are zero for the domain events


def to6(m: np.ndarray) -> np.ndarray:
    return np.array([m[i, j] for i, j in VOIGT])


def to33(v: np.ndarray) -> np.ndarray:
    m = np.empty((3, 3))
    for k, (i, j) in enumerate(VOIGT):
        m[i, j] = m[j, i] = v[k]
    return m


def dot6(a: np.ndarray, b: np.ndarray) -> float:
    """``a_ij b_ij`` of two symmetric tensors in Voigt form."""
    return float(np.sum(W6 * a * b))


def _commutator_matrix(omega: np.ndarray) -> np.ndarray:
    """6x6 matrix of the linear map ``u -> Omega u - u Omega`` on symmetric tensors."""
    mat = np.zeros((6, 6))
    for k in range(6):
        e = np.zeros(6)
        e[k] = 1.0
        u = to33(e)
        mat[:, k] = to6(omega @ u - u @ omega)
    return mat


@dataclass
class HomogeneousResult:
    """Time series of a homogeneous run (SI; stresses positive in compression)."""

    t: np.ndarray
    T_g: np.ndarray
    u_star: np.ndarray  # (n, 3, 3)
    Delta: np.ndarray
    rho: np.ndarray
    eps_s: np.ndarray
    v_s: np.ndarray
    P: np.ndarray
    P_Delta: np.ndarray
    P_T: np.ndarray
    sigma: np.ndarray  # (n, 3, 3) Cauchy stress
    sigma_s: np.ndarray
    pi_s: np.ndarray
    entropy_production: np.ndarray
    status: str
    message: str
    success: bool
    n_rhs: int
    n_jac: int
    effects: frozenset[str]
    extra: dict[str, Any] = field(default_factory=dict)

    @property
    def u_s(self) -> np.ndarray:
        return np.sqrt(np.sum(self.u_star**2, axis=(1, 2)))


class HomogeneousModel:
    """Right-hand side, Jacobian and diagnostics for one material, protocol and effect set."""

    def __init__(self, material: Material, protocol: Protocol, effects=None):
        self.m = material
        self.p = protocol
        self.eff = resolve(effects)
        self.n_rhs = 0
        self.n_jac = 0
        self._direction: np.ndarray | None = None

    # -- coefficients and kinematics ------------------------------------------------------
    def coeffs(self, rho: float) -> tuple[float, float, float, float, float, float]:
        m = self.m
        return (m.coeff("lam", rho), m.coeff("lam1", rho), m.coeff("alpha1", rho),
                m.coeff("R_T", rho), m.coeff("eta1", rho), m.f(rho))

    def T_e(self, t: float) -> float:
        if "agitation" not in self.eff or self.p.T_e is None:
            return 0.0
        return float(self.p.T_e(t))

    def kinematics(self, t: float) -> tuple[np.ndarray, float, np.ndarray]:
        """``(v*, v_ll, Omega)`` of the prescribed velocity gradient."""
        g = np.asarray(self.p.grad_v(t), dtype=float)
        v = 0.5 * (g + g.T)
        trace = float(np.trace(v))
        vstar = v - trace / 3.0 * np.eye(3)
        return to6(vstar), trace, 0.5 * (g - g.T)

    # -- pressure and its derivatives --------------------------------------------------------
    def pressure_parts(self, T: float, u6: np.ndarray, delta: float, rho: float):
        """P and its partial derivatives (dT, du*_Voigt-gradient, dDelta, drho)."""
        m = self.m
        P = 0.0
        dT = dD = dR = 0.0
        du = np.zeros(6)
        if "elasticity" in self.eff and delta > 0:
            B, A, dB = m.B(rho), m.A(rho), m.dB_drho(rho)
            us2 = dot6(u6, u6)
            sq = math.sqrt(delta)
            pd = B * delta * sq + A * us2 / (2 * sq)
            P += pd
            dD += 1.5 * B * sq - A * us2 / (4 * delta * sq)
            du += W6 * A * u6 / sq
            dR += dB / B * pd
        if "seismic_pressure" in self.eff:
            gp = m.g_p(rho)
            P += gp * T * T
            dT += 2 * gp * T
            dR += m.dg_p_drho(rho) * T * T
        return P, dT, du, dD, dR

    # -- right-hand side ----------------------------------------------------------------------
    def rates(self, t: float, y: np.ndarray) -> tuple[np.ndarray, float, float]:
        """``(vstar6, v_ll, v_s)`` actually applied at state ``y``."""
        if self.p.stress_controlled:
            return self._stress_rates(t, y)
        vstar6, v_ll, _ = self.kinematics(t)
        if self.p.pressure is not None and "density_variation" in self.eff:
            v_ll = self._pressure_rate(t, y, vstar6)
        elif "density_variation" not in self.eff:
            v_ll = 0.0
        return vstar6, v_ll, math.sqrt(dot6(vstar6, vstar6))

    def _pressure_rate(self, t, y, vstar6) -> float:
        """``v_ll`` keeping dP/dt = 0 (derivative of the pressure constraint)."""
        T, u6, delta, rho = y[IT], y[IU], y[ID], y[IR]
        _, pT, pu, pD, pR = self.pressure_parts(T, u6, delta, rho)
        d = self._rhs_at(t, y, vstar6, 0.0)  # rates without the volumetric part
        denom = pD + rho * pR
        if denom <= 0:
            raise DomainError("the pressure constraint cannot be held (dP/dv_ll = 0)")
        return (pT * d[IT] + float(np.dot(pu, d[IU])) + pD * d[ID]) / denom

    def _stress_rates(self, t, y):
        """Eq. sta2: the elastic strain is held (on the stationary manifold it carries pi_s),
        so du_s = 0 gives the shear rate ``v_s = lam T_g u_s`` along the direction of u*."""
        T, u6, rho = y[IT], y[IU], y[IR]
        us = math.sqrt(dot6(u6, u6))
        if self._direction is None:
            self._direction = u6 / us
        v_s = self.coeffs(rho)[0] * T * us
        return v_s * self._direction, 0.0, v_s

    def _dT(self, T, v_s, R_T, f, t):
        te = self.T_e(t)
        return -R_T * (T * T - f * f * v_s * v_s - te * te)

    def _rhs_at(self, t, y, vstar6, v_ll) -> np.ndarray:
        T, u6, delta, rho = y[IT], y[IU], y[ID], y[IR]
        lam, lam1, alpha1, R_T, _, f = self.coeffs(rho)
        v_s = math.sqrt(dot6(vstar6, vstar6))
        dy = np.zeros(NY)
        dy[IT] = self._dT(T, v_s, R_T, f, t)
        if self.p.stress_controlled:  # eq. sta2: the elastic strain is held
            # -R_T T^2 (1 - (lam f u_s)^2) + R_T T_e^2, written without the cancellation of
            # T^2 - f^2 v_s^2 (pi_s/pi_c = (lam f u_s)^2 may be 1 - 1e-9)
            te = self.T_e(t)
            x = (lam * f) ** 2 * dot6(u6, u6)
            dy[IT] = -R_T * (T * T * (1.0 - x) - te * te)
            dy[IE] = v_s
            return dy
        du = vstar6 - lam * T * u6
        if "objective" in self.eff:
            _, _, omega = self.kinematics(t)
            uu = to33(u6)
            du = du - to6(omega @ uu - uu @ omega)
        dy[IU] = du
        dD = -v_ll - lam1 * T * delta
        if "dilatancy" in self.eff:
            dD += alpha1 * dot6(u6, vstar6)
        if delta <= 0.0 and dD < 0.0:
            dD = 0.0  # grains out of contact carry no elastic strain: Delta >= 0
        dy[ID] = dD
        if "density_variation" in self.eff:
            dy[IR] = -rho * v_ll
        dy[IE] = v_s
        return dy

    def rhs(self, t: float, y: np.ndarray) -> np.ndarray:
        """Pure right-hand side ``dy/dt = rhs(t, y)``."""
        self.n_rhs += 1
        vstar6, v_ll, _ = self.rates(t, y)
        return self._rhs_at(t, y, vstar6, v_ll)

    def jac(self, t: float, y: np.ndarray) -> np.ndarray:
        """Analytic Jacobian for prescribed kinematics or stress at constant coefficients; a
        finite-difference column for rho (f and B depend on it)."""
        self.n_jac += 1
        T, u6, delta, rho = y[IT], y[IU], y[ID], y[IR]
        lam, lam1, alpha1, R_T, _, f = self.coeffs(rho)
        if self.p.stress_controlled:  # only T_g and eps_s move (eq. sta2)
            J = np.zeros((NY, NY))
            us2 = dot6(u6, u6)
            J[IT, IT] = -2.0 * R_T * T * (1.0 - (lam * f) ** 2 * us2)
            J[IE, IT] = lam * math.sqrt(us2)
            return J
        vstar6, v_ll, _ = self.kinematics(t)
        if "density_variation" not in self.eff:
            v_ll = 0.0
        J = np.zeros((NY, NY))
        J[IT, IT] = -2.0 * R_T * T
        J[IU, IT] = -lam * u6
        Juu = -lam * T * np.eye(6)
        if "objective" in self.eff:
            _, _, omega = self.kinematics(t)
            Juu -= _commutator_matrix(omega)
        J[IU, IU] = Juu
        J[ID, IT] = -lam1 * delta
        if "dilatancy" in self.eff:
            J[ID, IU] = alpha1 * W6 * vstar6
        J[ID, ID] = -lam1 * T
        if "density_variation" in self.eff:
            J[IR, IR] = -v_ll
        # rho column by central difference (coefficients depend on rho)
        h = 1e-7 * rho
        yp, ym = y.copy(), y.copy()
        yp[IR] += h
        ym[IR] -= h
        J[:, IR] = (self._rhs_at(t, yp, vstar6, v_ll) - self._rhs_at(t, ym, vstar6, v_ll)) / (2 * h)
        return J

    def fd_jac(self, t: float, y: np.ndarray, scale: np.ndarray) -> np.ndarray:
        """Central-difference Jacobian with steps set by the state's scales (used under stress
        or pressure control, where v_s or v_ll are implicit functions of the state)."""
        self.n_jac += 1
        J = np.empty((NY, NY))
        # strain steps follow the current strains: near Delta -> 0 a step in u* larger than
        # Delta would probe the non-convex region (u_s/Delta above sqrt(2B/A))
        local = scale.copy()
        strain = max(abs(y[ID]), math.sqrt(abs(dot6(y[IU], y[IU]))))
        local[IU] = local[ID] = max(1e-3 * strain, 1e-12 * scale[ID])
        for k in range(NY):
            h = 1e-7 * max(abs(y[k]), local[k])
            yp, ym = y.copy(), y.copy()
            yp[k] += h
            ym[k] -= h
            J[:, k] = (self.rhs(t, yp) - self.rhs(t, ym)) / (2 * h)
        return J

    # -- diagnostics ----------------------------------------------------------------------------
    def observe(self, t: float, y: np.ndarray) -> dict[str, Any]:
        T, u6, delta, rho = y[IT], y[IU], y[ID], y[IR]
        m = self.m
        lam, lam1, alpha1, R_T, eta1, f = self.coeffs(rho)
        vstar6, _, v_s = self.rates(t, y)
        us = math.sqrt(max(dot6(u6, u6), 0.0))
        dpos = max(delta, 0.0)
        sq = math.sqrt(dpos)
        B, A = m.B(rho), m.A(rho)
        p_delta = 0.0
        pistar = np.zeros((3, 3))
        if "elasticity" in self.eff and dpos > 0:
            p_delta = sq * (B * dpos + A * us * us / (2 * dpos))
            pistar = -2.0 * A * sq * to33(u6)
        p_t = m.g_p(rho) * T * T if "seismic_pressure" in self.eff else 0.0
        sigma = (p_delta + p_t) * np.eye(3) + pistar
        if "viscous" in self.eff:
            sigma = sigma - eta1 * T * to33(vstar6)
        dev = sigma - np.trace(sigma) / 3.0 * np.eye(3)
        # dissipation (energy per volume and time taken from the elastic and kinetic energy
        # into granular heat): each term a square times positive coefficients
        ent = 2.0 * A * sq * lam * T * us * us + p_delta * lam1 * T * dpos \
            + (eta1 * T * v_s * v_s if "viscous" in self.eff else 0.0)
        return {"P": p_delta + p_t, "P_Delta": p_delta, "P_T": p_t, "sigma": sigma,
                "sigma_s": float(np.sqrt(np.sum(dev * dev))), "pi_s": 2.0 * A * sq * us,
                "v_s": v_s, "ent": ent}


def _initial_state(model: HomogeneousModel, initial: dict[str, Any]) -> np.ndarray:
    m, p = model.m, model.p
    y0 = np.zeros(NY)
    y0[IT] = float(initial.get("T_g", 0.0))
    rho = float(initial["rho"])
    m.check_rho(rho)
    y0[IR] = rho
    if "u_star" in initial:
        u = np.asarray(initial["u_star"], dtype=float)
        u = u - np.trace(u) / 3.0 * np.eye(3)
        y0[IU] = to6(u)
    else:  # u_s along the simple-shear direction (xy)
        y0[IU] = np.array([0, 0, 0, 1, 0, 0]) * float(initial.get("u_s", 0.0)) / math.sqrt(2)
    y0[ID] = float(initial.get("Delta", 0.0))
    if p.stress_controlled:
        cs = critical_state(m, rho)
        ratio = p.pi_s / cs.pi_c
        if ratio <= 0:
            raise ValueError("shear_stress needs pi_s > 0")
        y0[IU] = np.array([0, 0, 0, 1, 0, 0]) * cs.u_c * math.sqrt(ratio) / math.sqrt(2)
        y0[ID] = cs.Delta_c * ratio
    if y0[IT] < 0 or y0[ID] < 0:
        raise DomainError("initial T_g and Delta must be >= 0")
    return y0


def simulate_homogeneous(material: Material, protocol: Protocol, t_end: float,
                         initial: dict[str, Any], effects=None, rtol: float = 1e-8,
                         atol: float | None = None, method: str = "Radau",
                         t_eval: np.ndarray | None = None, jacobian: str = "analytic",
                         max_step: float = np.inf, first_step: float | None = None
                         ) -> HomogeneousResult:
    """Integrate homogeneous GSH from ``initial`` (``T_g``, ``u_s`` or ``u_star``, ``Delta``,
    ``rho``) for ``t_end`` seconds.

    ``jacobian``: ``"analytic"`` (kinematic protocols), ``"fd"`` (the solver's finite
    differences). ``atol`` defaults to ``rtol`` times a scale per component (T_g: 1e-12 of its
    initial or 1; strains: 1e-12). The run stops with a named ``status`` when the state leaves
    the model's domain: ``convexity_lost`` (u_s/Delta exceeds sqrt(2B/A), only if the start
    was convex), ``below_loose_packing`` (rho < rho_lp under constant pressure), ``runaway``
    (T_g grew by 1e8: pi_s > pi_c), ``contact_lost`` (Delta < 0), ``domain`` (rho left
    (rho_bar, rho_cp)). ``status == "finished"`` otherwise.
    """
    model = HomogeneousModel(material, protocol, effects)
    y0 = _initial_state(model, initial)
    # characteristic scales: strains by the largest of the initial and critical strains (an
    # absolute tolerance far below round-off of the non-zero components stalls the step size)
    cs0 = critical_state(material, y0[IR])
    strain = max(abs(y0[ID]), math.sqrt(dot6(y0[IU], y0[IU])), cs0.Delta_c, cs0.u_c)
    scale = np.full(NY, strain)
    scale[IT] = max(abs(y0[IT]), 1e-300)
    scale[IR] = y0[IR]
    if atol is None:
        atol_v = rtol * 1e-3 * scale
        atol_v[IT] = rtol * 1e-12 * max(abs(y0[IT]), 1.0)
    else:
        atol_v = atol
    a_over_b = math.sqrt(2.0 * material.B_over_A)

    events = []

    _, _, v_s0 = model.rates(0.0, y0)
    t_ref = max(y0[IT], material.f(y0[IR]) * v_s0, model.T_e(0.0), 1e-300)

    def ev_runaway(t, y):
        return RUNAWAY_FACTOR * t_ref - y[IT]

    ev_runaway.terminal = True
    events.append(("runaway", ev_runaway))

    def ev_contact(t, y):
        return y[ID] + STRAIN_FLOOR

    ev_contact.terminal = True
    ev_contact.direction = -1
    if not protocol.stress_controlled:
        events.append(("contact_lost", ev_contact))

    us0 = math.sqrt(dot6(y0[IU], y0[IU]))
    if y0[ID] > 0 and us0 <= a_over_b * y0[ID] and "elasticity" in model.eff:
        def ev_convex(t, y):
            return a_over_b * y[ID] - math.sqrt(dot6(y[IU], y[IU])) + STRAIN_FLOOR

        ev_convex.terminal = True
        ev_convex.direction = -1
        events.append(("convexity_lost", ev_convex))

    if protocol.pressure is not None:
        def ev_loose(t, y):
            return y[IR] - material.rho_lp

        ev_loose.terminal = True
        ev_loose.direction = -1
        events.append(("below_loose_packing", ev_loose))

    def ev_domain(t, y):
        return min(y[IR] - material.rho_bar, material.rho_cp - y[IR]) - 1e-9 * material.rho_cp

    ev_domain.terminal = True
    events.append(("domain", ev_domain))

    fun = model.rhs
    if jacobian == "analytic" and protocol.pressure is None:
        jac = model.jac
    elif jacobian == "analytic":
        fd_scale = scale.copy()

        def jac(t, y):
            return model.fd_jac(t, y, fd_scale)
    else:
        jac = None
    kwargs = {"rtol": rtol, "atol": atol_v, "max_step": max_step}
    if first_step is not None:
        kwargs["first_step"] = first_step
    if jac is not None and method in ("Radau", "BDF", "LSODA"):
        kwargs["jac"] = jac
    try:
        sol = solve_ivp(fun, (0.0, t_end), y0, method=method, t_eval=t_eval,
                        events=[e for _, e in events], dense_output=False, **kwargs)
    except DomainError as exc:
        return _failed(model, y0, str(exc))
    status = "finished" if sol.status == 0 else "failed"
    message = sol.message
    t_out, y_out = sol.t, sol.y
    if sol.status == 1:
        for (name, _), te, ye in zip(events, sol.t_events, sol.y_events, strict=True):
            if len(te):
                status, message = name, f"stopped at t = {te[0]:.6g} s: {name}"
                if not len(t_out) or t_out[-1] < te[0]:  # keep the state where it stopped
                    t_out = np.append(t_out, te[0])
                    y_out = np.hstack([y_out.reshape(NY, -1), ye[0][:, None]])
                break
    return _collect(model, t_out, y_out, status, message, sol.success and status == "finished")


def _failed(model, y0, message) -> HomogeneousResult:
    return _collect(model, np.array([0.0]), y0[:, None], "domain", message, False)


def _collect(model, t, y, status, message, success) -> HomogeneousResult:
    n = len(t)
    obs = [model.observe(t[k], y[:, k]) for k in range(n)]
    u_star = np.array([to33(y[IU, k]) for k in range(n)])
    return HomogeneousResult(
        t=np.asarray(t), T_g=y[IT].copy(), u_star=u_star, Delta=y[ID].copy(),
        rho=y[IR].copy(), eps_s=y[IE].copy(), v_s=np.array([o["v_s"] for o in obs]),
        P=np.array([o["P"] for o in obs]), P_Delta=np.array([o["P_Delta"] for o in obs]),
        P_T=np.array([o["P_T"] for o in obs]), sigma=np.array([o["sigma"] for o in obs]),
        sigma_s=np.array([o["sigma_s"] for o in obs]), pi_s=np.array([o["pi_s"] for o in obs]),
        entropy_production=np.array([o["ent"] for o in obs]), status=status, message=message,
        success=success, n_rhs=model.n_rhs, n_jac=model.n_jac, effects=model.eff,
        extra={"min_T_g": float(np.min(y[IT])), "min_Delta": float(np.min(y[ID])),
               "min_entropy_production": float(min(o["ent"] for o in obs))})
