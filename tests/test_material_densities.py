"""rho_lp and rho_cp are determined only where their 2-sigma interval is physical and narrow
against the window rho_cp - rho_lp (review finding: the rule for other coefficients, error
<= 0.5 of the value, passed rho_lp = 1483 +- 140 kg/m^3 with a 2-sigma interval [680, 1483],
phi 0.27 to 0.593, phi_bar down to -0.135). Compaction summary rows as
comparisons.report.run_fits writes them; no fit runs here."""

from __future__ import annotations

import pytest

from comparisons.material_fit import DETERMINED, NOT_DETERMINED, fit_material

RHO_P = 2500.0
#: the review's LIGGGHTS tapping (5 taps at one Gamma): phi_cp resolved, phi_lp not
REVIEW = {"gamma": 2.0, "phi_cp": 0.6051718, "phi_cp_err": 0.0031197, "phi_cp_lo": 0.6017630,
          "phi_cp_hi": 0.6052997, "phi_lp": 0.5931902, "phi_lp_err": 0.0577445,
          "phi_lp_lo": 0.2721718, "phi_lp_hi": 0.5933030}
TRANSIENT = {"run_id": "tr", "phi": 0.6, "B": 1e5, "B_err": 1e3, "lambda_f": 60.0,
             "lambda_f_err": 0.3, "lambda1_f": 15.0, "lambda1_f_err": 0.1, "Delta_c": 0.05,
             "Delta_c_err": 2e-4, "strain_ratio": 1 / 3, "strain_ratio_err": 1e-3}


def _densities(*taps):
    p = fit_material({"compaction": list(taps), "transients": [TRANSIENT]}, RHO_P)
    return p["rho_lp"], p["rho_cp"], p["B0"]


def test_rho_lp_with_an_interval_across_every_packing_is_not_determined():
    """The review's tapping: rho_lp's error (144 kg/m^3) is 4.9 times the window rho_cp -
    rho_lp (29 kg/m^3) and its interval puts rho_bar below zero: not determined, the note
    says both; rho_cp (error 7.8, interval [1504, 1513] above rho_lp) stays determined;
    B0, which needs both, is not determined."""
    lp, cp, b0 = _densities(REVIEW)
    assert lp.status == NOT_DETERMINED and lp.value is None
    assert "exceeds 0.5 of the window rho_cp - rho_lp = 30 kg/m^3" in lp.note
    assert "rho_bar = (20 rho_lp - 11 rho_cp) / 9 = -337.1 <= 0 (phi_bar -0.135)" in lp.note
    assert "(1.48e+03 +- 1.4e+02)" in lp.note and "start looser" in lp.note
    assert cp.status == DETERMINED and cp.value == pytest.approx(0.6051718 * RHO_P)
    assert b0.status == NOT_DETERMINED


def test_resolved_densities_stay_determined_and_unphysical_intervals_do_not():
    """phi_lp 0.585 +- 0.004, phi_cp 0.632 +- 0.002 (the synthetic tests' material): both
    determined, B0 too, from one Gamma or two (linearised: there the window rule implies the
    interval's). Profile intervals are asymmetric: the same errors with rho_lp's reaching
    past rho_cp and rho_cp's below rho_lp are not determined, though both errors are well
    within the window (and 0.5 of the value, the old rule)."""
    good = {"phi_cp": 0.632, "phi_cp_err": 0.002, "phi_lp": 0.585, "phi_lp_err": 0.004}
    for taps in ([good], [good, {**good, "gamma": 3.0}]):
        lp, cp, b0 = _densities(*taps)
        assert lp.status == cp.status == b0.status == DETERMINED
    two = _densities(REVIEW, {**REVIEW, "gamma": 3.0})
    assert two[0].status == NOT_DETERMINED and "exceeds 0.5 of the window" in two[0].note
    skew = {**good, "phi_lp_lo": 0.58, "phi_lp_hi": 0.64, "phi_cp_lo": 0.58, "phi_cp_hi": 0.633}
    lp, cp, b0 = _densities(skew)
    assert lp.status == cp.status == b0.status == NOT_DETERMINED
    assert "reaches rho_cp (1600 >= 1580)" in lp.note and "exceeds" not in lp.note
    assert "reaches rho_lp (1450 <= 1462)" in cp.note and "exceeds" not in cp.note
