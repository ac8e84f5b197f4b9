"""The exponent estimators of :mod:`comparisons.exponents` on synthetic tables of both laws
(mu(I): small-I exponent 1; GSH, mu1 + c2 I^2: 2; Bagnold and Haff: power laws), at the I
windows, point densities and noise of real sweeps, windows past I0 included: the mean bias
within 0.1 and the 2 sigma interval holding the truth in >= 90 % of the trials (seeded,
trial counts in each test), or the verdict "cannot decide"; and the local exponent showing
mu(I)'s crossover at I0.
"""

from __future__ import annotations

import numpy as np

from comparisons import exponents as ex
from comparisons.gsh_laws import gsh_mu_of_I
from comparisons.models import haff, mu_of_I, power_law

#: the demo sweep's I and mu_err (baseline runs/report-demo/results.csv, 13 runs)
DEMO_I = np.array([0.000300, 0.001628, 0.005460, 0.010637, 0.026281, 0.026866, 0.031961,
                   0.037375, 0.064822, 0.098095, 0.116926, 0.147788, 0.174407])
DEMO_MU_ERR = np.array([0.00396, 0.00358, 0.00403, 0.00252, 0.00454, 0.00455, 0.00414,
                        0.00297, 0.00260, 0.00391, 0.00373, 0.00359, 0.00537])
MU1, MU2 = 0.38, 0.64


def laws(inertial, i0=0.3, c2=None):
    """Both laws on the same I: mu(I) with I0 and GSH rising as much over the range."""
    mu_i = mu_of_I(inertial, MU1, MU2, i0)
    c2 = c2 if c2 is not None else (mu_i.max() - MU1) / inertial.max() ** 2
    return {"mu_I": (1.0, mu_i), "gsh": (2.0, gsh_mu_of_I(inertial, MU1, c2))}


def assert_validated(v, trials):
    assert v.decided, v.reason
    for name, d in v.laws.items():
        assert d["trials"] == trials
        assert abs(d["bias"]) <= 0.1 and d["coverage"] >= 0.9, (name, d)


def test_alpha_on_a_sweep_past_I0_is_validated_and_the_old_window_is_not():
    """The issue's sweep: I = 3e-3-0.5 (16 runs, log-spaced), I0 = 0.3, 0.5 % noise. The
    window chosen from the data stops at a tenth of the fitted I0; the old one (the lowest
    60 % of the I values, to I = 0.065 here) measures the bend of mu(I), not its exponent."""
    inertial = np.geomspace(3e-3, 0.5, 16)
    law = laws(inertial)
    err = 0.005 * law["mu_I"][1]
    rng = np.random.default_rng(3)
    data = law["mu_I"][1] + err * rng.normal(size=inertial.size)
    est, v = ex.check_alpha(inertial, data, err, trials=200, laws=law)
    assert_validated(v, 200)
    assert est.window[1] < 0.05 and est.value is not None
    assert est.lo2 <= 1.0 <= est.hi2
    old = float(np.quantile(inertial, 0.6))
    _, v_old = ex.check_alpha(inertial, data, err, trials=100, laws=law, i_max=old)
    assert not v_old.decided and v_old.laws["mu_I"]["bias"] < -0.1, v_old.laws
    assert v_old.text().startswith("cannot decide")


def test_alpha_at_the_demo_I_values_and_errors():
    """The demo's 13 I values (3e-4-0.17) and errors: with laws that do not bend within the
    range (mu(I) with I0 = 10, nearly linear; GSH with the demo's c2 = 2.64) the window is
    the full range and both exponents are recovered; the old window I < 0.04 cannot tell
    GSH's 2 (its signal there, c2 I^2 <= 0.004, is the size of the errors)."""
    law = laws(DEMO_I, i0=10.0, c2=2.64)
    law["mu_I"] = (1.0, mu_of_I(DEMO_I, 0.389, 5.0, 10.0))
    rng = np.random.default_rng(4)
    data = law["gsh"][1] + DEMO_MU_ERR * rng.normal(size=DEMO_I.size)
    est, v = ex.check_alpha(DEMO_I, data, DEMO_MU_ERR, trials=200, laws=law)
    assert_validated(v, 200)
    assert est.n_points == 13
    _, v_small = ex.check_alpha(DEMO_I, data, DEMO_MU_ERR, trials=100, laws=law, i_max=0.04)
    assert not v_small.decided and not v_small.laws["gsh"]["ok"]


def test_alpha_on_a_dense_sweep_with_one_percent_noise():
    """30 runs from I = 1e-3 to 1 (past I0 = 0.1 by a decade), 1 % noise."""
    inertial = np.geomspace(1e-3, 1.0, 30)
    law = laws(inertial, i0=0.1)
    err = 0.01 * law["mu_I"][1]
    rng = np.random.default_rng(5)
    est, v = ex.check_alpha(inertial, law["mu_I"][1] + err * rng.normal(size=30), err,
                            trials=200, laws=law)
    assert_validated(v, 200)
    assert est.window[1] <= 0.02


def test_alpha_cannot_decide_when_the_window_below_I0_is_empty():
    """A sweep at I >= 0.02 of a material with I0 = 0.3: a tenth of I0 leaves 2 runs. No
    alpha is quoted; the estimate and the reason are kept."""
    inertial = np.geomspace(0.02, 0.3, 8)
    law = laws(inertial)
    err = np.full(8, 0.002)
    rng = np.random.default_rng(6)
    est, v = ex.check_alpha(inertial, law["mu_I"][1] + err * rng.normal(size=8), err,
                            trials=50, laws=law)
    assert not v.decided
    assert est.value is None and "fewer than 5" in est.note
    d = ex.describe(est, v, "alpha", ex.ALPHA_LAWS)
    assert d["alpha"] is None and d["alpha_verdict"].startswith("cannot decide")
    assert d["alpha_validation"]["mu_I"]["n_failed"] == 50


def test_local_alpha_shows_the_crossover_of_mu_of_I():
    """mu(I) with I0 = 0.05 from I = 1e-3 to 1 (25 runs, 0.2 % noise): the local exponent is
    ~1 a decade and more below I0 and falls towards 0 past it (I0 / (I0 + I))."""
    inertial = np.geomspace(1e-3, 1.0, 25)
    clean = mu_of_I(inertial, MU1, MU2, 0.05)
    err = 0.002 * clean
    rng = np.random.default_rng(7)
    data = clean + err * rng.normal(size=inertial.size)
    est = ex.estimate_alpha(inertial, data, err, with_fit=True)
    rows = ex.local_alpha(inertial, data, err, est.fit.params["mu1"], est.fit.errors["mu1"])
    assert len(rows) >= 4
    assert all(r["n_points"] >= 3 and r["x_hi"] <= 10 * r["x_lo"] * 1.0001 for r in rows)
    first, last = rows[0], rows[-1]
    assert abs(first["exponent"] - 1.0) <= max(2 * first["error"], 0.15), first
    assert last["exponent"] < 0.5 and last["x_lo"] > 0.05
    assert first["exponent"] - last["exponent"] > 3 * np.hypot(first["error"], last["error"])


def test_a_local_alpha_at_the_grid_edge_is_flagged_not_quoted_as_a_measurement(tmp_path,
                                                                              monkeypatch):
    """Two windows with mu1 fixed: mu - mu1 = 0.05 I (alpha 1) on I = 1e-3-1e-2, and on I =
    0.1-0.19 a rise that the grid's top, alpha = 5, does not reach (the review's demo: alpha
    = 5 +- 1.36 on I = 0.10-0.19, quoted as a measurement). The first is measured, the
    second marked at the grid edge in the rows, the table and the figure."""
    from comparisons import exponent_report as er

    inertial = np.r_[np.geomspace(1e-3, 1e-2, 5), np.geomspace(0.1, 0.19, 5)]
    mu = np.where(inertial < 0.05, MU1 + 0.05 * inertial,
                  MU1 + 0.005 * (inertial / 0.1) ** 9)
    rows = ex.local_alpha(inertial, mu, np.full(inertial.size, 1e-4), MU1, 1e-5)
    assert [(r["n_points"], r["edge"]) for r in rows] == [(5, False), (5, True)], rows
    assert abs(rows[0]["exponent"] - 1.0) < 0.01 and rows[0]["note"] == ""
    assert rows[1]["exponent"] == ex.ALPHA_GRID[-1]
    assert rows[1]["note"] == "at the grid edge (alpha 0.1-5): a bounded estimate, cannot decide"
    drawn = []
    monkeypatch.setattr(er, "save", lambda fig, path: drawn.append(
        [t.get_text() for t in fig.legends[0].get_texts()]))
    est = ex.Estimate(None, None, (1e-3, 0.19), 10)
    local = [{"quantity": er.ALPHA, "group": "all runs", "variable": "I", **r} for r in rows]
    er.write_rheology(er.RheologyExponents(est, ex.Verdict(False, "test", {}), {}, local),
                      tmp_path)
    table = (tmp_path / "local_exponents.md").read_text()
    assert "| True | at the grid edge (alpha 0.1-5): a bounded estimate, cannot decide |" in \
        table, table
    assert any("grid edge (bounded): cannot decide" in t for t in drawn[0]), drawn


def test_bagnold_exponent_validated_at_the_demo_rates():
    """T_k = c v_s^n at the demo's four rates per phi (v_s 0.26-98 /s) with 2-10 % errors,
    n = 2 (the law) and 1.55 (the demo's): bias and coverage over 200 trials each."""
    v_s = np.array([0.265, 4.93, 23.8, 98.5])
    rel = np.array([0.2, 0.1, 0.1, 0.05])
    rng = np.random.default_rng(8)
    clean = power_law(v_s, 3e-5, 1.55)
    est, v = ex.check_power(v_s, clean * (1 + rel * rng.normal(size=4)), rel * clean,
                            trials=200)
    assert_validated(v, 200)
    assert set(v.laws) == {"law", "fitted"} and v.laws["law"]["truth"] == 2.0
    rows = ex.local_power(v_s, clean, rel * clean)
    assert rows and all(abs(r["exponent"] - 1.55) < 1e-9 for r in rows)


def test_bagnold_cannot_decide_on_two_runs():
    est, v = ex.check_power([1.0, 10.0], [1e-4, 1e-2], [1e-5, 1e-3], trials=20)
    assert est.value is None and not v.decided


def test_haff_exponent_validated_on_a_cessation_curve():
    """The demo's cessation sampling (t = 5e-4-0.2 s, 100 snapshots, tau = 5 ms), 7 %
    log-normal noise, m = 2 and the fitted m: 100 trials each."""
    t = np.geomspace(5e-4, 0.2, 100)
    rng = np.random.default_rng(9)
    tk = haff(t, 0.016, 5e-3, 1.97) * np.exp(0.07 * rng.normal(size=t.size))
    est, v = ex.check_haff(t, tk, trials=100)
    assert_validated(v, 100)
    assert abs(est.value - 1.97) < 3 * est.error
    rows = ex.local_haff(t, tk, est.extra["tau"])
    assert rows and all(r["n_points"] >= 4 for r in rows)


def test_estimators_agree_with_the_report_fits():
    """The profiled estimators give the numbers of the scipy fits they stand for."""
    from comparisons.cooling import fit_cooling
    from comparisons.fitting import fit

    rng = np.random.default_rng(10)
    v_s = np.geomspace(1, 90, 4)
    tk = power_law(v_s, 2e-5, 1.7) * (1 + 0.05 * rng.normal(size=4))
    r = fit(power_law, v_s, tk, 0.05 * tk, p0=[2e-5, 2.0], names=["c", "n"],
            bounds=([0, 0], [np.inf, 6]), absolute_sigma="conservative")
    e = ex.estimate_power(v_s, tk, 0.05 * tk)
    assert abs(e.value - r.params["n"]) < 1e-4 and abs(e.error / r.errors["n"] - 1) < 0.01
    t = np.geomspace(5e-4, 0.2, 60)
    y = haff(t, 0.01, 2e-3, 2.0) * np.exp(0.05 * rng.normal(size=t.size))
    r, e = fit_cooling(t, y), ex.estimate_haff(t, y)
    assert abs(e.value - r.params["m"]) < 1e-3 and abs(e.error / r.errors["m"] - 1) < 0.05


def test_the_cli_prints_the_verdict_instead_of_an_unvalidated_alpha():
    import io

    from workbench.cli.fit import print_fits

    r = {"convention": "mu = tau/P", "preferred": "mu_I", "aic_mu_I": 1.0, "aic_gsh": 2.0,
         "alpha": None, "alpha_err": None, "alpha_window": [0.02, 0.03],
         "alpha_n_points": 2, "alpha_verdict": "cannot decide: the window holds 2 points"}
    buf = io.StringIO()
    print_fits({"rheology": r, "bagnold": [], "tables": [], "plots": []}, buf)
    assert "alpha = cannot decide: the window holds 2 points on I = 0.02-0.03" in \
        buf.getvalue()
