"""The fitted material's gauge f(rho_ref) = 1 with runs at several densities, several runs
of one coefficient, and the tapping of a multi-flow sweep (review findings on
comparisons/material_fit.py). 'DEM' tables made by gsh_model (tests/gsh_tables.py) from a
material whose b(rho) is steep enough that f(0.61 rho_p) / f(0.6 rho_p) = 1.048: a run at
phi 0.61 measures lam, lam1, R_T, eta1 times 1.048 in the gauge of phi 0.6. One fit of every
run (the module fixture); each test fits the material on the part of the summary it names."""

from __future__ import annotations

import math
import tomllib

import numpy as np
import pandas as pd
import pytest
from gsh_tables import (  # noqa: I001  (the tests' own helper module)
    RHO_P,
    cessation_table,
    no_plots,
    steady_table,
    tapping_table,
    transient_table,
)

from comparisons import report
from comparisons.fitted_material import FittedMaterial
from comparisons.material_fit import (
    DETERMINED,
    NOT_DETERMINED,
    PHI_TOLERANCE,
    fit_material,
    write_material,
    write_materials,
)
from comparisons.predict import predict_tables
from comparisons.predict_eval import NOT_PREDICTED, PREDICTED
from gsh_model import Material, critical_state
from gsh_model.critical import mu1_of_strain_ratio

TRUE = Material.default().replace(B0=1e6, lam=60.0, lam1=15.0, Delta_c=0.05, a=0.3,
                                  b1=3.0e-4, rho_lp=0.585 * RHO_P, rho_cp=0.632 * RHO_P)
#: a transient whose fit sits elsewhere along the valley lambda f Delta_c = 1 / r: the same
#: u_c / Delta_c (hence mu1), lambda f x1.5 and Delta_c / 1.5, as DEM runs that differ in
#: their rise strain but not in their steady stress ratio
VALLEY = TRUE.replace(lam=1.5 * TRUE.lam, Delta_c=TRUE.Delta_c / 1.5)
PHIS = (0.59, 0.6, 0.61)
#: quasi-static results rows of the transients (the 3b-6 fit takes runs with I <= 0.02)
TRANSIENTS = {"tr": (TRUE, 0.6), "tr61": (TRUE, 0.61), "trV": (VALLEY, 0.6)}
CESSATIONS = {"c": 0.6, "c61": 0.61}


@pytest.fixture(scope="module")
def sweep(tmp_path_factory):
    out = tmp_path_factory.mktemp("density")
    points = [(f"r{phi}-{v}", phi, v) for phi in PHIS for v in (1.0, 10.0, 50.0, 150.0, 300.0)]
    points += [(rid, phi, 0.5) for rid, (_, phi) in TRANSIENTS.items()]
    tables = {"results": steady_table(TRUE, points),
              "transients": pd.concat([transient_table(m, rid, 0.3, 0.01, 1 + i, phi=phi)
                                       for i, (rid, (m, phi)) in enumerate(TRANSIENTS.items())]),
              "cessation": pd.concat([cessation_table(TRUE, rid, 4.0, 2 + i, phi=phi)
                                      for i, (rid, phi) in enumerate(CESSATIONS.items())]),
              "tapping": tapping_table(TRUE, "tap", 3)}
    with no_plots():   # plots: tested in test_plots
        summary = report.run_fits(tables, out)
    return summary, out


def _pick(summary, transients=(), cessations=(), eq27=PHIS):
    """The summary with only the named transients and cessations and the eq.-27 rows at
    ``eq27``."""
    return dict(summary,
                transients=[t for t in summary["transients"] if t["run_id"] in transients],
                cooling=[c for c in summary["cooling"] if c["run_id"] in cessations],
                eq27=[r for r in summary["eq27"] if round(r["phi"], 4) in eq27])


def _gauge(phi):
    """The generating coefficients in the gauge f(phi rho_p) = 1."""
    f = TRUE.f(phi * RHO_P)
    return {"lam": TRUE.lam * f, "lam1": TRUE.lam1 * f, "R_T": TRUE.R_T * f,
            "eta1": TRUE.eta1 * f, "Delta_c": TRUE.Delta_c}


def _z(p, truth):
    assert p.status == DETERMINED, p
    return (p.value - truth) / p.error


def _held(tag, phi=0.6, v=3.0):
    """A steady run at ``phi`` (the gauge density) and a slow rate, not fitted."""
    return {"results": steady_table(TRUE, [(f"held-{tag}", phi, v)], seed=7)}


def _predicted(material_dir, tag, quantity):
    fm = FittedMaterial.from_toml(material_dir / "material.toml", rho_p=RHO_P)
    (p,) = [p for p in predict_tables(fm, _held(tag)) if p.quantity == quantity
            and not p.is_series]
    return p


def test_a_cessation_at_another_density_leaves_R_T_not_determined(sweep, tmp_path):
    """Cessation at phi 0.61 only, transients and eq. 27 at the gauge's phi 0.6: the old fit
    took R_T = 1 / (tau v_s0) as if f(0.61) = 1 (R_T z = +12.2 against the gauge truth,
    c_T = eta1 / (3 R_T rho) at phi 0.6 4.3 % low, the held run's T_k predicted 4.0 % low);
    now R_T is not determined, says which run would determine it and what the other run
    measured, T_k is not predicted, and mu_s at the gauge density (no R_T in it) still is."""
    summary, _ = sweep
    part = _pick(summary, ("tr",), ("c61",))
    params = fit_material(part, RHO_P)
    assert params["rho_ref"].value == pytest.approx(0.6 * RHO_P)
    p = params["R_T"]
    assert p.status == NOT_DETERMINED
    assert "cessation runs" in p.note and "at rho_ref (phi 0.6)" in p.note
    assert "phi 0.61" in p.note and "f(rho)/f(rho_ref)" in p.note and "b(rho)" in p.note
    assert "b_ref" not in params and "check_c_T" not in params
    write_material(part, RHO_P, tmp_path)
    t_k = _predicted(tmp_path, "a", "T_k")
    assert t_k.status == NOT_PREDICTED and "R_T" in t_k.reason, t_k.reason
    mu_s = _predicted(tmp_path, "a", "mu_s")
    assert mu_s.status == PREDICTED and abs(mu_s.z[0]) < 3, mu_s.reason


def test_only_the_cessation_at_rho_ref_fixes_R_T(sweep, tmp_path):
    """Cessations at phi 0.6 and 0.61: R_T from the one at phi 0.6 alone (the old fit's
    weighted mean of both had z = +7.3), the other named; T_k at the gauge density is
    predicted within its errors; R_T moved by its error keeps the gauge f(rho_ref) = 1
    (b(rho_ref) follows eta1 / R_T: with the fitted b_ref kept, f moved by 0.17 %)."""
    summary, _ = sweep
    part = _pick(summary, ("tr",), ("c", "c61"))
    params = fit_material(part, RHO_P)
    truth = _gauge(0.6)
    (c,) = [c for c in summary["cooling"] if c["run_id"] == "c"]
    assert params["R_T"].value == pytest.approx(
        np.sqrt(2) / (c["tau_gsh"] * c["shear_rate_measured"]), rel=1e-12)
    assert abs(_z(params["R_T"], truth["R_T"])) <= 3
    assert "1 run(s) within 0.005" in params["R_T"].note and "phi 0.61" in params["R_T"].note
    assert "z = " in params["check_c_T"].note
    write_material(part, RHO_P, tmp_path)
    t_k = _predicted(tmp_path, "b", "T_k")
    assert t_k.status == PREDICTED and abs(t_k.z[0]) < 3, (t_k.gsh, t_k.dem, t_k.z)
    fm = FittedMaterial.from_toml(tmp_path / "material.toml", rho_p=RHO_P)
    for sign in (-1.0, 1.0):
        moved = fm.shifted("R_T", sign).material([fm.rho_ref])
        assert moved.f(fm.rho_ref) == pytest.approx(1.0, rel=1e-12)


def test_transients_elsewhere_fix_B0_but_not_the_gauge_coefficients(sweep):
    """Transients at phi 0.6 and 0.61: lam, lam1 and Delta_c from the one at the gauge density
    (the other's lambda f is lam f(0.61)), B0 (no gauge: B_shape carries the density) from
    both."""
    summary, _ = sweep
    params = fit_material(_pick(summary, ("tr", "tr61"), ("c",)), RHO_P)
    assert params["rho_ref"].value == pytest.approx(0.6 * RHO_P)
    (tr,) = [t for t in summary["transients"] if t["run_id"] == "tr"]
    for name, key in (("lam", "lambda_f"), ("lam1", "lambda1_f"), ("Delta_c", "Delta_c")):
        assert (params[name].value, params[name].error) == pytest.approx(
            (tr[key], tr[f"{key}_err"]), rel=1e-12)
    for name in ("lam", "lam1"):
        assert abs(_z(params[name], _gauge(0.6)[name])) <= 3
        assert "not used: transients'" in params[name].note and "0.61" in params[name].note
    assert params["Delta_c"].interval == "profile likelihood"
    assert "2 run(s)" in params["B0"].observable
    assert abs(_z(params["B0"], TRUE.B0)) <= 3


def test_everything_at_one_density_is_the_per_run_formulas(sweep):
    """Everything at phi 0.6 (as tests/test_material_fit.py): the fit is what it was, each
    coefficient the one run's (or the eq.-27 row's) value; and everything at phi 0.61 moves
    the gauge there, each coefficient the generating one in that gauge."""
    summary, _ = sweep
    params = fit_material(_pick(summary, ("tr",), ("c",)), RHO_P)
    (tr,) = [t for t in summary["transients"] if t["run_id"] == "tr"]
    (c,) = [c for c in summary["cooling"] if c["run_id"] == "c"]
    (row,) = [r for r in summary["eq27"] if round(r["phi"], 4) == 0.6]
    assert params["rho_ref"].value == pytest.approx(0.6 * RHO_P)
    assert (params["lam"].value, params["lam1"].value, params["Delta_c"].value) == \
        pytest.approx((tr["lambda_f"], tr["lambda1_f"], tr["Delta_c"]), rel=1e-12)
    assert (params["Delta_c"].low, params["Delta_c"].high) == (tr["Delta_c_lo"],
                                                               tr["Delta_c_hi"])
    assert params["R_T"].value == pytest.approx(
        np.sqrt(2) / (c["tau_gsh"] * c["shear_rate_measured"]), rel=1e-12)
    assert params["R_T"].error == pytest.approx(params["R_T"].value * c["tau_gsh_err"]
                                                / c["tau_gsh"], rel=1e-12)
    assert (params["eta1"].value, params["eta1"].error) == (row["e_s"], row["e_s_err"])
    for name, truth in _gauge(0.6).items():
        assert abs(_z(params[name], truth)) <= 3, name
    # all at phi 0.61 (the eq.-27 rows at every phi): rho_ref follows the runs
    params = fit_material(_pick(summary, ("tr61",), ("c61",)), RHO_P)
    assert params["rho_ref"].value == pytest.approx(0.61 * RHO_P)
    for name, truth in _gauge(0.61).items():
        assert abs(_z(params[name], truth)) <= 3, (name, params[name], truth)
    assert abs((params["lam"].value - _gauge(0.6)["lam"]) / params["lam"].error) > 1.5


def test_the_reference_density_is_where_most_kinds_of_run_are(sweep):
    """Transients at 0.6, cessation and eq. 27 at 0.61: the gauge goes to 0.61, where R_T and
    eta1 are determined; lam, lam1 (measured at 0.6) are not, and say so."""
    summary, _ = sweep
    params = fit_material(_pick(summary, ("tr",), ("c61",), eq27=(0.61,)), RHO_P)
    assert params["rho_ref"].value == pytest.approx(0.61 * RHO_P)
    truth = _gauge(0.61)
    for name in ("R_T", "eta1"):
        assert abs(_z(params[name], truth[name])) <= 3, name
    for name in ("lam", "lam1"):
        assert params[name].status == NOT_DETERMINED
        assert "at rho_ref (phi 0.61)" in params[name].note and "phi 0.6 " in params[name].note
    # Delta_c has no gauge: the transient at 0.6 fixes it, and the note says where
    assert params["Delta_c"].status == DETERMINED and "none at rho_ref" in \
        params["Delta_c"].observable
    assert PHI_TOLERANCE == 0.005


def test_two_transients_keep_the_strain_ratio_that_fixes_mu1(sweep, tmp_path):
    """Two transients at the gauge density whose fits differ along the valley lambda f
    Delta_c = 1 / r (lambda f x1.5): averaged apart (the old fit), lam leaned to the one and
    Delta_c to the other (Delta_c z = -14.7), and the material's mu1 = pi_c / P_c came out
    0.448 where the generating one is 0.4095 and the held gauge run has mu_s = 0.410 (mu_s
    predicted 9.2 % high, z = -3.5 with the errors of lam and Delta_c moved apart). Now
    Delta_c = 1 / (lam r) with r the runs' mean u_c / Delta_c: the material keeps r, and
    the scatter of lambda f widens lam's error by the Birge ratio."""
    summary, _ = sweep
    part = _pick(summary, ("tr", "trV"), ("c",))
    params = fit_material(part, RHO_P)
    runs = [t for t in summary["transients"] if t["run_id"] in ("tr", "trV")]
    r = [t["strain_ratio"] for t in runs]
    assert r[0] == pytest.approx(r[1], rel=0.02)          # the same mu1 ...
    assert runs[1]["lambda_f"] > 1.3 * runs[0]["lambda_f"]  # ... along the valley
    lam, dc = params["lam"], params["Delta_c"]
    # the material's mu1 against the generating one, within the error of the runs' r
    cs = critical_state(TRUE, 0.6 * RHO_P)
    r_err = max(t["strain_ratio_err"] for t in runs)
    mu1 = mu1_of_strain_ratio(1.0 / (lam.value * dc.value), 5 / 3)
    dmu = abs(mu1_of_strain_ratio(r[0] + r_err, 5 / 3) - mu1_of_strain_ratio(r[0], 5 / 3))
    assert abs(mu1 - cs.pi_c / cs.P_c) <= 3 * dmu, (mu1, cs.pi_c / cs.P_c, dmu)
    write_material(part, RHO_P, tmp_path)
    mu_s = _predicted(tmp_path, "c", "mu_s")
    assert mu_s.status == PREDICTED and abs(mu_s.z[0]) < 3, (mu_s.gsh, mu_s.dem, mu_s.z)
    # the strain ratio row: the weighted mean of the runs', kept exactly by the material
    ratio = params["strain_ratio"]
    assert 1.0 / (lam.value * dc.value) == pytest.approx(ratio.value, rel=1e-12)
    assert min(r) <= ratio.value <= max(r)
    assert abs(_z(dc, TRUE.Delta_c)) <= 3 and abs(_z(lam, _gauge(0.6)["lam"])) <= 3
    assert "Birge ratio" in lam.note
    assert float(lam.note.split("chi^2/dof = ")[1].split(":")[0]) > 10


def test_gammas_that_disagree_widen_rho_cp_by_the_birge_ratio(sweep):
    summary, _ = sweep
    (tap,) = summary["compaction"]
    shifted = dict(tap, gamma=4.0, phi_cp=tap["phi_cp"] + 6 * tap["phi_cp_err"])
    p = fit_material(dict(summary, compaction=[tap, shifted]), RHO_P)["rho_cp"]
    # two equal errors 6 sigma apart: chi^2/dof = 18, the error x sqrt(18) of err / sqrt(2)
    assert p.error == pytest.approx(tap["phi_cp_err"] * RHO_P * 3.0, rel=1e-9)
    assert "chi^2/dof = 18" in p.note and "Birge ratio" in p.note


def test_each_flow_of_a_sweep_gets_the_tapping(sweep, tmp_path):
    """A sweep of two flows: the tapping (no geometry) is fitted once, at the top of the
    summary; each flow's material determines rho_cp, rho_lp and B0 from it. A flow with its
    own compaction fit keeps it."""
    summary, out = sweep
    flow = {k: v for k, v in _pick(summary, ("tr",), ("c",)).items() if k != "compaction"}
    own = dict(flow, compaction=[dict(summary["compaction"][0], phi_cp=0.634,
                                      phi_cp_lo=None, phi_cp_hi=None)])
    whole = {"compaction": summary["compaction"], "flows": {"a-walls": flow, "b-le": own}}
    for name in whole["flows"]:
        (tmp_path / name).mkdir()
        (tmp_path / name / "results.csv").write_text((out / "results.csv").read_text())
    files = write_materials(whole, tmp_path)
    assert str(tmp_path / "a-walls" / "material.toml") in files
    for name in whole["flows"]:
        data = tomllib.loads((tmp_path / name / "material.toml").read_text())
        for key in ("rho_cp", "rho_lp", "B0"):
            assert data["parameters"][key]["status"] == DETERMINED, (name, key)
            assert key in data["material"]
    a = tomllib.loads((tmp_path / "a-walls" / "material.toml").read_text())
    b = tomllib.loads((tmp_path / "b-le" / "material.toml").read_text())
    assert a["material"]["rho_cp"] == pytest.approx(summary["compaction"][0]["phi_cp"] * RHO_P)
    assert "fitted once for every flow" in a["parameters"]["rho_cp"]["observable"]
    assert b["material"]["rho_cp"] == pytest.approx(0.634 * RHO_P)
    assert "fitted once" not in b["parameters"]["rho_cp"]["observable"]


def test_a_transient_below_the_tapping_window_leaves_B0_not_determined(sweep, tmp_path):
    """A flow whose transients lie below rho_bar of the tapping fit (the sweep's tapping
    compacts from looser to denser than this flow): B(rho) = B0 B_shape is not real there
    (eq. 2b-4: a negative base to the power 0.15), so B0 is not determined, with the window
    named; the material is still written (the demo sweep crashed here with a TypeError on a
    complex B_shape)."""
    summary, out = sweep
    flow = {k: v for k, v in _pick(summary, ("tr",), ("c",)).items() if k != "compaction"}
    tap = dict(summary["compaction"][0])
    from gsh_model.material import rho_bar_of

    below = rho_bar_of(tap["phi_lp"], tap["phi_cp"]) - 0.01  # packing fractions
    low = [dict(t, phi=below) for t in flow["transients"]]
    whole = {"compaction": [tap], "flows": {"a-walls": dict(flow, transients=low)}}
    (tmp_path / "a-walls").mkdir()
    (tmp_path / "a-walls" / "results.csv").write_text((out / "results.csv").read_text())
    write_materials(whole, tmp_path)
    data = tomllib.loads((tmp_path / "a-walls" / "material.toml").read_text())
    b0 = data["parameters"]["B0"]
    assert b0["status"] == "not determined" and "B0" not in data["material"]
    assert "outside rho_bar < rho < rho_cp" in b0["needs"] and "not real" in b0["needs"]
    assert data["parameters"]["rho_cp"]["status"] == DETERMINED


def test_transients_outside_the_tapping_window_are_left_out_of_B0_and_named(sweep, tmp_path):
    """Of two transients, one below rho_bar: B0 comes from the other alone (the same value as
    a flow with only that one), and the note names the one left out."""
    summary, out = sweep
    from gsh_model.material import rho_bar_of

    flow = {k: v for k, v in _pick(summary, ("tr",), ("c",)).items() if k != "compaction"}
    tap = dict(summary["compaction"][0])
    good = flow["transients"][0]
    bad = dict(good, phi=rho_bar_of(tap["phi_lp"], tap["phi_cp"]) - 0.01)
    for name in ("both", "one"):
        (tmp_path / name).mkdir()
        (tmp_path / name / "results.csv").write_text((out / "results.csv").read_text())
    write_materials({"compaction": [tap], "flows": {"both": dict(flow, transients=[good, bad]),
                                                    "one": dict(flow, transients=[good])}},
                    tmp_path)
    both, one = (tomllib.loads((tmp_path / n / "material.toml").read_text())
                 for n in ("both", "one"))
    assert both["parameters"]["B0"]["status"] == DETERMINED
    assert both["material"]["B0"] == pytest.approx(one["material"]["B0"], rel=1e-12)
    assert f"transient(s) at phi {bad['phi']:.4g} left out" in both["parameters"]["B0"]["note"]


def test_a_compaction_fit_the_data_reject_determines_no_density(sweep):
    """rho_cp and rho_lp come only from a GSH compaction fit consistent with its data and
    with an end point the grains have not passed (review of 2026-12-24: the demo's came from
    a fit with chi^2/dof = 29 and a phi_cp below what the tapping reached). The synthetic
    tapping (gsh_model's own law) passes both gates; the same row with a chi-square of
    29 per degree of freedom, or with phi_cp 5 errors below its phi_final (phi_cp's and the
    last snapshot's, combined), determines nothing, and says why; B0, which needs both, is
    not determined either."""
    summary, _ = sweep
    (tap,) = summary["compaction"]
    assert tap["chi2_gsh"] is not None and tap["dof_gsh"] > 10
    good = fit_material(summary, RHO_P)
    assert good["rho_cp"].status == good["rho_lp"].status == DETERMINED
    misfit = dict(tap, chi2_gsh=29.0 * tap["dof_gsh"])
    passed = dict(tap, phi_cp=tap["phi_final"] - 5 * math.hypot(tap["phi_cp_err"],
                                                                tap["phi_final_err"]))
    for bad, why in ((misfit, "inconsistent with its data"), (passed, "which the tapping "
                                                                       "reached")):
        m = fit_material(dict(summary, compaction=[bad]), RHO_P)
        for key in ("rho_cp", "rho_lp", "B0"):
            assert m[key].status == NOT_DETERMINED and m[key].value is None, (key, m[key])
        assert why in m["rho_cp"].note and f"Gamma {tap['gamma']:g}" in m["rho_cp"].note
    # one rejected Gamma beside a good one: the good one decides, the other is named
    both = fit_material(dict(summary, compaction=[tap, dict(misfit, gamma=7.0)]), RHO_P)
    assert both["rho_cp"].value == pytest.approx(good["rho_cp"].value)
    assert "left out: Gamma 7" in both["rho_cp"].note


def test_the_end_point_gate_keeps_correct_tapping_runs():
    """Truth: gsh_model's own compaction law (tapping_table, snapshot noise 2e-4) at ten seeds
    that the earlier gate (phi_cp + 2 phi_cp_err against one snapshot) refused four of: the
    GSH fit's phi_cp now passes in every seed and its 2-sigma interval holds the true
    phi_cp in at least 9 of 10 (measured: 40 of 40 seeds, 1000-1039, pass and cover, for
    this material and for Material.default())."""
    from comparisons.compaction import fit_tapping
    from comparisons.material_rows import usable_taps
    from comparisons.thresholds import P_FAIL

    true_cp = TRUE.rho_cp / RHO_P
    kept = cover = 0
    for seed in range(1000, 1010):
        (r,) = fit_tapping(tapping_table(TRUE, "tap", seed))
        g = r["gsh"]
        row = {"gamma": r["gamma"], "phi_cp": g.params["phi_cp"], "phi_cp_err": g.errors["phi_cp"],
               "phi_final": r["phi_final"], "phi_final_err": r["phi_error"],
               "chi2_gsh": g.chi2, "dof_gsh": g.n_points - len(g.covariance)}
        ok, why = usable_taps([row], P_FAIL)
        kept += len(ok)
        cover += abs(row["phi_cp"] - true_cp) < 2 * row["phi_cp_err"]
    assert kept == 10 and cover >= 9, (kept, cover)


def test_a_transient_its_goodness_of_fit_rejects_gives_the_material_nothing(sweep):
    """A 3b-6 fit whose residuals are inconsistent with its noise model (gof_p < P_FAIL) is
    left out of lam, lam1, Delta_c and B0 and named there (the demo's lam1 had come from two
    such fits, unflagged)."""
    from comparisons.thresholds import P_FAIL

    summary, _ = sweep
    picked = _pick(summary, ("tr",), ("c",))
    (t,) = picked["transients"]
    assert t["gof_p"] is not None and t["gof_p"] >= P_FAIL
    kept = fit_material(picked, RHO_P)
    assert kept["lam1"].status == DETERMINED
    bad = fit_material(dict(picked, transients=[dict(t, gof_p=1e-9)]), RHO_P)
    for key in ("lam", "lam1", "B0"):
        assert bad[key].status == NOT_DETERMINED, (key, bad[key])
    assert "tr (p = 1e-09)" in bad["lam1"].note and "inconsistent" in bad["lam1"].note


def test_b_transient_takes_the_fits_profile_interval_and_stays_positive(sweep):
    """One transient: B_transient's interval is its 3b-6 fit's profile interval of B (fitted
    as ln B); several with an error near their value: a log-normal interval, never below 0
    (the demo's linearised one was [-6383, 7.0e4] Pa)."""
    summary, _ = sweep
    picked = _pick(summary, ("tr",), ("c",))
    (t,) = picked["transients"]
    one = fit_material(picked, RHO_P)["B_transient"]
    assert one.interval == "profile likelihood" and (one.low, one.high) == (t["B_lo"], t["B_hi"])
    wide = dict(t, B_err=0.8 * t["B"], B_lo=None, B_hi=None)
    two = fit_material(dict(picked, transients=[wide, dict(wide, run_id="tr2")]),
                       RHO_P)["B_transient"]
    assert two.value - 2 * two.error < 0 < two.low < two.value < two.high
    assert two.interval.startswith("log-normal")
