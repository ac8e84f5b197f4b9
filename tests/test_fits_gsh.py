"""The GSH-specific fits on synthetic data from known parameters plus noise (50 seeded trials
each; recovery within 2 standard errors in >= 90 %, AIC picks the generating law in >= 90 %),
plus checks against independent references: direct ODE integration for the compaction
quadrature, eq. 3b-6's own limits, Monte Carlo for the kinetic-pressure error."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from comparisons import FitError
from comparisons.compaction import PROFILED as COMPACTION_PROFILED
from comparisons.compaction import (
    _reparametrised,
    fit_gsh_compaction,
    fit_inverse_log,
    fit_tapping,
)
from comparisons.cooling import fit_cooling
from comparisons.gsh_laws import stresses_3b6
from comparisons.kinetic import pressure_ratio
from comparisons.models import haff, inverse_log_compaction, kinetic_theory_pressure
from comparisons.rheology import density_independence, fit_per_phi
from comparisons.selection import compare
from comparisons.transients import fit_transient_gsh
from gsh_model import Material, critical_state, protocols, simulate_homogeneous
from gsh_model.compaction import packing_after_taps, packing_after_taps_ode, phi_bar

TRIALS = 50
TAPS = np.arange(31.0)
GSH_TAP = {"phi_lp": 0.585, "phi_cp": 0.632, "phi0": 0.59, "log10_kappa": np.log10(30.0)}
P_OVER_B0 = 1e-6


def _covered(r, truth):
    return all(abs(r.params[k] - v) <= 2 * r.errors[k] for k, v in truth.items())


def _coverage(results, truth):
    """Per parameter: the fraction of trials whose 2-sigma interval holds the truth (the
    profile-likelihood interval where the fit gives one, else value +- 2 errors)."""
    def inside(r, k, v):
        lo, hi = r.interval(k)
        return lo <= v <= hi

    return {k: np.mean([inside(r, k, v) for r in results]) for k, v in truth.items()}


def test_compaction_quadrature_equals_direct_integration():
    for args in [(0.585, 0.632, 0.59, 30.0, 1e-6), (0.58, 0.64, 0.59, 100.0, 1e-7),
                 (0.55, 0.63, 0.6, 1.0, 1e-5), (0.6, 0.62, 0.605, 1e3, 1e-8)]:
        a = packing_after_taps(TAPS, *args)
        b = packing_after_taps_ode(TAPS, *args)
        assert np.max(np.abs(a - b)) < 1e-6


def _gsh_clean():
    return packing_after_taps(TAPS, GSH_TAP["phi_lp"], GSH_TAP["phi_cp"], GSH_TAP["phi0"],
                              10 ** GSH_TAP["log10_kappa"], P_OVER_B0)


def _compaction_trials(clean, own: str, truth: dict, trials: int, seed: int):
    """``trials`` noisy copies of ``clean`` (sigma 5e-4), each fitted by both laws: per trial
    whether the generating law ``own`` covered ``truth`` within 2 sigma, and the AIC pick
    (the GSH fit without its profile intervals, which these tests do not use)."""
    rng = np.random.default_rng(seed)
    sigma = 5e-4
    err = np.full(TAPS.shape, sigma)
    hits, picks = [], []
    for _ in range(trials):
        y = clean + rng.normal(scale=sigma, size=TAPS.shape)
        fits = {}
        for name, fn, extra in (("gsh", fit_gsh_compaction, (P_OVER_B0,)),
                                ("inverse_log", fit_inverse_log, ())):
            try:
                fits[name] = fn(TAPS, y, err, *extra, **(
                    {"intervals": False} if name == "gsh" else {}))
            except FitError:
                pass
        hits.append(own in fits and _covered(fits[own], truth))
        picks.append(compare(fits)["preferred"] if len(fits) == 2 else next(iter(fits)))
    return np.array(hits), np.array(picks)


def test_gsh_compaction_fit_recovers_and_is_preferred_on_its_own_data():
    """GSH compaction: phi_cp and phi0 are recovered within 2 sigma in >= 90 % and AIC picks
    GSH over inverse-log in >= 90 % (50 trials). The linearised errors of phi_bar (phi_lp) and
    log10 kappa are optimistic for this strongly nonlinear model: measured coverage 84-88 % at
    2 sigma (2 parameter sets, 50 trials), below the 90 % target, so they are not asserted
    here; their profile-likelihood intervals are (the next test)."""
    hits, picks = _compaction_trials(_gsh_clean(), "gsh",
                                     {k: GSH_TAP[k] for k in ("phi_cp", "phi0")}, TRIALS,
                                     seed=21)
    assert np.mean(hits) >= 0.9, np.mean(hits)
    assert np.mean(picks == "gsh") >= 0.9, np.mean(picks == "gsh")


@pytest.mark.parametrize("trials", [pytest.param(50, marks=pytest.mark.slow), 10])
def test_gsh_compaction_profile_intervals_cover_on_gsh_model_data(trials):
    """The 2-sigma profile-likelihood intervals of phi_bar, phi_lp, phi_cp and log10 kappa (the
    parameters whose linearised intervals under-cover) hold the truth in >= 90 % of trials on
    data made by gsh_model (the recovery test's truth, noise and seed). Measured, 50 trials:
    profile 98 / 98 / 96 / 98 %, linearised 86 / 86 / 96 / 88 %; 150 trials of seed 31:
    profile 98.7 / 98.7 / 91.3 / 98.0 %, linearised 84.7 / 84.7 / 89.3 / 94.7 %. A trial
    costs ~1.6 s (the fit 0.5 s, three profiles), so CI runs the first 10 of the 50."""
    rng = np.random.default_rng(21)
    sigma = 5e-4
    err = np.full(TAPS.shape, sigma)
    truth = {"phi_bar": phi_bar(GSH_TAP["phi_lp"], GSH_TAP["phi_cp"]),
             "phi_lp": GSH_TAP["phi_lp"], "phi_cp": GSH_TAP["phi_cp"],
             "log10_kappa": GSH_TAP["log10_kappa"]}
    clean = _gsh_clean()
    fits = []
    for _ in range(trials):
        y = clean + rng.normal(scale=sigma, size=TAPS.shape)
        try:
            fits.append(fit_gsh_compaction(TAPS, y, err, P_OVER_B0))
        except FitError:
            fits.append(None)   # a failed fit covers nothing
    ok = [r for r in fits if r is not None]
    assert all(set(r.intervals) == set(COMPACTION_PROFILED) for r in ok)
    # each interval holds its estimate; the re-parametrised fit's linearised errors (the
    # Jacobian-transformed covariance the profile starts from) are the propagated ones
    assert all(r.intervals[k][0] <= r.params[k] <= r.intervals[k][1] for r in ok
               for k in truth)
    alt = _reparametrised(ok[0], ["phi_bar", "phi_cp", "phi0", "log10_kappa"],
                          lambda q: [q[1] - np.exp(q[0]), *q[1:]])
    assert alt.errors["phi_bar"] == pytest.approx(ok[0].errors["phi_bar"], rel=1e-4)
    assert alt.errors["phi0"] == pytest.approx(ok[0].errors["phi0"], rel=1e-9)

    def inside(r, k, v):
        return r is not None and r.intervals[k][0] <= v <= r.intervals[k][1]

    cover = {k: np.mean([inside(r, k, v) for r in fits]) for k, v in truth.items()}
    assert all(c >= 0.9 for c in cover.values()), cover


@pytest.mark.parametrize("trials", [pytest.param(50, marks=pytest.mark.slow), 15])
def test_inverse_log_compaction_is_preferred_on_its_own_data(trials):
    """Inverse-log data: AIC picks inverse-log in >= 90 % and its final packing phi_f is
    recovered within 2 sigma in >= 90 % (the linearised errors of its four parameters together
    cover 84 % on 30 taps; on 1000 taps 90 %, see test_fits_synthetic). Each trial costs ~4 s
    (the GSH fit of foreign data runs to its evaluation limit from two of its four starts), so
    CI runs 15 seeded trials; the 50-trial study runs with WORKBENCH_SLOW_TESTS=1."""
    truth = {"phi_f": 0.632, "dphi": 0.045, "B": 0.8, "tau": 2.0}
    hits, picks = _compaction_trials(inverse_log_compaction(TAPS, **truth), "inverse_log",
                                     {"phi_f": truth["phi_f"]}, trials, seed=22)
    assert np.mean(hits) >= 0.9, np.mean(hits)
    assert np.mean(picks == "inverse_log") >= 0.9, np.mean(picks == "inverse_log")


def test_fit_tapping_reports_both_laws_per_gamma():
    rng = np.random.default_rng(3)
    rows = []
    for gamma, kappa in ((2.0, 30.0), (4.0, 10.0)):
        phi = packing_after_taps(TAPS, 0.585, 0.632, 0.59, kappa, P_OVER_B0) \
            + rng.normal(scale=5e-4, size=TAPS.shape)
        rows += [{"run_id": f"g{gamma}", "gamma": gamma, "tap": int(n), "phi": p,
                  "P_base": 2 * P_OVER_B0 * 1e7, "youngs_modulus": 1e7}
                 for n, p in zip(TAPS, phi, strict=True)]
    out = fit_tapping(pd.DataFrame(rows))
    assert [r["gamma"] for r in out] == [2.0, 4.0]
    for r in out:
        assert r["preferred"] == "gsh" and 1e-4 < r["phi_error"] < 2e-3


def test_cooling_exponent_recovered_with_multiplicative_noise():
    rng = np.random.default_rng(22)
    t = np.concatenate([np.linspace(0, 1e-2, 25), np.geomspace(1.2e-2, 0.3, 75)])
    hits = []
    for _ in range(TRIALS):
        y = haff(t, 6e-3, 4e-3, 2.0) * np.exp(rng.normal(scale=0.05, size=t.shape))
        r = fit_cooling(t, y)
        hits.append(_covered(r, {"m": 2.0, "tau": 4e-3, "T0": 6e-3}))
    assert np.mean(hits) >= 0.9


def _gsh_transient():
    """A start-up transient integrated by gsh_model (shear from rest at v_s = 1/s, rho =
    1500, Delta from 0.3 Delta_c, 120 snapshots): the material, its critical state, the run."""
    m = Material.default().replace(B0=1e6, lam=60.0, lam1=15.0, Delta_c=0.05)
    cs = critical_state(m, 1500.0)
    t_end = 8 / (m.lam1 * cs.f)
    res = simulate_homogeneous(m, protocols.shear_rate(1.0), t_end,
                               {"T_g": cs.f, "u_s": 0.0, "Delta": 0.3 * cs.Delta_c,
                                "rho": 1500.0}, rtol=1e-10, t_eval=np.linspace(0, t_end, 120))
    return m, cs, res


def test_3b6_limits_and_recovery():
    # eq. 2b-2b at the end points: isotropic start (sigma_s = 0), critical end, u_c = 1/L
    B, dc, L = 1e7, 2e-3, 1e3
    p, s = stresses_3b6(np.array([0.0, 1e4]), B, 5 / 3, dc, 0.3 * dc, L, L / 3)
    assert s[0] == 0 and p[0] == pytest.approx(B * (0.3 * dc) ** 1.5)
    A, uc = B * 3 / 5, 1 / L
    assert p[1] == pytest.approx(B * dc**1.5 + A * uc**2 / (2 * np.sqrt(dc)))
    assert s[1] == pytest.approx(2 * A * np.sqrt(dc) * uc)
    # recovery on transients integrated by gsh_model (an independent solution of the same
    # equations, with the fluid pressure and viscous stress the closed form leaves out),
    # 2 % noise: the five quantities of the material and u_c / Delta_c (which fixes mu1;
    # its error from the covariance) within 2 sigma in >= 90 % of 60 trials, B and Delta_c
    # by their profile-likelihood intervals
    # (30 resolve 90 % from 95 % poorly: this seed's first 30 miss Delta_c 4 times, while 200
    # trials of another seed cover 94.5-100 %, Delta_c 97.5 %, B 97 %); Delta_0/Delta_c
    # (fixed by the first few, small stresses) is not asserted
    m, cs, res = _gsh_transient()
    truth = {"Delta_c": cs.Delta_c, "u_c": cs.u_c, "B": m.B(1500.0),
             "lambda1_f": m.lam1 * cs.f, "lambda_f": m.lam * cs.f,
             "strain_ratio": cs.u_c / cs.Delta_c}
    rng = np.random.default_rng(23)
    fits = []
    for _ in range(60):
        pn = res.P + rng.normal(scale=0.02 * res.P[-1], size=res.t.shape)
        sn = res.sigma_s + rng.normal(scale=0.02 * res.sigma_s[-1], size=res.t.shape)
        fits.append(fit_transient_gsh(res.t, pn, sn, m.B_over_A))
    assert all(set(r.intervals) == {"B", "Delta_c"} for r in fits)
    cov = _coverage(fits, truth)
    assert all(c >= 0.9 for c in cov.values()), cov
    # r is far better determined than lambda f or Delta_c (they are ~-1 correlated)
    assert np.median([r.errors["strain_ratio"] / r.params["strain_ratio"] for r in fits]) < \
        0.2 * np.median([r.errors["Delta_c"] / r.params["Delta_c"] for r in fits])


def test_3b6_errors_cover_under_correlated_snapshot_noise():
    """DEM snapshot noise is correlated along the strain (the demo's transients: lag-4/lag-1
    noise ratios 1.3-5); the fit's errors grow by sqrt(tau) of its residuals
    (transients.correlation_time). On gsh_model transients with AR(1) noise (r = 0.8, 1 %,
    120 points) over 40 seeded trials: lambda1 f, the best-determined rate, is covered at
    2 sigma in >= 90 % (measured 98 % over 60 trials; 45 % with the white-noise errors, i.e.
    the errors divided back by sqrt(tau)); the estimated tau is near the AR(1) one (9)."""
    m, cs, res = _gsh_transient()
    truth = m.lam1 * cs.f
    from gsh_tables import ar1_noise

    rng = np.random.default_rng(100)
    hit, hit_white, taus = [], [], []
    for _ in range(40):
        pn = res.P * (1 + 0.01 * ar1_noise(rng, res.t.size))
        sn = res.sigma_s * (1 + 0.01 * ar1_noise(rng, res.t.size))
        r = fit_transient_gsh(res.t, pn, sn, m.B_over_A, intervals=False)
        z = abs(r.params["lambda1_f"] - truth) / r.errors["lambda1_f"]
        tau = max(r.report["noise_tau"])
        taus.append(tau)
        hit.append(z < 2)
        hit_white.append(z * np.sqrt(tau) < 2)
    assert np.mean(hit) >= 0.9, np.mean(hit)
    assert np.mean(hit_white) < 0.75, np.mean(hit_white)
    assert 5.0 < np.median(taus) < 13.0, np.median(taus)


def _eq27_table(rng, mu1_by_phi, mu2=0.9):
    rows = []
    v = np.array([1.0, 5.0, 20.0, 60.0, 120.0])
    for phi, mu1 in mu1_by_phi.items():
        pc, ep = 2000 * (phi - 0.5), 0.05 * phi
        P = pc + ep * v**2
        S = mu1 * pc + mu2 * ep * v**2
        for vi, p, s in zip(v, P, S, strict=True):
            pe, se = 0.01 * p, 0.01 * s
            rows.append({"run_id": f"{phi}-{vi}", "phi": phi, "phi_target": phi, "v_s": vi,
                         "P": p + rng.normal() * pe, "P_err": pe, "sigma_s": s + rng.normal() * se,
                         "sigma_s_err": se, "T_k": 1e-6 * vi**2, "T_k_err": 1e-8 * vi**2})
    return pd.DataFrame(rows)


def test_mu1_mu2_per_phi_and_density_independence():
    rng = np.random.default_rng(24)
    hits, independent = [], []
    for _ in range(TRIALS):
        per_phi = fit_per_phi(_eq27_table(rng, {0.58: 0.55, 0.60: 0.55, 0.62: 0.55}))
        hits += [abs(r["mu1"] - 0.55) <= 2 * r["mu1_err"] and abs(r["mu2"] - 0.9)
                 <= 2 * r["mu2_err"] for r in per_phi]
        independent.append(density_independence(per_phi, "mu1")["independent"])
    assert np.mean(hits) >= 0.9 and np.mean(independent) >= 0.9
    per_phi = fit_per_phi(_eq27_table(rng, {0.58: 0.4, 0.60: 0.55, 0.62: 0.7}))
    assert density_independence(per_phi, "mu1")["independent"] is False


def test_kinetic_pressure_ratio_and_its_error():
    rng = np.random.default_rng(25)
    df = pd.DataFrame({"run_id": ["a"], "phi": [0.3], "phi_err": [0.003], "T_k": [1e-3],
                       "T_k_err": [5e-5], "rho_p": [2500.0], "restitution": [0.8], "I": [0.5]})
    p_kt = float(kinetic_theory_pressure(0.3, 1e-3, 2500.0, 0.8))
    df["P"], df["P_err"] = p_kt, 0.02 * p_kt
    out = pressure_ratio(df).iloc[0]
    assert out["ratio"] == pytest.approx(1.0)
    # Monte Carlo of the same independent Gaussian errors
    n = 200_000
    phi = 0.3 + 0.003 * rng.normal(size=n)
    tk = 1e-3 + 5e-5 * rng.normal(size=n)
    P = p_kt * (1 + 0.02 * rng.normal(size=n))
    mc = np.std(P / kinetic_theory_pressure(phi, tk, 2500.0, 0.8))
    assert out["ratio_err"] == pytest.approx(mc, rel=0.05)
