"""Held-out chi-squares whose DEM errors are correlated (review 14): the normalisation of
``T_k(t) / T_k(steady)`` is common to every point of the series, and the P and sigma_s of
one run (and of the fitted runs) fluctuate together. Scored as independent, a consistent
prediction fails far more often than the nominal P_FAIL; with the correlation in the
covariance it fails near P_FAIL. Seeded synthetic trials, no DEM."""

from __future__ import annotations

import numpy as np
import pytest
from gsh_tables import RHO_P, steady_table  # noqa: I001
from scipy.stats import chi2 as chi2_dist

from comparisons.claims_laws import eq27
from comparisons.claims_stats import (
    COMMON_REL_ERR,
    P_FAIL,
    fit_cross_covariance,
    laws_chi2,
    predictions_chi2,
)
from comparisons.fitting import FitResult
from comparisons.predict_eval import PREDICTED, Prediction
from gsh_model import Material

TRUE = Material.default().replace(B0=1e6, lam=60.0, lam1=15.0, Delta_c=0.05, a=0.3,
                                  b1=3.0e-4, rho_lp=0.585 * RHO_P, rho_cp=0.632 * RHO_P)

TRIALS = 2000


def _ratio_predictions(seed: int, common: bool) -> list[Prediction]:
    """One cessation's T_k(t)/T_k(steady) at 61 times: the truth is the GSH curve moved by
    one draw of its 3 coefficients' deviations; the DEM ratio has 2 % noise per point and is
    divided by a steady T_k with a 5 % error (the review's case); ``common``: the prediction
    says that 5 % is common (``info[COMMON_REL_ERR]``)."""
    rng = np.random.default_rng(seed)
    t = np.r_[0.0, np.geomspace(1e-3, 30.0, 60)]
    gsh = (1 + t) ** -2.0
    dev = {f"c{k}": 0.005 * gsh * np.log1p(t) ** (k + 1) / np.log1p(30.0) ** (k + 1)
           for k in range(3)}
    truth = gsh + sum(d * rng.normal() for d in dev.values())
    rel, c = 0.02, 0.05
    dem = truth * (1 + rel * rng.normal(size=t.size)) / (1 + c * rng.normal())
    return [Prediction("c", "cessation", "T_k_ratio", "", "", PREDICTED, gsh=gsh,
                       gsh_err=np.sqrt(sum(d**2 for d in dev.values())), dem=dem,
                       dem_err=dem * np.hypot(rel, c), x=t, gsh_dev=dev,
                       info={"in_fit": False, **({COMMON_REL_ERR: c} if common else {})})]


def test_a_common_normalisation_error_fails_near_the_nominal_rate():
    """2000 seeded cessations predicted by the true material: with the steady T_k's 5 % as
    one correlated term the chi-square fails at p < P_FAIL in 0.30 % (nominal 0.27 %) and at
    p < 0.05 in 4.5 %; scored as 61 independent errors (before) they fail in 18 % (the
    review, on its own synthetic cessations: 12 %)."""
    p_joint = np.array([predictions_chi2(_ratio_predictions(s, True)).p for s in range(TRIALS)])
    p_indep = np.array([predictions_chi2(_ratio_predictions(s, False)).p
                        for s in range(TRIALS)])
    assert np.mean(p_joint < P_FAIL) < 0.01
    assert 0.035 < np.mean(p_joint < 0.05) < 0.065
    assert np.mean(p_indep < P_FAIL) > 0.05   # the defect: many times the nominal rate
    c = predictions_chi2(_ratio_predictions(0, True))
    assert "normalisation error common to the points of 1 series (0.05 relative)" in c.note


def _linear_fit(x, y, e) -> FitResult:
    """``a + b x^2`` by weighted least squares (absolute errors)."""
    j = np.vstack([np.ones_like(x), x**2]).T
    w = e**-2
    cov = np.linalg.inv(j.T @ (w[:, None] * j))
    a, b = cov @ j.T @ (w * y)
    chi2 = float(np.sum(w * (y - a - b * x**2) ** 2))
    return FitResult("lin", {"a": a, "b": b}, {"a": cov[0, 0] ** 0.5, "b": cov[1, 1] ** 0.5},
                     len(x), chi2, chi2 / (len(x) - 2), 0.0, 0.0, cov)


def _law(x, a, b):
    return a + b * np.asarray(x) ** 2


def _stress_trial(seed: int, rho: float, joint: bool) -> float:
    """P and sigma_s = a + b v^2 fitted on 5 rates, predicting 3 others; every run's two
    values have 1 % errors correlated by ``rho``. The chi-square of the 6 held-out points
    with the correlations (``joint``: of the held-out runs and, through the fits, of the
    fitted runs) or without."""
    rng = np.random.default_rng(seed)
    fit_v, held_v = np.array([1.0, 10.0, 50.0, 150.0, 300.0]), np.array([5.0, 20.0, 200.0])
    truth = {"P": (100.0, 1e-3), "S": (58.0, 7e-4)}
    chol = np.linalg.cholesky(np.array([[1.0, rho], [rho, 1.0]]))

    def draw(v):
        u = rng.standard_normal((len(v), 2)) @ chol.T
        vals = {k: _law(v, *ab) for k, ab in truth.items()}
        return {k: vals[k] * (1 + 0.01 * u[:, i]) for i, k in enumerate(vals)}, \
            {k: 0.01 * vals[k] for k in vals}

    (fy, fe), (hy, he) = draw(fit_v), draw(held_v)
    fits = {k: _linear_fit(fit_v, fy[k], fe[k]) for k in fy}
    y = np.concatenate([hy["P"], hy["S"]])
    n = len(held_v)
    dem = np.diag(np.concatenate([he["P"], he["S"]]) ** 2)
    param = None
    if joint:
        dem[:n, n:] = dem[n:, :n] = np.diag(rho * he["P"] * he["S"])
        x = fit_cross_covariance(fits["P"], _law, fe["P"], fits["S"], _law, fe["S"], fit_v,
                                 rho)
        param = np.block([[fits["P"].covariance, x], [x.T, fits["S"].covariance]])
    return laws_chi2([(fits["P"], _law, held_v), (fits["S"], _law, held_v)], y, dem,
                     param).chi2


def test_correlated_p_and_sigma_s_fail_near_the_nominal_rate():
    """2000 seeded sweeps of a true law, P and sigma_s correlated by 0.9 (the DEM runs of
    the review: 0.84-0.96): with the 2x2 covariance per run and the fits' cross-covariance
    the held-out chi-square fails at p < P_FAIL in 0.15 % (4000 trials: 0.28 %; nominal 0.27
    %) and at p < 0.05 in 4.5 % (without the fits' cross-covariance: 0.1 % and 2.8 %, too
    conservative); the independent sum fails in 1.35 % and 9.6 %. Uncorrelated runs are
    unchanged."""
    fail, five = chi2_dist.isf(P_FAIL, 6), chi2_dist.isf(0.05, 6)
    joint = np.array([_stress_trial(s, 0.9, True) for s in range(TRIALS)])
    indep = np.array([_stress_trial(s, 0.9, False) for s in range(TRIALS)])
    assert np.mean(joint > fail) < 0.006
    assert 0.035 < np.mean(joint > five) < 0.065
    assert np.mean(indep > fail) > 0.009 and np.mean(indep > five) > 0.075
    assert _stress_trial(3, 0.0, True) == pytest.approx(_stress_trial(3, 0.0, False),
                                                        rel=1e-9)


def _eq27_held(k_p: float, k_s: float, rho: float = 0.9):
    """Five fitted rates at phi 0.6 at the true values (errors 0.3 %: the fitted law is the
    true one, with its errors) and one held-out run at another rate with P and sigma_s
    ``k_p`` and ``k_s`` DEM errors high, its mu_s error that of P and sigma_s correlated by
    ``rho``."""
    from gsh_model import critical_state

    cs = critical_state(TRUE, 0.6 * RHO_P)
    train = steady_table(TRUE, [(f"f{v}", 0.6, v) for v in (1.0, 10.0, 50.0, 150.0, 300.0)],
                         0.003, 0)
    train["P"], train["sigma_s"] = cs.P(train["v_s"]), cs.sigma_s(train["v_s"])
    held = steady_table(TRUE, [("h", 0.6, 20.0)], 0.003, 9)
    held["P"] = held["P_err"] / 0.003 * (1 + 0.003 * k_p)
    held["sigma_s"] = held["sigma_s_err"] / 0.003 * (1 + 0.003 * k_s)
    held["mu_s"] = held["sigma_s"] / held["P"]
    r_p, r_s = held["P_err"] / held["P"], held["sigma_s_err"] / held["sigma_s"]
    held["mu_s_err"] = held["mu_s"] * np.sqrt(r_p**2 + r_s**2 - 2 * rho * r_p * r_s)
    return train, held


def _eq27_chi2(v: dict) -> float:
    return float(v["verdict"].split("eq. 27 chi2/dof = ")[1].split("/")[0])


def test_eq27_scores_p_and_sigma_s_of_a_run_with_their_correlation():
    """One held-out run whose P and sigma_s are 3 DEM errors high together (mu_s unchanged:
    one fluctuation of the slab, correlation 0.9), against the true law: at most 9 * 2 / 1.9
    = 9.47 on 2 dof (measured 8.2; as if independent it was 13.9 and failed); P 2 errors
    high and sigma_s 2 low (mu_s off by 8.9 of its errors) fails, chi2 20.4 (it held, 6.2)."""
    v = eq27(*_eq27_held(3.0, 3.0))
    assert v["status"] == "holds" and _eq27_chi2(v) <= 18 / 1.9, v
    assert "their DEM errors correlated by 0.90 (from the mu_s error)" in v["verdict"]
    assert eq27(*_eq27_held(2.0, -2.0))["status"] == "fails"
    # uncorrelated errors: as before, 9 + 9 less what the fits' errors take (13.9)
    indep = eq27(*_eq27_held(3.0, 3.0, rho=0.0))
    assert _eq27_chi2(indep) > 12.0 and "their DEM errors independent" in indep["verdict"]
