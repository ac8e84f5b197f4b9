"""What a verdict says is missing (review 14): held-out runs that were given but not
predicted (or not scored, or left out for want of errors) are named as such, not as
missing; and density independence decides at P_FAIL like every claim. Hand-made
predictions and summaries; no DEM."""

from __future__ import annotations

import numpy as np
from gsh_tables import RHO_P, steady_table  # noqa: I001

from comparisons.claims import density_independent, haff, tk_tg2, verdicts
from comparisons.predict_eval import NOT_PREDICTED, Prediction
from comparisons.predict_unscored import NO_DEM_ERROR
from gsh_model import Material

TRUE = Material.default().replace(B0=1e6, lam=60.0, lam1=15.0, Delta_c=0.05, a=0.3,
                                  b1=3.0e-4, rho_lp=0.585 * RHO_P, rho_cp=0.632 * RHO_P)
WHY = "depends on what the material does not determine (b1); needs b1: a cessation run"


def _not_predicted(run_id: str, protocol: str, quantity: str, status: str = NOT_PREDICTED,
                   reason: str = WHY) -> Prediction:
    return Prediction(run_id, protocol, quantity, "", "", status, reason,
                      dem=np.array([1.0]), dem_err=np.array([0.1]), info={"in_fit": False})


def test_held_out_runs_given_but_not_predicted_are_not_called_missing():
    """tk_tg2 and haff said '[missing: held-out steady shear runs (held_out = true)]' and
    '[missing: a held-out cessation run]' with held-out runs given but not predicted."""
    bag = {"bagnold": [{"phi": 0.6, "n_estimate": 2.0, "n": 2.0, "n_err": 0.01}]}
    v = tk_tg2(bag, [_not_predicted("h1", "steady shear", "T_k")])
    assert v["missing"] == f"1 held-out run(s) given but not predicted (h1: {WHY})", v
    assert tk_tg2(bag, [])["missing"] == "held-out steady shear runs (held_out = true)"
    cooling = {"cooling": [{"m_estimate": 2.0, "m": 2.0, "m_err": 0.02, "phi": 0.6,
                            "z_m_vs_2": 0.0}]}
    bare = _not_predicted("c1", "cessation", "T_k_ratio", NO_DEM_ERROR, "no DEM error: ...")
    v = haff(cooling, [bare])
    assert v["missing"] == ("1 held-out run(s) given but not scored (no DEM error) (c1: no DEM "
                            "error: ...)"), v
    assert haff(cooling, [])["missing"] == "a held-out cessation run (held_out = true)"


def test_held_out_steady_runs_without_errors_are_named_as_left_out():
    """A held-out steady run that the verdicts' table leaves out (no P, sigma_s or mu error)
    is named in the eq.-27 and mu verdicts, not asked for."""
    train = steady_table(TRUE, [(f"f{v}", 0.6, v) for v in (1.0, 10.0, 50.0, 150.0, 300.0)],
                         0.003, 0)
    preds = [_not_predicted("h1", "steady shear", "P", NO_DEM_ERROR, "no DEM error: P")]
    v = {x["claim"]: x for x in verdicts(None, train, preds, train.iloc[:0])}
    left = ("1 held-out run(s) given but left out (h1: no DEM error of P, sigma_s or mu to "
            "weigh by)")
    assert v["eq. 27"]["missing"] == left and left in v["eq. 27"]["verdict"], v["eq. 27"]
    assert v["mu(I_hat) vs mu(I)"]["missing"] == left, v["mu(I_hat) vs mu(I)"]
    none = {x["claim"]: x for x in verdicts(None, train, [], train.iloc[:0])}
    assert none["eq. 27"]["missing"].startswith("held-out steady runs at a fitted phi")


def test_density_independence_fails_at_p_fail_not_at_5_percent():
    """The fit summary's 'independent' is p > 0.05; the claim decides at P_FAIL = 0.0027
    (it failed at p = 0.01) and says so."""
    def summary(p: float) -> dict:
        return {"rheology": {"density_independence": [
            {"quantity": "mu1", "mean": 0.58, "mean_err": 0.01, "n_phi": 3, "p_value": p,
             "independent": p > 0.05},
            {"quantity": "mu2", "mean": 0.7, "mean_err": 0.04, "n_phi": 3, "p_value": 0.8,
             "independent": True}]}}
    v = density_independent(summary(0.01))
    assert v["status"] == "holds" and "one value fails at p < 0.0027" in v["verdict"], v
    v = density_independent(summary(0.001))
    assert v["status"] == "fails" and "fails: mu1 depend(s) on the density" in v["verdict"], v


def test_a_cooling_law_that_misfits_is_no_measured_exponent():
    """A cessation whose free law T0/(1 + t/tau)^m itself misfits (chi^2/dof = 25, as the
    demo's at phi 0.602) fails Haff's claim as a law, and its m is not quoted as a measured
    exponent against 2 (the demo said m = 2.32 +- 0.05, z = +5.9); a run whose law fits is
    tested by its z as before."""
    fit = {"m_estimate": 2.0, "m": 2.0, "m_err": 0.02, "phi": 0.566, "z_m_vs_2": 0.0,
           "chi2_power": 30.0, "dof_power": 27}
    bad = dict(fit, phi=0.602, m=2.32, m_err=0.05, z_m_vs_2=5.9, chi2_power=25.0 * 27)
    v = haff({"cooling": [fit, bad]}, [])
    assert v["status"] == "fails", v
    assert "phi 0.602: the law T0/(1 + t/tau)^m itself does not describe the cooling" in \
        v["verdict"]
    assert "z vs 2 = 5.9" not in v["verdict"] and "m = 2 in 1 run(s)" in v["verdict"], v
    assert haff({"cooling": [fit]}, [])["status"] != "fails"


def test_transients_the_fit_leaves_out_are_named(tmp_path):
    """A start-up transient without a steady row of its own (its I unknown) or with I > 0.02
    was dropped without a word, and the 3b-6 claim said only 'no fitted transient' (review of
    2026-12-24): the summary and the claim name each with why."""
    from gsh_tables import no_plots, transient_table

    from comparisons import report
    from comparisons.claims import approach_3b6

    steady = steady_table(TRUE, [(f"r{v}", 0.6, v) for v in (1.0, 10.0, 50.0)], 0.003, 1)
    tables = {"results": steady, "transients": transient_table(TRUE, "elsewhere")}
    with no_plots():
        summary = report.run_fits(tables, tmp_path)
    (gone,) = summary["transients_left_out"]
    assert gone["run_id"] == "elsewhere" and "no row of the results table" in gone["reason"]
    v = approach_3b6(summary, None, [])
    assert "run elsewhere left out: no row of the results table" in v["verdict"], v
