"""The gauge density of the fitted material compares measured phi with measured phi (review
finding: the eq.-27 rows carried the *target* phi, rounded to 0.01, the transients and
cessations the measured one). 'DEM' steady rows made by gsh_model (tests/gsh_tables.py)
whose measured phi lies 0.006 above the target, as a wall slab's does; the transient and the
cessation are summary rows made from the same material (no fit of theirs is needed here)."""

from __future__ import annotations

import math

import pytest
from gsh_tables import RHO_P, steady_table  # noqa: I001  (the tests' own helper module)

from comparisons.material_fit import DETERMINED, NOT_DETERMINED, fit_material
from comparisons.rheology import eq27_summary, fit_per_phi
from gsh_model import Material

#: b(rho) steep enough that f differs by 2.4 % per 0.005 in phi (tests/test_material_fit_density)
TRUE = Material.default().replace(B0=1e6, lam=60.0, lam1=15.0, Delta_c=0.05, a=0.3,
                                  b1=3.0e-4, rho_lp=0.585 * RHO_P, rho_cp=0.632 * RHO_P)
OFFSET = 0.006   # measured minus target
PHI = 0.606      # the transient's and the cessation's measured phi (target 0.60)


def _f(phi):
    return TRUE.f(phi * RHO_P)


def _transient(run_id="tr", phi=PHI):
    f, rel = _f(phi), 0.005
    row = {"run_id": run_id, "phi": phi, "B": 1e5, "B_err": 1e3, "Delta_c": TRUE.Delta_c,
           "Delta_c_err": rel * TRUE.Delta_c, "lambda_f": TRUE.lam * f,
           "lambda_f_err": rel * TRUE.lam * f, "lambda1_f": TRUE.lam1 * f,
           "lambda1_f_err": rel * TRUE.lam1 * f}
    row["strain_ratio"] = 1.0 / (row["lambda_f"] * TRUE.Delta_c)
    row["strain_ratio_err"] = rel * row["strain_ratio"]
    return row


def _cessation(run_id="c", phi=PHI, v_s0=4.0):
    tau = 1.0 / (TRUE.R_T * _f(phi) * v_s0)
    return {"run_id": run_id, "phi": phi, "tau_gsh": tau, "tau_gsh_err": 0.005 * tau,
            "shear_rate_measured": math.sqrt(2) * v_s0}


def _eq27():
    points = [(f"r{phi}-{v}", phi, v) for phi in (0.596, 0.606, 0.616)
              for v in (1.0, 10.0, 50.0, 150.0, 300.0)]
    res = steady_table(TRUE, points, rel=0.001, seed=0)
    res["phi_target"] = (res["phi"] - OFFSET).round(3)
    return eq27_summary(fit_per_phi(res))


def test_eq27_rows_carry_the_measured_phi_and_the_gauge_takes_the_group_at_it():
    """Targets 0.59, 0.60, 0.61, measured 0.006 above. The old gauge compared the
    transient's and the cessation's measured 0.606 with the eq.-27 targets and took eta1
    from the target-0.61 group (measured 0.616: e_s = eta1 f(0.616) 6.5 % high here, z = 10),
    so check_c_T failed on GSH's own data; now eta1 comes from the group measured at
    0.606, recovered within 3 errors, and check_c_T holds."""
    eq27 = _eq27()
    assert [r["phi_target"] for r in eq27] == [0.59, 0.6, 0.61]
    assert [r["phi"] for r in eq27] == pytest.approx([0.596, 0.606, 0.616], abs=1e-12)
    assert all(r["phi_min"] == r["phi_max"] == r["phi"] for r in eq27)
    assert eq27[1]["run_ids"] == [f"r0.606-{v}" for v in (1.0, 10.0, 50.0, 150.0, 300.0)]
    truth = TRUE.eta1 * _f(PHI)
    wrong = eq27[2]   # target 0.61: within 0.005 of the measured 0.606, measured 0.616
    assert (wrong["e_s"] - truth) / wrong["e_s_err"] > 5
    p = fit_material({"transients": [_transient()], "cooling": [_cessation()], "eq27": eq27},
                     RHO_P)
    assert p["rho_ref"].value == pytest.approx(PHI * RHO_P) and p["rho_ref"].phi == PHI
    eta1 = p["eta1"]
    assert eta1.status == DETERMINED and eta1.phi == pytest.approx(PHI)
    assert abs(eta1.value - truth) < 3 * eta1.error, (eta1.value, truth, eta1.error)
    assert "at phi 0.606" in eta1.observable and "target phi 0.6)" in eta1.observable
    assert eta1.toml()["phi"] == pytest.approx(PHI)
    z = float(p["check_c_T"].note.split("z = ")[1])
    assert abs(z) < 3 and p["check_c_T"].phi == pytest.approx(PHI)
    assert p["R_T"].phi == PHI and p["lam"].phi == PHI


def _group(run_ids):
    """An eq.-27 row whose runs' measured phi span 0.5683 to 0.5813 (mean 0.5744), as the
    review's LIGGGHTS sweep at target 0.57."""
    return {"phi": 0.5744, "phi_target": 0.57, "phi_min": 0.5683, "phi_max": 0.5813,
            "run_ids": run_ids, "n_runs": len(run_ids), "e_s": 0.38, "e_s_err": 0.06,
            "c_T": 2e-6, "c_T_err": 1e-7}


def test_a_cessation_that_is_one_of_the_eq27_groups_runs_is_at_its_density():
    """The cessation run's steady state is one of the eq.-27 group's runs (measured phi
    0.5813, the group's mean 0.5744: 0.0069 apart). It counts as at the group's density, so
    R_T and eta1 are both determined; a cessation at the same phi that is not one of the
    group's runs is not (the tolerance alone decides), and eta1 names the group's spread."""
    member = fit_material({"cooling": [_cessation("c", 0.5813)],
                           "eq27": [_group(["a", "b", "c+d"])]}, RHO_P)   # c: in a replica mean
    assert member["R_T"].status == member["eta1"].status == DETERMINED
    assert member["rho_ref"].phi == 0.5813 and member["eta1"].phi == 0.5744
    assert "span phi 0.5683 to 0.5813, wider than +-0.005" in member["eta1"].note
    other = fit_material({"cooling": [_cessation("x", 0.5813)],
                          "eq27": [_group(["a", "b", "c"])]}, RHO_P)
    assert NOT_DETERMINED in (other["R_T"].status, other["eta1"].status)
    assert "measured phi not within 0.005" in (other["R_T"].note + other["eta1"].note)


def test_B_transient_is_the_transients_B_at_their_measured_density():
    """Without tapping B0 is not determined; B_transient gives B as measured, at the gauge's
    transients' measured phi (two runs there: their weighted mean; the one at 0.616 is left
    out), for predictions at that density."""
    far = {**_transient("tr2", 0.616), "B": 2e5}
    p = fit_material({"transients": [_transient("tr1"), {**_transient("tr3"), "B": 1.02e5},
                                     far], "cooling": [_cessation()]}, RHO_P)
    assert p["B0"].status == NOT_DETERMINED
    b = p["B_transient"].toml()
    assert b["status"] == "derived" and b["phi"] == pytest.approx(PHI)
    assert b["value"] == pytest.approx(1.01e5) and b["error"] == pytest.approx(1e3)
    assert "2 run(s)" in b["observable"] and "chi^2/dof = 2" in b["note"]
