"""'DEM' tables made by gsh_model from a known material, with noise and the columns
comparisons/columns.py requires (the synthetic truth of tests/test_material_fit.py and
tests/test_predict.py). SI units; ``v`` is ``v_s = |v*_ij|`` (1/s), ``gamma_dot = sqrt(2) v``
in simple shear.

Every run is at ``RHO_REF`` unless its table is given another packing fraction (``phi`` of
:func:`transient_table` and :func:`cessation_table`; :func:`steady_table` takes one per
point), so that a test can place the transients, the cessation and the eq.-27 runs at
different densities."""

from __future__ import annotations

import contextlib
from unittest import mock

import numpy as np
import pandas as pd

import gsh_model
from comparisons import columns
from gsh_model import critical_state, protocols, simulate_homogeneous

RHO_P = 2500.0
RHO_REF = 1500.0   # phi 0.6: the transients' and the cessation's density (the fit's gauge)
PHI_REF = RHO_REF / RHO_P
P_OVER_B0 = 1e-6


def steady_row(m, phi: float, v: float, run_id: str, rel: float, rng) -> dict:
    """One steady-shear row at ``phi`` and ``v_s = v``: eq. 27 and T_k = b T_g^2/3, relative
    noise ``rel`` on P, sigma_s, mu and T_k (their errors ``rel`` of the value)."""
    rho = RHO_P * phi
    cs = critical_state(m, rho)
    P, S = cs.P(v), cs.sigma_s(v)
    vals = {"P": P, "sigma_s": S, "tau": S / np.sqrt(2), "mu": S / P / np.sqrt(2),
            "T_k": float(gsh_model.thermo.kinetic_temperature(m.b(rho), cs.T_g(v))),
            "I": np.sqrt(2) * v * 0.002 / np.sqrt(P / RHO_P), "phi": phi,
            "shear_rate_measured": np.sqrt(2) * v}
    row = {"run_id": run_id, "kind": "simple_shear", "phi_target": phi, "d": 0.002,
           "rho_p": RHO_P, "friction": 0.5, "restitution": 0.5}
    for k, x in vals.items():
        noisy = k in ("P", "sigma_s", "mu", "T_k")
        row[k] = x * (1 + rel * rng.normal()) if noisy else x
        row[f"{k}_err"] = rel * abs(x) if k != "phi" else 1e-4
    return row


def steady_table(m, points, rel: float = 0.003, seed: int = 0) -> pd.DataFrame:
    """A checked results table of ``points``: ``(run_id, phi, v)`` each."""
    rng = np.random.default_rng(seed)
    return columns.check(pd.DataFrame([steady_row(m, phi, v, rid, rel, rng)
                                       for rid, phi, v in points]))


def transient_table(m, run_id: str = "tr", d0_ratio: float = 0.3, noise: float = 0.01,
                    seed: int = 1, phi: float = PHI_REF) -> pd.DataFrame:
    """Shear from rest at v_s = 1/s and packing fraction ``phi`` (RHO_REF unless given), Delta
    starting at ``d0_ratio`` Delta_c, P and sigma_s with noise ``noise`` of their final
    values."""
    rho = RHO_P * phi
    cs = critical_state(m, rho)
    t_end = 8 / (m.lam1 * cs.f)
    res = simulate_homogeneous(m, protocols.shear_rate(1.0), t_end,
                               {"T_g": cs.f, "u_s": 0.0, "Delta": d0_ratio * cs.Delta_c,
                                "rho": rho}, rtol=1e-10, t_eval=np.linspace(0, t_end, 120))
    rng = np.random.default_rng(seed)
    return pd.DataFrame({"run_id": run_id, "phi": phi,
                         "shear_rate_measured": np.sqrt(2), "strain": np.sqrt(2) * res.t,
                         "P": res.P + noise * res.P[-1] * rng.normal(size=res.t.size),
                         "sigma_s": res.sigma_s
                         + noise * res.sigma_s[-1] * rng.normal(size=res.t.size),
                         "youngs_modulus": m.B0})


def cessation_table(m, run_id: str = "c", v_s0: float = 4.0, seed: int = 2,
                    phi: float = PHI_REF) -> pd.DataFrame:
    """The walls stop at steady shear at ``v_s0`` (packing fraction ``phi``, RHO_REF unless
    given): gsh_model integrates the cessation; T_k with 2 % log-normal noise."""
    rho = RHO_P * phi
    cs = critical_state(m, rho)
    t = np.r_[0.0, np.geomspace(1e-3, 30.0, 60)] / (m.R_T * cs.f * v_s0)
    res = simulate_homogeneous(m, protocols.cessation(), float(t[-1]),
                               {"T_g": cs.f * v_s0, "u_s": cs.u_c, "Delta": cs.Delta_c,
                                "rho": rho}, rtol=1e-10, t_eval=t)
    tk = gsh_model.thermo.kinetic_temperature(m.b(rho), res.T_g)
    rng = np.random.default_rng(seed)
    return pd.DataFrame({"run_id": run_id, "phi": phi,
                         "shear_rate_measured": np.sqrt(2) * v_s0, "t_s": res.t,
                         "T_k": tk * np.exp(0.02 * rng.normal(size=t.size))})


def tapping_table(m, run_id: str = "t", seed: int = 3, phi0: float = 0.54,
                  taps: int = 100) -> pd.DataFrame:
    """``taps`` taps at Gamma 2 compacting by GSH from ``phi0`` (dose 30 per tap), noise 2e-4.
    The default starts well below phi_lp and ends at phi_cp, so that the compaction fit
    resolves phi_lp (+-0.0015 in 6 of 6 seeds for the tests' material); 30 taps from 0.59
    (above phi_lp 0.585) gave phi_lp +-0.03 to 0.1, an interval reaching phi_bar < 0, which
    comparisons.material_params.resolved_density does not call determined."""
    n = np.arange(taps + 1.0)
    phi = gsh_model.compaction.packing_after_taps(n, m.rho_lp / RHO_P, m.rho_cp / RHO_P, phi0,
                                                  30.0, P_OVER_B0)
    phi = phi + np.random.default_rng(seed).normal(scale=2e-4, size=n.size)
    return pd.DataFrame({"run_id": run_id, "gamma": 2.0, "tap": n, "phi": phi,
                         "P_base": 2 * P_OVER_B0 * m.B0, "youngs_modulus": m.B0})


class NoPlots:
    """Stands in for ``comparisons.plots`` while a fit runs (the plots are tested in
    tests/test_plots.py): every plot function does nothing."""

    def __getattr__(self, name):
        return lambda *args, **kwargs: None


@contextlib.contextmanager
def no_plots():
    """No figure drawn while a fit runs: ``comparisons.plots`` by :class:`NoPlots` and the
    local-exponent figure of ``comparisons.exponent_report`` (1.5 s a fit; the plots are tested
    in tests/test_plots.py)."""
    from comparisons import exponent_report, report

    with mock.patch.object(report, "plots", NoPlots()), \
            mock.patch.object(exponent_report, "plot_local", lambda *a, **k: None):
        yield


def ar1_noise(rng: np.random.Generator, n: int, r: float = 0.8) -> np.ndarray:
    """Unit-variance AR(1) noise of lag-1 correlation ``r`` (correlation time (1 + r)/(1 - r)
    snapshots): DEM snapshot noise is correlated along the strain, white noise is not."""
    e = np.empty(n)
    e[0] = rng.normal()
    for i in range(1, n):
        e[i] = r * e[i - 1] + np.sqrt(1.0 - r * r) * rng.normal()
    return e
