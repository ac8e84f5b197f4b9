"""GSH accuracy against cost: error against the paper's closed forms vs solver tolerance and
grid resolution, with wall time and right-hand-side evaluations.

* eq. 3b-6 (approach to the critical state) vs rtol, analytic Jacobian and the solver's
  finite-difference Jacobian side by side; target: 1e-6 relative error with <= 2,000
  right-hand-side evaluations.
* eq. 3b-10 (T_g decay at constant shear stress over ten decades) vs rtol.
* shear band (eq. nsb2): stationarity drift vs number of cells, with wall time.
"""

from __future__ import annotations

import time

import numpy as np

from gsh_model import Material, critical_state, protocols, simulate_homogeneous
from gsh_model.oned import shear_band_length, simulate_1d

from .common import write_report

M = Material.default()
RHO = 1500.0


def _approach(rtol: float, jacobian: str):
    cs = critical_state(M, RHO)
    v_s = 10.0
    lam, lam1, f = M.lam, M.lam1, cs.f
    t_end = 8 / (lam1 * f * v_s)
    t = np.linspace(0, t_end, 60)
    t0 = time.perf_counter()
    res = simulate_homogeneous(M, protocols.shear_rate(v_s), t_end,
                               {"T_g": f * v_s, "u_s": 0.0, "Delta": 2e-4, "rho": RHO},
                               rtol=rtol, t_eval=t, jacobian=jacobian)
    wall = time.perf_counter() - t0
    eps = v_s * res.t
    u_s = cs.u_c * (1 - np.exp(-lam * f * eps))
    f1, f2 = lam1 / (lam - lam1), 2e-4 / cs.Delta_c - lam / (lam - lam1)
    delta = cs.Delta_c * (1 + f1 * np.exp(-lam * f * eps) + f2 * np.exp(-lam1 * f * eps))
    err = max(np.max(np.abs(res.u_s - u_s)) / cs.u_c,
              np.max(np.abs(res.Delta - delta)) / cs.Delta_c)
    return {"rtol": rtol, "jacobian": jacobian, "rel_error": float(err), "n_rhs": res.n_rhs,
            "n_jac": res.n_jac, "wall_s": wall}


def _creep(rtol: float):
    cs = critical_state(M, RHO)
    T0, ratio = 100.0, 0.5
    t = np.logspace(-3, 10, 40) / (M.R_T * T0)
    t0 = time.perf_counter()
    res = simulate_homogeneous(M, protocols.shear_stress(ratio * cs.pi_c), t[-1],
                               {"T_g": T0, "rho": RHO}, rtol=rtol, t_eval=t)
    wall = time.perf_counter() - t0
    exact = T0 / (1 + M.R_T * (1 - ratio) * T0 * res.t)
    return {"rtol": rtol, "rel_error": float(np.max(np.abs(res.T_g / exact - 1))),
            "n_rhs": res.n_rhs, "wall_s": wall}


def _band(n: int):
    xi, r, T0 = 0.01, 1.5, 100.0
    xsb = shear_band_length(xi, r)
    x = np.linspace(0, np.pi * xsb, n + 1)
    t0 = time.perf_counter()
    res = simulate_1d(x, T0 * np.sin(x / xsb), r, xi, 1.0, t_end=1.0, rtol=1e-10,
                      t_eval=[0, 1.0])
    wall = time.perf_counter() - t0
    return {"cells": n, "rel_error": float(np.max(np.abs(res.T_g[-1] - res.T_g[0])) / T0),
            "n_rhs": res.n_rhs, "wall_s": wall}


def main() -> None:
    rtols = [1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-10, 1e-12]
    approach = [_approach(r, j) for r in rtols for j in ("analytic", "fd")]
    creep = [_creep(r) for r in rtols]
    band = [_band(n) for n in (100, 200, 400, 800, 1600, 3200)]
    meets = [row for row in approach if row["jacobian"] == "analytic"
             and row["rel_error"] <= 1e-6]
    best = min(meets, key=lambda row: row["n_rhs"]) if meets else None
    ratios = []
    for r in rtols:
        a = next(x for x in approach if x["rtol"] == r and x["jacobian"] == "analytic")
        f = next(x for x in approach if x["rtol"] == r and x["jacobian"] == "fd")
        ratios.append({"rtol": r, "speedup_wall": f["wall_s"] / a["wall_s"],
                       "rhs_ratio": f["n_rhs"] / a["n_rhs"]})
    target = {"rel_error": 1e-6, "max_rhs": 2000,
              "met": bool(best and best["n_rhs"] <= 2000), "row": best}
    lines = ["# GSH accuracy against cost", "",
             "## eq. 3b-6, approach to the critical state", "",
             "| rtol | Jacobian | rel. error | n_rhs | n_jac | wall (s) |",
             "|---|---|---|---|---|---|"]
    lines += [f"| {r['rtol']:.0e} | {r['jacobian']} | {r['rel_error']:.2e} | {r['n_rhs']} | "
              f"{r['n_jac']} | {r['wall_s']:.4f} |" for r in approach]
    lines += ["", "Analytic vs finite-difference Jacobian, measured side by side:", "",
              "| rtol | FD/analytic wall time | FD/analytic n_rhs |", "|---|---|---|"]
    lines += [f"| {r['rtol']:.0e} | {r['speedup_wall']:.2f} | {r['rhs_ratio']:.2f} |"
              for r in ratios]
    lines += ["", f"Target 1e-6 with <= 2,000 right-hand sides: "
              f"{'met' if target['met'] else 'NOT met'}"
              + (f" (rtol {best['rtol']:.0e}: error {best['rel_error']:.1e}, "
                 f"{best['n_rhs']} evaluations)" if best else ""), "",
              "## eq. 3b-10, T_g at constant shear stress over ten decades", "",
              "| rtol | rel. error | n_rhs | wall (s) |", "|---|---|---|---|"]
    lines += [f"| {r['rtol']:.0e} | {r['rel_error']:.2e} | {r['n_rhs']} | {r['wall_s']:.4f} |"
              for r in creep]
    lines += ["", "## shear band (eq. nsb2): stationarity drift vs cells", "",
              "| cells | rel. error | n_rhs | wall (s) |", "|---|---|---|---|"]
    lines += [f"| {r['cells']} | {r['rel_error']:.2e} | {r['n_rhs']} | {r['wall_s']:.4f} |"
              for r in band]
    path = write_report("gsh_accuracy", {"approach_3b6": approach, "jacobian_ratios": ratios,
                                         "target_3b6": target, "creep_3b10": creep,
                                         "shear_band": band}, "\n".join(lines) + "\n")
    print("\n".join(lines))
    print(f"\nwritten to {path}")


if __name__ == "__main__":
    main()
