"""The claims' verdicts (comparisons.claims; review findings 1a-1e): every consistency rule
is a chi-square with its p-value; a 3b-6 fit inconsistent with its noise model, a prefactor
c_T that does not hold and a GSH compaction fit that did not converge count as they should;
gsh-mu and mu(I) are compared on the same quantity and points. Synthetic data: gsh_model
tables (tests/gsh_tables.py) and hand-made predictions; no DEM."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from gsh_tables import RHO_P, steady_table, transient_table  # noqa: I001

from comparisons.claims import approach_3b6, compaction, tk_tg2
from comparisons.claims_laws import eq27, mu_ihat_vs_mu_i
from comparisons.claims_stats import P_FAIL, Chi2, predictions_chi2
from comparisons.fitted_material import FittedMaterial
from comparisons.predict_eval import PREDICTED, Prediction
from comparisons.transients import fit_transient_gsh
from gsh_model import Material

TRUE = Material.default().replace(B0=1e6, lam=60.0, lam1=15.0, Delta_c=0.05, a=0.3,
                                  b1=3.0e-4, rho_lp=0.585 * RHO_P, rho_cp=0.632 * RHO_P)


def _pred(run_id: str, z: float, protocol: str = "steady shear", quantity: str = "T_k",
          n: int = 1, dev: dict | None = {}) -> Prediction:  # noqa: B006 (never mutated)
    """A held-out prediction whose DEM value lies ``z`` DEM errors above the GSH value
    (GSH error zero unless ``dev`` gives its deviations; None: none kept)."""
    x = np.arange(n, dtype=float) if n > 1 else None
    gsh_err = np.sqrt(sum(d**2 for d in dev.values())) if dev else np.zeros(n)
    return Prediction(run_id, protocol, quantity, "", "", PREDICTED, gsh=np.ones(n),
                      gsh_err=gsh_err, dem=np.ones(n) + z * 0.01, dem_err=np.full(n, 0.01),
                      x=x, info={"in_fit": False}, gsh_dev=dev)


def test_predictions_chi2_uses_the_joint_covariance():
    """Ten points off by one common 3 sigma that the material's one coefficient explains:
    chi2 = r^T (I + d d^T)^-1 r = 9 * 10 / 91 in DEM units; taken as independent per point
    it would be 10 * 9 / 10."""
    dev = {"c": np.full(10, 0.03)}
    joint = predictions_chi2([_pred("a", 3.0, n=10, dev=dev)])
    assert joint.dof == 10 and joint.chi2 == pytest.approx(90 / 91, rel=1e-9)
    alone = predictions_chi2([_pred("a", 3.0, n=10, dev=None)])
    assert alone.chi2 == pytest.approx(90.0)


_BAGNOLD = {"bagnold": [{"phi": 0.6, "n_estimate": 2.0, "n": 2.0, "n_err": 0.01}]}


def test_held_out_residuals_at_2_5_sigma_each_fail_as_one_chi_square():
    """Six held-out T_k, each 2.5 sigma off: no single |z| above 3 (the old rule: holds), but
    chi2 = 37.5 on 6 degrees of freedom, p = 1.4e-6."""
    preds = [_pred(f"h{i}", 2.5) for i in range(6)]
    v = tk_tg2(_BAGNOLD, preds)
    c = Chi2(37.5, 6)
    assert c.p < P_FAIL
    assert v["status"] == "fails" and c.text() in v["verdict"], v
    assert tk_tg2(_BAGNOLD, [_pred(f"h{i}", 1.0) for i in range(6)])["status"] == "holds"


def _eq27_tables(shift: float):
    """Five fitted rates at phi 0.6 (0.3 % noise); eight held-out rates between them (0.3 %
    noise) with P and sigma_s ``shift`` DEM errors high."""
    train = steady_table(TRUE, [(f"f{v}", 0.6, v) for v in (1.0, 10.0, 50.0, 150.0, 300.0)],
                         0.003, 0)
    held = steady_table(TRUE, [(f"h{v}", 0.6, v) for v in (2.0, 5.0, 20.0, 30.0, 70.0, 100.0,
                                                            200.0, 250.0)], 0.003, 1)
    for col in ("P", "sigma_s"):
        held[col] = held[col] + shift * held[f"{col}_err"]
    return train, held


def _mean_z2(train: pd.DataFrame, held: pd.DataFrame) -> float:
    """The old rule's statistic: the mean z^2 of the held-out P and sigma_s against eq. 27
    fitted on ``train``, each point's law error propagated alone."""
    from comparisons.fitting import propagate
    from comparisons.gsh_laws import eq27_pressure, eq27_shear
    from comparisons.rheology import fit_per_phi

    (row,) = fit_per_phi(train)
    z = []
    for col, law, key in (("P", eq27_pressure, "pressure"), ("sigma_s", eq27_shear, "shear")):
        r = row[key]
        for v, y, ye in zip(held["v_s"], held[col], held[f"{col}_err"], strict=True):
            e = propagate(lambda *p, v=v, law=law: float(law(np.array([v]), *p)[0]), r,
                          list(r.params))
            z.append((y - float(law(np.array([v]), *r.params.values())[0])) / np.hypot(ye, e))
    return float(np.mean(np.square(z)))


def test_eq27_held_out_runs_are_a_chi_square_not_a_mean_z2_below_9():
    """Held-out P and sigma_s 2.5 DEM errors high at every rate: the mean z^2 (measured 7.0)
    passed the old rule (<= 9); the chi-square over the 16 points fails."""
    train, held = _eq27_tables(2.5)
    assert _mean_z2(train, held) <= 9.0
    v = eq27(train, held)
    assert v["status"] == "fails" and "eq. 27 chi2/dof = " in v["verdict"], v
    p = float(v["verdict"].split("eq. 27 chi2/dof = ")[1].split("(p = ")[1].split(")")[0])
    assert p < P_FAIL
    train, held = _eq27_tables(0.0)
    assert eq27(train, held)["status"] == "holds"


def test_mu_laws_are_compared_on_mu_s_of_the_same_held_out_points():
    """Both laws predict mu_s = sigma_s/P (the paper's) at the same held-out runs: the mu
    column (tau/P), which the old comparison used for held-out runs, does not enter; with
    GSH the generating law at one phi the claim holds."""
    rates = (1.0, 5.0, 20.0, 50.0, 100.0, 200.0, 300.0)
    train = steady_table(TRUE, [(f"f{v}", 0.6, v) for v in rates], 0.003, 0)
    held = steady_table(TRUE, [(f"h{v}", 0.6, v) for v in (3.0, 70.0, 250.0)], 0.003, 1)
    v = mu_ihat_vs_mu_i(None, train, held)
    assert v["status"] == "holds", v
    assert "both on mu_s = sigma_s/P" in v["verdict"]
    assert "predictive on the same 3 held-out run(s)" in v["verdict"]
    other = held.copy()
    other["mu"], other["mu_err"] = 5.0 * other["mu"], 1e-6   # tau/P: not the quantity
    assert mu_ihat_vs_mu_i(None, train, other) == v
    # a held-out run at a phi without an eq.-27 fit has no I_hat: left out of both, named
    between = pd.concat([held, steady_table(TRUE, [("hx", 0.595, 10.0)], 0.003, 2)])
    assert "1 held-out run(s) between the fitted phi left out" in \
        mu_ihat_vs_mu_i(None, train, between)["verdict"]


def _transient(bump: float, wiggle: float = 0.0):
    """A gsh_model transient (1 % white noise) whose sigma_s carries an overshoot of ``bump``
    early in the rise and a ``wiggle`` spread over the whole series, both relative."""
    g = transient_table(TRUE, "tr", 0.3, 0.01, 3)
    eps = g["strain"].to_numpy() / np.sqrt(2.0)
    x = eps / eps.max()
    S = g["sigma_s"].to_numpy() * (1 + bump * np.exp(-((x - 0.15) / 0.05) ** 2)
                                   + wiggle * np.sin(3 * np.pi * x))
    return fit_transient_gsh(eps, g["P"], S, intervals=False)


def test_a_3b6_fit_inconsistent_with_its_noise_model_fails_the_claim():
    """The goodness of fit of eq. 3b-6 (comparisons.gof_split.combined_verdict): a transient
    made by gsh_model is consistent; one whose sigma_s overshoots by 10 % early in the rise,
    which 3b-6 cannot follow, is not (p ~ 1e-14), and fails the claim although the held-out
    transient is predicted within its errors (the old verdict held). A 5 % wiggle spread over
    the whole series fails the white-noise test (p ~ 1e-17) but looks like correlated noise
    to the head/tail test: undecidable, never "holds"."""
    good, bad = (_transient(w).report["gof"] for w in (0.0, 0.1))
    assert good["p"] > P_FAIL and bad["p"] < P_FAIL, (good, bad)
    spread = _transient(0.0, 0.05).report["gof"]
    assert spread["p"] is None and spread["white_p"] < P_FAIL, spread
    assert "cannot be told apart" in spread["undecidable"]
    held = [_pred("h", 0.5, "start-up transient", "mu_s", n=20)]
    row = {"run_id": "tr", "phi": 0.6, "lambda_f": 55.0, "lambda_f_err": 1.0}
    ok = approach_3b6({"transients": [{**row, "gof_F": good["F"], "gof_p": good["p"]}]},
                      None, held)
    assert ok["status"] == "holds", ok
    v = approach_3b6({"transients": [{**row, "gof_F": bad["F"], "gof_p": bad["p"],
                                      "gof_test": bad["test"]}]}, None, held)
    assert v["status"] == "fails" and "inconsistent with its noise model" in v["verdict"], v
    assert "head/tail residual/noise variance F = P" in v["verdict"], v
    assert f"p = {bad['p']:.2g}" in v["verdict"]
    # a fit summary without the goodness of fit (an older fit) cannot hold the claim
    old = approach_3b6({"transients": [row]}, None, held)
    assert old["status"] == "undecided" and "no goodness of fit" in old["verdict"], old


def test_a_3b6_goodness_of_fit_on_correlated_noise_never_fails_a_right_fit():
    """Snapshot noise correlated over several snapshots (as the DEM's) makes the white-noise F
    large for the right model, since the lag-1 noise estimate misses the correlated part:
    with a whiteness screen, AR(1) noise at r = 0.4-0.6 (which passed the screen) had 22-40 %
    of right fits called inconsistent (review of 2026-12-24). Now, on gsh_model transients
    with AR(1) noise (reference: the generating law is right), none of 30 seeds per r from 0
    to 0.8 is called inconsistent; the white-noise ones are decided (consistent), strongly
    correlated ones are undecidable, and the claim is undecided, not failed."""
    from gsh_tables import ar1_noise

    g = transient_table(TRUE, "tr", 0.3, 0.0, 3)
    eps = g["strain"].to_numpy() / np.sqrt(2.0)
    counts = {}
    for r in (0.0, 0.4, 0.6, 0.8):
        c = {"fails": 0, "undecidable": 0, "holds": 0}
        for seed in range(30):
            rng = np.random.default_rng(1000 + seed)
            P = g["P"].to_numpy() + 0.01 * g["P"].iloc[-1] * ar1_noise(rng, len(eps), r)
            S = g["sigma_s"].to_numpy() + 0.01 * g["sigma_s"].iloc[-1] * ar1_noise(
                rng, len(eps), r)
            gof = fit_transient_gsh(eps, P, S, intervals=False).report["gof"]
            c["undecidable" if gof["p"] is None else "fails" if gof["p"] < P_FAIL
              else "holds"] += 1
        counts[r] = c
    assert sum(c["fails"] for c in counts.values()) == 0, counts
    assert counts[0.0]["holds"] >= 29, counts
    assert counts[0.8]["undecidable"] >= 25, counts
    rng = np.random.default_rng(11)
    P = g["P"].to_numpy() * (1 + 0.01 * ar1_noise(rng, len(eps)))
    S = g["sigma_s"].to_numpy() * (1 + 0.01 * ar1_noise(rng, len(eps)))
    gof = fit_transient_gsh(eps, P, S, intervals=False).report["gof"]
    assert gof["p"] is None and gof["undecidable"], gof
    row = {"run_id": "tr", "phi": 0.6, "lambda_f": 55.0, "lambda_f_err": 1.0,
           "gof_F": gof["F"], "gof_p": None, "gof_undecidable": gof["undecidable"]}
    held = [_pred("h", 0.5, "start-up transient", "mu_s", n=20)]
    v = approach_3b6({"transients": [row]}, None, held)
    assert v["status"] == "undecided" and "cannot decide" in v["verdict"], v


def _fm(check_value: float) -> FittedMaterial:
    fm = FittedMaterial.from_values({"eta1": 0.0124, "R_T": 0.94}, {"eta1": 2.4e-4,
                                                                  "R_T": 3.3e-3},
                                    rho_p=RHO_P, rho_ref=1500.0)
    fm.table["check_c_T"] = {"status": "derived", "value": check_value, "error": 4e-9,
                             "observable": "steady T_k = c_T v_s^2 at phi 0.6"}
    return fm


def test_the_prefactor_across_phi_and_the_materials_check_c_T_decide_T_k():
    """T_k = c_T v_s^2 with n = 2 everywhere: the claim fails where c_T phi is not one number
    across phi, or where the material's eta1/(3 R_T rho) (2.931e-06 +- 5.8e-08 here) is
    decisively off the measured c_T (the old verdict held in both cases)."""
    pred = 0.0124 / (3 * 0.94 * 1500.0)
    rows = [{"phi": phi, "c_T": pred * 0.6 / phi, "c_T_err": 4e-9} for phi in (0.59, 0.6,
                                                                             0.61)]
    summary = {**_BAGNOLD, "eq27": rows}
    assert tk_tg2(summary, [], _fm(pred * 1.01))["status"] == "holds"
    off = tk_tg2(summary, [], _fm(pred * 1.3))
    assert off["status"] == "fails" and "the material's check_c_T at phi 0.6" in \
        off["verdict"] and "z = +15" in off["verdict"], off
    drift = {**summary, "eq27": [{**r, "c_T": r["c_T"] * (1 + 0.01 * i)}
                                 for i, r in enumerate(rows)]}
    v = tk_tg2(drift, [], _fm(pred))
    assert v["status"] == "fails" and "fails at p < 0.0027: one prefactor" in v["verdict"], v


def test_a_compaction_fit_that_did_not_converge_is_no_evidence():
    """A Gamma whose GSH fit did not converge was counted as 'inverse-log preferred' (the
    claim failed); it is undecided and says so. A decisive AIC still decides."""
    failed = {"gamma": 2.0, "preferred": "inverse_log", "aic_inverse_log": 50.0,
              "aic_gsh": None, "error_gsh": "GSH compaction: no start converged"}
    v = compaction({"compaction": [failed]})
    assert v["status"] == "undecided" and "the GSH compaction fit did not converge" in \
        v["verdict"], v
    won = {"gamma": 3.0, "preferred": "gsh", "aic_inverse_log": 107.1, "aic_gsh": 15.0}
    assert compaction({"compaction": [won]})["status"] == "holds"
    assert compaction({"compaction": [failed, won]})["status"] == "undecided"
    lost = {**won, "aic_gsh": 130.0}
    assert compaction({"compaction": [lost]})["status"] == "fails"


def test_gsh_mu_holds_on_data_that_obey_it_exactly_over_seeds():
    """A material whose b(rho) = b1/rho makes mu1, mu2 and e_p/e_s the same at every phi, so
    gsh-mu holds exactly across the three densities. e_p is fitted (~8 % error) and serves
    all runs of its phi; treated as exact it made the goodness of fit fail in 11 of 20 such
    sweeps (review of 2026-12-24). With its error carried through I_hat (generalised least
    squares) the fit is consistent at the nominal rate, and mu1, mu2 cover the truth
    (reference: gsh_model.critical_state of the generating material)."""
    from scipy import stats

    from comparisons.rheology import fit_mu_hat, fit_per_phi
    from gsh_model import critical_state

    flat = TRUE.replace(b0=0.0, b1=0.015)
    truth = critical_state(flat, 0.6 * RHO_P)
    assert critical_state(flat, 0.59 * RHO_P).mu1 == pytest.approx(truth.mu1, rel=1e-9)
    points = [(f"r{phi}-{v}", phi, v) for phi in (0.59, 0.6, 0.61)
              for v in (1.0, 10.0, 50.0, 150.0, 300.0)]
    fails, covered, n = 0, 0, 20
    for seed in range(n):
        df = steady_table(flat, points, 0.003, 300 + seed)
        r = fit_mu_hat(df, fit_per_phi(df), absolute_sigma=True)
        fails += stats.chi2.sf(r.chi2, r.n_points - 2) < P_FAIL
        covered += all(abs(r.params[k] - getattr(truth, k)) < 2 * r.errors[k]
                       for k in ("mu1", "mu2"))
    assert fails <= 1, fails  # nominal 0.27 %: P(>= 2 of 20) = 1e-3
    assert covered >= 0.9 * n - 2, covered  # both within 2 sigma (0.91 if independent)
