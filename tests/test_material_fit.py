"""A fitted material (issue 14 item 2): ``workbench fit --material`` writes ``material.toml``
with what a sweep determines; tested on 'DEM' tables made by gsh_model from a known material,
so that every determined coefficient can be checked against the truth (in the gauge
``f(rho_ref) = 1`` the fit uses), the undetermined ones are absent, and the file runs in a
``workbench gsh`` scene."""

from __future__ import annotations

import json
import tomllib

import numpy as np
import pandas as pd
import pytest
from gsh_tables import (  # noqa: I001  (the tests' own helper module)
    RHO_P,
    RHO_REF,
    cessation_table,
    no_plots,
    steady_table,
    tapping_table,
    transient_table,
)

import gsh_model
from comparisons import report
from comparisons.material_fit import (
    ASSUMED,
    DETERMINED,
    NOT_DETERMINED,
    fit_material,
    write_material,
)
from gsh_model import Material, MaterialError, critical_state, protocols, simulate_homogeneous
from workbench.cli import main

#: phi_lp 0.585, phi_cp 0.632: a compaction over 30 taps that fixes phi_bar (test_fits_gsh)
TRUE = Material.default().replace(B0=1e6, lam=60.0, lam1=15.0, Delta_c=0.05,
                                  rho_lp=0.585 * 2500.0, rho_cp=0.632 * 2500.0)


def _steady(m, phis=(0.59, 0.6, 0.61), rates=(1.0, 10.0, 50.0, 150.0, 300.0), rel=0.003,
            seed=0):
    return steady_table(m, [("tr" if (phi, v) == (0.6, rates[0]) else f"r{phi}-{v}", phi, v)
                            for phi in phis for v in rates], rel, seed)


def _transient(m, noise=0.01, seed=1):
    return transient_table(m, "tr", 0.3, noise, seed)


def _cessation(m, v_s0=4.0, seed=2):
    """The walls stop at steady shear at v_s0: gsh_model integrates the cessation."""
    return cessation_table(m, "c", v_s0, seed)


def _tapping(m, seed=3):
    return tapping_table(m, "t", seed)


@pytest.fixture(scope="module")
def fitted(tmp_path_factory):
    out = tmp_path_factory.mktemp("fits")
    tables = {"results": _steady(TRUE), "transients": _transient(TRUE),
              "cessation": _cessation(TRUE), "tapping": _tapping(TRUE)}
    with no_plots():   # tested in test_plots (slow)
        summary = report.run_fits(tables, out)
    files = write_material(summary, RHO_P, out)
    return summary, out, files


def _truth():
    """The true coefficients in the fit's gauge f(rho_ref) = 1: T_g' = T_g / f_ref, so
    lam, lam1, R_T, eta1 scale by f_ref and b by f_ref^2."""
    f = TRUE.f(RHO_REF)
    return {"rho_cp": TRUE.rho_cp, "rho_lp": TRUE.rho_lp, "B0": TRUE.B0,
            "Delta_c": TRUE.Delta_c, "lam": TRUE.lam * f, "lam1": TRUE.lam1 * f,
            "R_T": TRUE.R_T * f, "eta1": TRUE.eta1 * f, "b_ref": TRUE.b(RHO_REF) * f * f}


def test_every_determined_coefficient_is_the_generating_one(fitted):
    summary, out, _ = fitted
    params = fit_material(summary, RHO_P)
    # one realisation: within 3 standard errors (coverage is measured in test_fits_gsh)
    for name, truth in _truth().items():
        p = params[name]
        assert p.status in (DETERMINED, "derived"), (name, p)
        assert abs(p.value - truth) <= 3 * p.error, (name, truth, p)
        assert p.low < p.value < p.high, (name, p)
    # rho_lp is resolved by 100 taps from below phi_lp (+- 0.25 %; 30 taps from above it gave
    # +- 17 %, an interval reaching phi_bar < 0, not determined now: test_material_densities);
    # B0's error carries the B_shape error (the interval is the linearised one); Delta_c, fixed
    # by the transient alone, has its profile interval
    assert params["rho_lp"].error < 0.01 * params["rho_lp"].value
    assert params["B0"].interval == "linearised"
    (tr,) = summary["transients"]   # B0's relative error: the transient's B's and B_shape's
    assert params["B0"].error / params["B0"].value > 1.02 * tr["B_err"] / tr["B"]
    assert params["Delta_c"].interval == "profile likelihood"
    # one Gamma: rho_lp's and rho_cp's intervals are the compaction fit's profile intervals
    (tap,) = summary["compaction"]
    for name, key in (("rho_lp", "phi_lp"), ("rho_cp", "phi_cp")):
        assert params[name].interval == "profile likelihood"
        assert (params[name].low, params[name].high) == pytest.approx(
            (tap[f"{key}_lo"] * RHO_P, tap[f"{key}_hi"] * RHO_P))
    assert all(tap[f"{k}_{end}"] is not None for k in ("phi_bar", "phi_lp", "phi_cp",
                                                        "log10_kappa") for end in ("lo", "hi"))


def test_several_gammas_average_rho_lp_with_the_linearised_interval(fitted):
    summary, _, _ = fitted
    two = dict(summary, compaction=[dict(summary["compaction"][0], gamma=g) for g in (2, 4)])
    p = fit_material(two, RHO_P)["rho_lp"]
    assert p.interval == "linearised" and "weighted mean of 2 Gammas" in p.note
    assert "profile ones in 98-99 %" in p.note
    p = fit_material(two, RHO_P)["rho_cp"]
    assert p.interval == "linearised" and "weighted mean of 2 Gammas" in p.note
    assert "profile ones in 91-96 %" in p.note


def test_the_table_says_what_is_assumed_and_what_is_not_determined(fitted):
    summary, out, _ = fitted
    table = pd.read_csv(out / "identifiability.csv")
    status = dict(zip(table["name"], table["status"], strict=True))
    assert status["B_over_A"] == ASSUMED and status["f"] == ASSUMED
    for name in ("b0", "b1", "xi_T"):
        assert status[name] == NOT_DETERMINED
    # b(rho)'s exponent a from e_p / c_T at the three densities (truth: the generating
    # material's a); how b_ref splits between b0 and b1 is not resolved there
    a = fit_material(summary, RHO_P)["a"]
    assert status["a"] == DETERMINED and abs(a.value - TRUE.a) <= 3 * a.error, (a.value, a.error)
    needs = dict(zip(table["name"], table["note"], strict=True))
    assert "both or neither" in needs["b0"]
    assert "T_g gradient" in needs["xi_T"]
    md = (out / "identifiability.md").read_text()
    assert "| xi_T | not determined |" in md and "B/A = 1.667" in md
    data = tomllib.loads((out / "material.toml").read_text())
    # what the data cannot support is absent from [material], never a default
    assert not {"b0", "b1", "xi_T"} & set(data["material"]) and "a" in data["material"]
    assert data["parameters"]["xi_T"]["status"] == NOT_DETERMINED
    assert data["parameters"]["Delta_c"]["interval"] == "profile likelihood"
    assert data["material"]["B_over_A"] == pytest.approx(5 / 3)


def test_the_material_loads_names_what_it_lacks_and_runs_in_a_scene(fitted, tmp_path, capsys):
    summary, out, _ = fitted
    with pytest.raises(MaterialError, match=r"lacks \['b0', 'b1', 'xi_T'\].*T_g gradient"):
        Material.from_toml(out / "material.toml")
    b_ref = fit_material(summary, RHO_P)["b_ref"].value
    # the scene fills what the sweep did not determine, keeping b(rho_ref) (the gauge)
    fill = {"b0": 0.0, "b1": b_ref * RHO_REF, "a": 0.5, "xi_T": 0.0}
    m = Material.from_toml(out / "material.toml", **fill)
    assert m.f(RHO_REF) == pytest.approx(1.0, rel=1e-9)
    assert m.Delta_c == pytest.approx(TRUE.Delta_c, rel=0.05)
    scene = tmp_path / "scene.toml"
    scene.write_text(
        f'[material]\nfile = "{out / "material.toml"}"\n'
        + "".join(f"{k} = {v!r}\n" for k, v in fill.items())
        + '[protocol]\nkind = "shear_rate"\nv_s = 1.0\n'
        f"[initial]\nT_g = 1.0\nu_s = 0.0\nDelta = {0.3 * m.Delta_c!r}\nrho = {RHO_REF}\n"
        "[run]\nt_end = 2.0\nn_out = 50\n")
    assert main(["gsh", str(scene), "--out", str(tmp_path / "g"), "--json"]) == 0
    result = json.loads(capsys.readouterr().out)
    assert result["status"] == "finished"
    # the fitted material reproduces the generating one's critical state
    assert result["critical_state"]["Delta_c"] == pytest.approx(TRUE.Delta_c, rel=0.05)
    assert result["critical_state"]["P_c"] == pytest.approx(
        critical_state(TRUE, RHO_REF).P_c, rel=0.1)


def test_fit_command_writes_the_material(tmp_path, capsys):
    path = tmp_path / "results.csv"
    _steady(TRUE).to_csv(path, index=False)
    out = tmp_path / "fits"
    with no_plots():
        assert main(["fit", str(path), "--out", str(out), "--material"]) == 0
    assert "fitted material" in capsys.readouterr().out
    data = tomllib.loads((out / "material.toml").read_text())
    # steady shear alone: no transients, tapping or cessation
    assert data["parameters"]["B0"]["status"] == NOT_DETERMINED
    assert "transients" in data["parameters"]["B0"]["needs"]
    assert data["parameters"]["rho_cp"]["status"] == NOT_DETERMINED
    assert data["parameters"]["eta1"]["status"] == DETERMINED


def test_gsh_cooling_fit_covers_the_cessation_gsh_model_integrates():
    """R_T's observable: the GSH cooling fit's tau = 1 / (R_T T_g0) and T0 = b T_g0^2 / 3 on
    cessations integrated by gsh_model (5 % multiplicative noise on T_k), 2-sigma coverage
    >= 90 % in 200 trials (measured 93.5 % for tau; the fits are cheap, and 50 trials left
    too few misses to tell 90 % from 95 %: one seed's first 50 cover tau 88 %)."""
    from comparisons.cooling import fit_cooling_gsh

    v_s0 = 4.0
    cs = critical_state(TRUE, RHO_REF)
    t = np.r_[0.0, np.geomspace(1e-3, 30.0, 60)] / (TRUE.R_T * cs.f * v_s0)
    res = simulate_homogeneous(TRUE, protocols.cessation(), float(t[-1]),
                               {"T_g": cs.f * v_s0, "u_s": cs.u_c, "Delta": cs.Delta_c,
                                "rho": RHO_REF}, rtol=1e-10, t_eval=t)
    clean = gsh_model.thermo.kinetic_temperature(TRUE.b(RHO_REF), res.T_g)
    truth = {"tau": 1.0 / (TRUE.R_T * cs.f * v_s0),
             "T0": TRUE.b(RHO_REF) * (cs.f * v_s0) ** 2 / 3.0}
    rng = np.random.default_rng(5)
    fits = [fit_cooling_gsh(res.t, clean * np.exp(0.05 * rng.normal(size=t.size)))
            for _ in range(200)]
    for k, v in truth.items():
        cover = np.mean([abs(r.params[k] - v) <= 2 * r.errors[k] for r in fits])
        assert cover >= 0.9, (k, cover)


def test_an_unresolved_lam_says_what_would_determine_it(fitted):
    """A transient's lambda f with an error larger than half its value is not determined, and
    its note says what run would determine it (the gauge sentence overwrote it)."""
    summary, _, _ = fitted
    tr = [dict(t, lambda_f_err=10 * t["lambda_f"]) for t in summary["transients"]]
    p = fit_material(dict(summary, transients=tr), RHO_P)["lam"]
    assert p.status == NOT_DETERMINED
    assert "do not resolve it" in p.note and "start-up transients" in p.note, p.note
