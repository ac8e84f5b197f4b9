"""Approach to the critical state (paper eq. 3b-6) fitted to constant-volume shear transients.

At a constant rate from an isotropic start the state follows eq. 3b-6 and the stresses eq.
2b-2b (both from ``gsh_model``: :func:`.gsh_laws.stresses_3b6`), fitted to ``P`` and
``sigma_s`` jointly. GSH ties the amplitude of ``u_s`` to its strain scale,
``u_c = 1 / (lam f)`` (the ``u_s`` equation of eq. sta1). Fitted: ``B`` (the compressional
coefficient at this density, Pa), ``Delta_c``, ``Delta_0 / Delta_c``, ``L1 = lam1 f`` and
``L / L1`` (> 1, the paper's "typically lambda > lambda1").

What the stresses alone fix: they are invariant under ``Delta -> s Delta``,
``u_s -> s u_s``, ``B -> B s^-1.5``, so a law with ``u_c`` free and ``B`` fixed (to the
grains' Young's modulus, as this fit did before) spans exactly the same curves and the same
chi-square: no stress data can tell the two apart. Only GSH's own ``u_c = 1/(lam f)``
breaks the invariance, and then ``B`` and ``Delta_c`` follow from the transient. The
report carries ``B / E`` (``E`` the grains' Young's modulus) to show how far that ``B`` is
from the grains' stiffness.

``B / A`` is the paper's value (``gsh_model.material.B_OVER_A_PAPER``) unless given.

The strain: the table holds the nominal ``gamma_dot t`` of the walls; between slipping walls
the bulk shears more slowly, so with the results table at hand the strain is converted to
the bulk ``eps_s = (shear_rate_measured / shear_rate_nominal) gamma_dot t / sqrt(2)``
(reported as ``strain_scale``); without it, ``gamma_dot t / sqrt(2)``. P and sigma_s (Pa) each
get an error from their own scatter about a running mean; they are the engine's slab (or
cell) stresses and include the (here negligible) kinetic part. The fit is meant for
quasi-static runs (small I), where ``T_g = f v_s`` settles at once and ``P_T`` is small.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from gsh_model.critical import strain_ratio_of_mu1
from gsh_model.material import B_OVER_A_PAPER

from .fitting import FitError, FitResult, fit_best, profile_interval, propagate
from .gof_split import combined_verdict, split_goodness_of_fit
from .gsh_laws import stresses_3b6
from .thresholds import P_FAIL


def _noise(y: np.ndarray) -> float:
    """Model-free noise level of a series sampled densely along a smooth curve: the second
    differences ``y[i] - (y[i-1] + y[i+1]) / 2`` remove any local linear trend and have the
    variance ``1.5 sigma^2`` for independent noise. (A moving-average residual, used before,
    underestimates ``sigma`` by ``sqrt(1 - 1/window)``, 11 % for 5 points, which made the
    linearised intervals under-cover.)"""
    y = np.asarray(y, dtype=float)
    d2 = y[1:-1] - 0.5 * (y[:-2] + y[2:])
    return max(float(np.std(d2, ddof=1) / np.sqrt(1.5)) if len(d2) > 2 else 0.0,
               1e-12 * float(np.abs(y).max() + 1))


#: the largest lag-1 residual correlation :func:`correlation_time` takes (tau <= 99)
MAX_RESIDUAL_CORRELATION = 0.98


def correlation_time(residuals) -> float:
    """``tau = (1 + r1) / (1 - r1)``, ``r1`` the lag-1 autocorrelation of a fit's residuals
    (clipped to ``[0,`` :data:`MAX_RESIDUAL_CORRELATION` ``]``): the factor by which
    AR(1)-correlated noise inflates the variance of smooth parameters over white noise of
    the same level. It measures any misfit as correlation too, so it errs towards larger
    errors. Validated in tests/test_fits_gsh.py: on gsh_model transients with AR(1) noise
    (r = 0.8, tau 9) the 2-sigma coverage of lambda1 f is 45 % without it, >= 90 % with it.

    >>> rng = np.random.default_rng(0)
    >>> round(correlation_time(rng.normal(size=4000)), 1)
    1.0
    >>> e = np.zeros(4000)
    >>> for i in range(1, 4000):
    ...     e[i] = 0.8 * e[i - 1] + rng.normal()
    >>> 8.0 < correlation_time(e) < 11.0  # (1 + 0.8) / (1 - 0.8) = 9
    True
    """
    r = np.asarray(residuals, dtype=float)
    r = r - r.mean()
    den = float(np.dot(r, r))
    if len(r) < 3 or den <= 0:
        return 1.0
    r1 = min(max(float(np.dot(r[:-1], r[1:])) / den, 0.0), MAX_RESIDUAL_CORRELATION)
    return (1.0 + r1) / (1.0 - r1)


def _data(eps_s, P, sigma_s):
    eps = np.asarray(eps_s, dtype=float)
    P, sigma_s = np.asarray(P, dtype=float), np.asarray(sigma_s, dtype=float)
    n = len(eps)
    err = np.concatenate([np.full(n, _noise(P)), np.full(n, _noise(sigma_s))])
    tail = slice(int(0.7 * n), None)
    return eps, n, np.concatenate([eps, eps]), np.concatenate([P, sigma_s]), err, \
        float(np.mean(P[tail])), float(np.mean(sigma_s[tail]))


def _rise_strain(eps, s, s_c):
    """The strain at which sigma_s first reaches 63 % of its plateau (a start value)."""
    above = np.nonzero(s >= 0.63 * s_c)[0]
    return float(eps[above[0]]) if len(above) and eps[above[0]] > 0 else float(eps[-1] / 10)


def _derived(best: FitResult, logs: dict[str, str]) -> None:
    for log_name, name in logs.items():
        best.params[name] = float(np.exp(best.params[log_name]))
        best.errors[name] = best.params[name] * best.errors[log_name]
    best.params["lambda_f"] = best.params["lambda1_f"] * best.params["L_over_L1"]
    best.errors["lambda_f"] = best.params["lambda_f"] * float(np.hypot(
        best.errors["log_L1"], best.errors["L_over_L1"] / best.params["L_over_L1"]))


#: the effective number of independent terms per second difference in the variance of
#: :func:`_noise`: for white noise the second differences are an MA(2) series
#: (autocorrelations -2/3 and 1/6), whose sample variance varies 35/18 times as much as that
#: of as many independent terms
NOISE_DOF_PER_POINT = 18.0 / 35.0


def goodness_of_fit(scales: list[float], n: int, k: int) -> dict[str, object]:
    """Whether the residuals of a 3b-6 fit are consistent with white noise at the level of
    :func:`_noise`, from the fit with the model-free errors: per series (``P``, ``sigma_s``)
    the residual variance per degree of freedom over the noise variance, ``F = scale^2``
    (``scale`` as :func:`fit_transient_gsh` rescales by), against
    ``F(n - k/2, (n - 2) NOISE_DOF_PER_POINT)`` (both variances estimated), upper tail: a
    misfit makes the residuals larger than the noise. ``p`` is the smaller tail probability
    times 2 (Bonferroni over the two series). Correlated noise makes ``F`` large for a right
    model too (the lag-1 noise estimate misses the correlated part): a failure here is
    weighed by the head/tail test (:func:`.gof_split.combined_verdict`).

    >>> g = goodness_of_fit([1.0, 1.02], 120, 5)
    >>> round(g["p"], 2), goodness_of_fit([1.0, 1.6], 120, 5)["p"] < 1e-3
    (0.88, True)
    """
    from scipy.stats import f as f_dist

    dof = (n - k / 2.0, (n - 2) * NOISE_DOF_PER_POINT)
    F = [float(x) ** 2 for x in scales]
    p = [float(f_dist.sf(v, *dof)) for v in F]
    return {"F": F, "p_series": p, "dof": [float(d) for d in dof],
            "p": min(1.0, 2.0 * min(p)), "series": ["P", "sigma_s"],
            "test": "F = residual variance / model-free noise variance per series, upper "
                    "tail, Bonferroni over 2"}


#: the parameters of the 3b-6 fit that get a profile-likelihood interval, the two whose
#: linearised 2-sigma intervals covered least (Delta_c 83 %, B 87 % in 30 trials on transients
#: integrated by gsh_model, with the former noise estimate); with the profile, 60 trials give
#: Delta_c 93 %, B 93 % (linearised B 92 %; tests/test_fits_gsh.py). Both are fitted as
#: logarithms, so the interval of ``log_X`` maps onto ``X``
PROFILED = {"log_Delta_c": "Delta_c", "log_B": "B"}


def fit_transient_gsh(eps_s, P, sigma_s, b_over_a: float = B_OVER_A_PAPER,
                      label: str = "3b-6", intervals: bool = True) -> FitResult:
    """GSH's eq. 3b-6 (``u_c = 1/(lam f)``) on ``P(eps_s)``, ``sigma_s(eps_s)`` (Pa;
    ``sigma_s = |sigma*_ij|``, not ``tau``); ``eps_s`` is the bulk ``v_s t``. Parameters
    ``log_B``, ``log_Delta_c``, ``Delta0_over_Delta_c``, ``log_L1``, ``L_over_L1``; derived
    ``B`` (Pa), ``Delta_c``, ``lambda1_f``, ``lambda_f``, ``u_c = 1 / lambda_f`` and
    ``strain_ratio = u_c / Delta_c`` (which fixes ``mu1``) with first-order errors (the
    strain ratio's from the covariance: ``lambda_f`` and ``Delta_c`` are ~-1 correlated).
    With ``intervals``, 2-sigma profile-likelihood intervals of ``B`` and ``Delta_c``
    (:data:`PROFILED`) in ``result.intervals``."""
    eps, n, x, y, err, p_c, s_c = _data(eps_s, P, sigma_s)

    def model(x, log_B, log_dc, d0_ratio, log_L1, ratio):
        dc, L1 = np.exp(log_dc), np.exp(log_L1)
        p, s = stresses_3b6(x[:n], np.exp(log_B), b_over_a, dc, d0_ratio * dc, ratio * L1, L1)
        return np.concatenate([p, s])

    mu1 = min(max(s_c / max(p_c, 1e-300), 1e-3), 0.999 * np.sqrt(2.0 / b_over_a))
    r = strain_ratio_of_mu1(mu1, b_over_a)
    starts = []
    for factor in (1.0, 0.3, 3.0):
        L = factor / max(_rise_strain(eps, np.asarray(sigma_s, float), s_c), 1e-12)
        dc = 1.0 / (L * r)
        B = max(p_c, 1e-12) / (dc**1.5 * (1 + r * r / (2 * b_over_a)))
        d0 = float(np.clip(max(float(np.asarray(P)[0]), 0.0) / max(p_c, 1e-12), 1e-3, 5.0)) \
            ** (2 / 3)
        starts.append([np.log(B), np.log(dc), d0, np.log(L / 3), 3.0])
    bounds = ([np.log(1e-6), np.log(1e-12), 0.0, np.log(1e-4), 1.01],
              [np.log(1e13), np.log(10.0), 20.0, np.log(1e5), 1e3])
    best = fit_best(model, x, y, err, starts=starts,
                    names=["log_B", "log_Delta_c", "Delta0_over_Delta_c", "log_L1", "L_over_L1"],
                    bounds=bounds, absolute_sigma=True, label=label)
    # the model-free noise levels scatter by ~8 % (118 second differences each); the residuals
    # of the fit measure them better: rescale each series' error by its residual RMS (per
    # degree of freedom, half of the parameters to each series) and refit from the optimum
    res = np.asarray(best.report["residuals"])
    if len(res) == 2 * n:
        k = len(starts[0])
        scales = [float(np.sqrt(np.sum(part**2) / (n - k / 2))) for part in (res[:n], res[n:])]
        # snapshot noise correlated along the strain carries less information than as many
        # independent points: each series' error grows by sqrt(tau), tau its residuals'
        # AR(1) correlation time (:func:`correlation_time`; ~1 for white noise)
        taus = [correlation_time(part) for part in (res[:n], res[n:])]
        err = err * np.repeat(np.asarray(scales) * np.sqrt(taus), n)
        best = fit_best(model, x, y, err, starts=[list(best.params.values())],
                        names=list(best.params), bounds=bounds, absolute_sigma=True,
                        label=label)
        best.report["noise_rescaled"] = scales
        best.report["noise_tau"] = taus
        fitted = model(x, *best.params.values())
        best.report["gof"] = combined_verdict(
            goodness_of_fit(scales, n, k), split_goodness_of_fit(
                [np.asarray(P, float), np.asarray(sigma_s, float)], [fitted[:n], fitted[n:]], k),
            P_FAIL)
    if intervals:
        for log_name, name in PROFILED.items():
            lo, hi = profile_interval(model, x, y, err, best, log_name, bounds=bounds)
            best.intervals[name] = (float(np.exp(lo)), float(np.exp(hi)))
        best.report["interval_sigma"] = 2.0
    _derived(best, {"log_B": "B", "log_Delta_c": "Delta_c", "log_L1": "lambda1_f"})
    best.params["u_c"] = 1.0 / best.params["lambda_f"]
    best.errors["u_c"] = best.params["u_c"] * best.errors["lambda_f"] / best.params["lambda_f"]
    # r = u_c / Delta_c fixes mu1 = pi_c / P_c; lambda f and Delta_c are ~-1 correlated, so
    # r is far better determined than either: its error from the covariance
    best.params["strain_ratio"] = best.params["u_c"] / best.params["Delta_c"]
    best.errors["strain_ratio"] = propagate(
        lambda log_dc, log_l1, ratio: float(np.exp(-log_dc - log_l1)) / ratio, best,
        ["log_Delta_c", "log_L1", "L_over_L1"])
    best.report.update(law="gsh: u_c = 1/(lambda f)", B_over_A=b_over_a,
                       strain="eps_s = v_s t (bulk)")
    return best


def _strain_scale(run_id: str, results: pd.DataFrame | None) -> tuple[float, str]:
    """``eps_s / (gamma_dot_nominal t)``: ``rate_measured / rate_nominal / sqrt(2)`` where the
    results table has both, else ``1 / sqrt(2)``."""
    if results is not None and {"shear_rate_nominal", "shear_rate_measured"} <= set(results):
        row = results[results["run_id"] == run_id]
        if len(row) == 1 and np.isfinite(row["shear_rate_nominal"].iloc[0]) and \
                row["shear_rate_nominal"].iloc[0] > 0:
            ratio = float(row["shear_rate_measured"].iloc[0] / row["shear_rate_nominal"].iloc[0])
            return ratio / np.sqrt(2.0), "bulk: measured/nominal rate"
    return 1.0 / np.sqrt(2.0), "nominal (no shear_rate_nominal in the results)"


def left_out_transients(tr: pd.DataFrame, results: pd.DataFrame | None = None,
                        max_I: float = 0.02) -> list[dict[str, object]]:
    """The transient runs :func:`fit_transients` leaves out, each with why: with a results
    table (and its ``I``), a run whose steady row has ``I > max_I`` (not quasi-static) or
    that has no row there (its I is unknown).

    >>> tr = pd.DataFrame({"run_id": ["a", "b", "c"]})
    >>> res = pd.DataFrame({"run_id": ["a", "b"], "I": [0.01, 0.05]})
    >>> [(r["run_id"], r["reason"][:26]) for r in left_out_transients(tr, res)]
    [('b', 'I = 0.05 > 0.02: not quasi'), ('c', 'no row of the results tabl')]
    """
    if results is None or "I" not in results:
        return []
    out = []
    for run_id in sorted(set(tr["run_id"])):
        rows = results[results["run_id"] == run_id]
        if not len(rows):
            out.append({"run_id": run_id, "reason": "no row of the results table (its I is "
                        "unknown): the 3b-6 fit needs a quasi-static run"})
        elif not (rows["I"] <= max_I).any():
            out.append({"run_id": run_id, "reason": f"I = {float(rows['I'].min()):.3g} > "
                        f"{max_I:g}: not quasi-static"})
    return out


def fit_transients(tr: pd.DataFrame, results: pd.DataFrame | None = None,
                   max_I: float = 0.02,
                   b_over_a: float = B_OVER_A_PAPER) -> list[dict[str, object]]:
    """eq. 3b-6 on the quasi-static runs (``I <= max_I`` in ``results``, or all runs); per
    run the fit and the strain conversion used. The others: :func:`left_out_transients`."""
    skip = {r["run_id"] for r in left_out_transients(tr, results, max_I)}
    rows = []
    for run_id, g in tr.groupby("run_id"):
        if run_id in skip:
            continue
        g = g.sort_values("strain")
        scale, source = _strain_scale(run_id, results)
        eps = g["strain"].to_numpy() * scale
        row: dict[str, object] = {"run_id": run_id, "phi": float(g["phi"].iloc[0]),
                                  "shear_rate_measured": float(g["shear_rate_measured"].iloc[0]),
                                  "strain_scale": scale, "strain_source": source}
        try:
            r = fit_transient_gsh(eps, g["P"], g["sigma_s"], b_over_a,
                                  label=f"3b-6 transient, run {run_id}")
            r.report["B_over_E"] = r.params["B"] / float(g["youngs_modulus"].iloc[0])
            r.report["strain_source"] = source
            row["fit"] = r
        except FitError as exc:
            row["fit"] = exc
        rows.append(row)
    return rows
