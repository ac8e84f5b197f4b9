"""The Monte-Carlo predictive error (comparisons.predict_eval, review finding: the
linearised error understates the spread of a prediction that is not linear in the
coefficients). Synthetic: gsh_model's critical state, no DEM."""

from __future__ import annotations

import math

import numpy as np
import pytest

from comparisons.fitted_material import FittedMaterial
from comparisons.predict import steady_model
from comparisons.predict_eval import (
    LINEAR,
    MC_SAMPLES,
    MC_SEED,
    MONTE_CARLO,
    PREDICTED,
    Observed,
    evaluate,
)
from gsh_model.material import B_OVER_A_PAPER

RHO_P, RHO = 2500.0, 1500.0


def _material(edge: float) -> tuple[dict[str, float], dict[str, float]]:
    """Coefficients (the gauge f(rho_ref) = 1 at RHO) with ``u_c / Delta_c = 1/(lam Delta_c)``
    at ``edge`` times the convexity limit ``sqrt(2 B/A)``, where ``mu1(u_c / Delta_c)`` has its
    maximum; their errors (lam 10 %, Delta_c 5 %, the rest 2-5 %)."""
    dc = 0.05
    lam = 1.0 / (dc * math.sqrt(2.0 * B_OVER_A_PAPER) * edge)
    values = {"lam": lam, "lam1": 0.25 * lam, "Delta_c": dc, "R_T": 1.0, "eta1": 0.01,
              "B0": 1e6, "rho_lp": 0.585 * RHO_P, "rho_cp": 0.632 * RHO_P,
              "B_over_A": B_OVER_A_PAPER}
    errors = {"lam": 0.1 * lam, "Delta_c": 0.05 * dc, "lam1": 0.02 * lam, "R_T": 0.02,
              "eta1": 2e-4, "B0": 5e4}
    return values, errors


def _coverage(edge: float, trials: int, seed: int) -> dict[str, float]:
    """The fraction of ``trials`` fitted materials (each coefficient drawn about the truth
    from its error) whose slow-shear ``mu_s`` lies within 2 predictive errors of the truth's."""
    true, err = _material(edge)
    model = steady_model(RHO, 0.1)
    truth = model(FittedMaterial.from_values(true, err, rho_p=RHO_P,
                                             rho_ref=RHO).material([RHO]))["mu_s"]
    obs = [Observed("mu_s", "", "sigma_s/P", np.array([truth]), np.array([1.0]))]
    rng = np.random.default_rng(seed)
    hits = {LINEAR: 0, MONTE_CARLO: 0}
    for _ in range(trials):
        vals = {k: v + err[k] * rng.normal() if k in err else v for k, v in true.items()}
        fm = FittedMaterial.from_values(vals, err, rho_p=RHO_P, rho_ref=RHO)
        for method in hits:
            p = evaluate(fm, [RHO], model, obs, errors=method)[0]
            assert p.status == PREDICTED and p.error_method.startswith(method), p
            hits[method] += bool(abs(p.gsh[0] - truth) <= 2.0 * p.gsh_err[0])
    return {k: v / trials for k, v in hits.items()}


def test_the_monte_carlo_error_covers_a_nonlinear_prediction_the_linearised_one_does_not():
    """mu_s = mu1 + ... at a slow rate, mu1 = 2r/k / (1 + r^2/2k) of r = u_c / Delta_c, the
    truth at 0.85 of the maximum's r: where a fitted r lands near the maximum the central
    differences nearly cancel. 200 seeded trials (nominal 2-sigma coverage 95.4 %; measured
    at seeds 5, 6, 7: linearised 88.5, 82.5, 89.5 %, Monte Carlo 99.5, 99.5, 100 %; with 300
    trials at seed 5: 85.3 % and 99.3 %)."""
    got = _coverage(0.85, 200, seed=5)
    assert got[MONTE_CARLO] >= 0.90, got
    assert got[LINEAR] <= 0.90 and got[MONTE_CARLO] - got[LINEAR] >= 0.08, got


def test_draws_the_material_rejects_are_replaced_and_counted():
    """lam's error as large as lam: the draws with lam <= 0 break the Material's checks; they
    are counted and replaced by the next draws, so MC_SAMPLES samples are used."""
    values, errors = _material(0.5)
    errors["lam"] = values["lam"]
    fm = FittedMaterial.from_values(values, errors, rho_p=RHO_P, rho_ref=RHO)
    obs = [Observed("mu_s", "", "sigma_s/P", np.array([0.4]), np.array([0.01]))]
    p = evaluate(fm, [RHO], steady_model(RHO, 0.1), obs, errors=MONTE_CARLO)[0]
    labels = fm.inputs().labels
    assert labels == fm.determined   # no strain ratio given: the coefficients on their own
    draws = np.random.default_rng(MC_SEED).standard_normal((8 * MC_SAMPLES, len(labels)))
    lam = values["lam"] + draws[:, labels.index("lam")] * errors["lam"]
    n_used = np.nonzero(np.cumsum(lam > 0) == MC_SAMPLES)[0][0] + 1
    rejected = int(np.sum(lam[:n_used] <= 0))
    assert rejected > 5
    assert p.error_method.startswith(f"{MONTE_CARLO}: sample sd of {MC_SAMPLES} evaluated "
                                     "samples of 6 coefficient(s)"), p.error_method
    assert f"{n_used} draws: {rejected} rejected by the material's checks, 0 not " \
        "evaluable" in p.error_method, p.error_method
    assert len(p.gsh_dev) == MC_SAMPLES
    assert p.gsh_err[0] == pytest.approx(math.sqrt(sum(d[0] ** 2 for d in p.gsh_dev.values())))
    assert p.row()["error_method"] == p.error_method


def test_too_few_evaluable_samples_fall_back_to_the_linearised_error_and_say_so():
    """A model that cannot be evaluated above the fitted lam (half the samples): the row's
    error is the linearised one (one-sided for lam) and names the Monte-Carlo counts."""
    values, errors = _material(0.5)
    fm = FittedMaterial.from_values(values, errors, rho_p=RHO_P, rho_ref=RHO)

    def model(m):
        if m.lam > values["lam"] * (1 + 1e-9):
            raise ValueError("outside")
        return {"q": np.array([m.lam])}

    obs = [Observed("q", "", "", np.array([values["lam"]]), np.array([1.0]))]
    p = evaluate(fm, [RHO], model, obs, errors=MONTE_CARLO)[0]
    assert p.status == PREDICTED
    assert p.error_method.startswith(LINEAR) and "monte carlo not usable" in p.error_method
    assert p.gsh_err[0] == pytest.approx(errors["lam"], rel=1e-9)   # one-sided: down


def test_draws_the_model_cannot_evaluate_are_replaced_and_not_counted_as_samples():
    """A model that fails on a tenth of the draws (lam above its 1.28-sigma quantile): they
    are counted as not evaluable and replaced, so MC_SAMPLES evaluated samples make the error
    (they counted as samples: the sd came from the ~58 evaluated ones while the row said 64);
    one failing on half the valid materials falls back to the linearised error (test
    above), and so does one failing on a third, though 64 evaluable draws exist among the
    512 (the spread would be that of the part the model leaves out)."""
    values, errors = _material(0.5)
    fm = FittedMaterial.from_values(values, errors, rho_p=RHO_P, rho_ref=RHO)
    labels = fm.inputs().labels
    draws = np.random.default_rng(MC_SEED).standard_normal((8 * MC_SAMPLES, len(labels)))
    u = draws[:, labels.index("lam")]

    def failing(limit):
        def model(m):
            if m.lam > values["lam"] + limit * errors["lam"]:
                raise ValueError("outside")
            return {"q": np.array([m.lam])}
        return model

    obs = [Observed("q", "", "", np.array([values["lam"]]), np.array([1.0]))]
    p = evaluate(fm, [RHO], failing(1.2816), obs, errors=MONTE_CARLO)[0]
    n_used = np.nonzero(np.cumsum(u <= 1.2816) == MC_SAMPLES)[0][0] + 1
    failed = int(np.sum(u[:n_used] > 1.2816))
    assert failed >= 3, failed
    assert p.error_method.startswith(f"{MONTE_CARLO}: sample sd of {MC_SAMPLES} evaluated"), \
        p.error_method
    assert f"{n_used} draws: 0 rejected by the material's checks, {failed} not evaluable" in \
        p.error_method, p.error_method
    assert len(p.gsh_dev) == MC_SAMPLES
    kept = u[:n_used][u[:n_used] <= 1.2816] * errors["lam"]
    assert p.gsh_err[0] == pytest.approx(np.std(kept, ddof=1), rel=1e-9)
    third = evaluate(fm, [RHO], failing(0.4307), obs, errors=MONTE_CARLO)[0]   # P(u > .43) = 1/3
    assert third.error_method.startswith(LINEAR) and "monte carlo not usable: 64 evaluated" \
        in third.error_method, third.error_method


def _transient_row(run_id, lam_f, err=0.02):
    """A fit summary's transient row at phi 0.6 (no covariance: the quoted errors)."""
    dc, lam1 = 0.05, 0.25 * lam_f
    r = 1.0 / (lam_f * dc)
    return {"run_id": run_id, "phi": 0.6, "B": 1e6, "B_err": 3e4, "lambda_f": lam_f,
            "lambda_f_err": err * lam_f, "lambda1_f": lam1, "lambda1_f_err": 0.01 * lam1,
            "Delta_c": dc, "Delta_c_err": 0.02 * dc, "u_c": 1 / lam_f,
            "u_c_err": err / lam_f, "strain_ratio": r, "strain_ratio_err": 0.002 * r}


def test_disagreeing_runs_are_scaled_by_the_birge_ratio_of_the_mean_they_enter(tmp_path):
    """Two transients whose lambda f differ by 10 of their errors (and r by 45): the
    material's lam and strain ratio have their errors scaled by the Birge ratios (6.4, 64; the
    notes say so). The predictive error moves the runs' own values, each quantity by the ratio
    of the mean it enters, so that a quantity equal to lam, or to r = 1/(lam Delta_c), has the
    material's error (unscaled it would be 1/sqrt(sum w); one ratio for all, r's 64, made
    lam's 10 times too large)."""
    import json

    from comparisons.material_fit import write_material

    summary = {"transients": [_transient_row("a", 20.0), _transient_row("b", 24.0)]}
    write_material(summary, RHO_P, tmp_path)
    (tmp_path / "fits.json").write_text(json.dumps(summary))
    fm = FittedMaterial.from_toml(tmp_path / "material.toml", rho_p=RHO_P)
    inputs = fm.inputs()
    assert "primaries of fits.json" in inputs.what and "Birge-scaled: " in inputs.what
    for name, birge in (("lam", 6.4), ("strain_ratio", 64.0)):
        assert inputs.scales[name] == birge, inputs.scales
        assert f"Birge ratio sqrt(chi^2/dof) = {birge:.3g}" in fm.table[name]["note"]
    r = fm.table["strain_ratio"]
    assert fm.values["Delta_c"] * fm.values["lam"] * r["value"] == pytest.approx(1.0)
    obs = [Observed(q, "", "", np.array([1.0]), np.array([1.0])) for q in ("lam", "r")]
    model = lambda m: {"lam": np.array([m.lam]), "r": np.array([1 / (m.lam * m.Delta_c)])}  # noqa: E731
    got = {p.quantity: p for p in evaluate(fm, [RHO], model, obs, errors=LINEAR)}
    assert got["lam"].gsh_err[0] == pytest.approx(fm.errors["lam"], rel=0.02)
    assert got["r"].gsh_err[0] == pytest.approx(r["error"], rel=0.02)
