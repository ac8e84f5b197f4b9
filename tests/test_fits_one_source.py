"""One source of the physics: every GSH law the fits use is a call of ``gsh_model``, so a
change to the model (a coefficient, a formula) reaches the fits; a results table with the
documented columns fits, and a missing column is one clear error."""

from __future__ import annotations

import re
from pathlib import Path
from unittest import mock

import numpy as np
import pandas as pd
import pytest

import gsh_model
from comparisons import columns, compaction, cooling, report, rheology, transients
from comparisons.columns import REQUIRED, WITH_ERRORS, TableError, check_table
from comparisons.gsh_laws import gsh_mu_of_Ihat, stresses_3b6
from gsh_model import Material, critical_state, protocols, simulate_homogeneous

ROOT = Path(__file__).resolve().parents[1]


def _steady_table(material: Material, phis=(0.59, 0.6, 0.61), rates=(1, 4, 16, 64, 128),
                  rel=0.005, seed=0) -> pd.DataFrame:
    """Steady shear 'DEM' rows made by gsh_model: eq. 27 at each density, T_k = b T_g^2/3."""
    rng = np.random.default_rng(seed)
    rows = []
    for phi in phis:
        rho = 2500.0 * phi
        cs = critical_state(material, rho)
        for v in rates:
            P, S = cs.P(v), cs.sigma_s(v)
            tk = float(gsh_model.thermo.kinetic_temperature(material.b(rho), cs.T_g(v)))
            inertial = np.sqrt(2) * v * 0.002 / np.sqrt(P / 2500.0)
            vals = {"P": P, "sigma_s": S, "tau": S / np.sqrt(2), "mu": S / P / np.sqrt(2),
                    "T_k": tk, "I": inertial, "phi": phi, "shear_rate_measured": np.sqrt(2) * v}
            row = {"run_id": f"r{phi}-{v}", "kind": "simple_shear", "phi_target": phi, "d": 0.002,
                   "rho_p": 2500.0, "friction": 0.5, "restitution": 0.5}
            for k, x in vals.items():
                e = rel * abs(x) if k != "phi" else 1e-4
                row[k], row[f"{k}_err"] = x + (rng.normal() * e if k in ("P", "sigma_s", "mu",
                                                                         "T_k") else 0.0), e
            rows.append(row)
    return columns.check(pd.DataFrame(rows))


def _transient_table(material: Material, rho=1500.0, noise=0.01, seed=1) -> pd.DataFrame:
    cs = critical_state(material, rho)
    t_end = 8 / (material.lam1 * cs.f)
    res = simulate_homogeneous(material, protocols.shear_rate(1.0), t_end,
                               {"T_g": cs.f, "u_s": 0.0, "Delta": 0.3 * cs.Delta_c, "rho": rho},
                               rtol=1e-10, t_eval=np.linspace(0, t_end, 100))
    rng = np.random.default_rng(seed)
    return pd.DataFrame({"run_id": "tr", "phi": rho / 2500.0, "shear_rate_measured": np.sqrt(2),
                         "strain": np.sqrt(2) * res.t,  # nominal gamma_dot t; eps_s = t here
                         "P": res.P * (1 + noise * rng.normal(size=res.t.size)),
                         "sigma_s": res.sigma_s * (1 + noise * rng.normal(size=res.t.size)),
                         "youngs_modulus": 1e7})


def _cessation_table() -> pd.DataFrame:
    t = np.r_[0.0, np.geomspace(1e-4, 0.1, 60)]
    return pd.DataFrame({"run_id": "c", "phi": 0.6, "shear_rate_measured": 10.0, "t_s": t,
                         "T_k": 1e-3 / (1 + t / 2e-3) ** 2})


def _tapping_table() -> pd.DataFrame:
    n = np.arange(31.0)
    phi = gsh_model.compaction.packing_after_taps(n, 0.585, 0.632, 0.59, 30.0, 1e-6)
    return pd.DataFrame({"run_id": "t", "gamma": 2.0, "tap": n, "phi": phi,
                         "P_base": 20.0, "youngs_modulus": 1e7})


#: (gsh_model module, function) -> the comparisons entry points that must reach it
CALLS = {
    (gsh_model.critical, "steady_pressure"): lambda d: rheology.fit_per_phi(d["results"]),
    (gsh_model.critical, "steady_shear_stress"): lambda d: rheology.fit_per_phi(d["results"]),
    (gsh_model.critical, "steady_T_g"): lambda d: rheology.fit_per_phi(d["results"]),
    (gsh_model.thermo, "kinetic_temperature"): lambda d: rheology.fit_per_phi(d["results"]),
    (gsh_model.critical, "mu_of_I_hat"): lambda d: (rheology.fit_mu(d["results"]),
                                                    rheology.fit_mu_hat(
                                                        d["results"],
                                                        rheology.fit_per_phi(d["results"]))),
    (gsh_model.closed_forms, "approach_3b6"): lambda d: transients.fit_transients(
        d["transients"]),
    (gsh_model.thermo, "elastic_pressure"): lambda d: transients.fit_transients(
        d["transients"]),
    (gsh_model.thermo, "elastic_shear_stress"): lambda d: transients.fit_transients(
        d["transients"]),
    (gsh_model.closed_forms, "cessation_T_g"): lambda d: cooling.fit_cessation(d["cessation"]),
    (gsh_model.compaction, "packing_after_taps"): lambda d: compaction.fit_tapping(
        d["tapping"]),
    (gsh_model.compaction, "phi_lp_of"): lambda d: compaction.fit_tapping(d["tapping"]),
    (gsh_model.compaction, "phi_bar"): lambda d: compaction.fit_tapping(d["tapping"]),
}


@pytest.fixture(scope="module")
def tables():
    m = Material.default()
    return {"results": _steady_table(m), "transients": _transient_table(
        m.replace(B0=1e6, lam=60.0, lam1=15.0, Delta_c=0.05)),
        "cessation": _cessation_table(), "tapping": _tapping_table()}


@pytest.mark.parametrize("target", list(CALLS), ids=lambda t: f"{t[0].__name__}.{t[1]}")
def test_each_gsh_law_of_the_fits_is_a_call_of_gsh_model(target, tables):
    module, name = target
    with mock.patch.object(module, name, wraps=getattr(module, name)) as spy:
        CALLS[target](tables)
    assert spy.call_count > 0, f"the fits never called {module.__name__}.{name}"


def test_a_changed_formula_in_gsh_model_reaches_the_fits(tables):
    """Replace eq. gsh-mu in gsh_model by another law: data made with the new law are fitted
    exactly by the comparisons' gsh-mu (and not by the old law)."""
    def other_law(I_hat, mu1, mu2):
        return mu1 + (mu2 - mu1) * np.sqrt(I_hat)

    i_hat = np.linspace(0.01, 0.8, 15)
    with mock.patch.object(gsh_model.critical, "mu_of_I_hat", other_law):
        y = other_law(i_hat, 0.4, 0.9)
        from comparisons.fitting import fit
        r = fit(gsh_mu_of_Ihat, i_hat, y, np.full(15, 1e-4), p0=[0.3, 0.7], names=["mu1", "mu2"])
    assert r.params["mu1"] == pytest.approx(0.4, abs=1e-8)
    assert r.params["mu2"] == pytest.approx(0.9, abs=1e-8)
    old = fit(gsh_mu_of_Ihat, i_hat, y, np.full(15, 1e-4), p0=[0.3, 0.7], names=["mu1", "mu2"])
    assert old.chi2_red > 100


def test_a_changed_material_coefficient_is_followed_by_the_3b6_fit():
    """B/A = 2.5 instead of the paper's 5/3: the fit's law at the true parameters equals the
    transient gsh_model integrates for that material (to the fluid-pressure and viscous terms
    the closed form leaves out, < 1e-3), and fitting with the changed coefficient recovers the
    material's B(rho) and Delta_c, which the paper's 5/3 does not."""
    m = Material.default().replace(B0=1e6, lam=60.0, lam1=15.0, Delta_c=0.05, B_over_A=2.5)
    rho = 1500.0
    cs = critical_state(m, rho)
    tr = _transient_table(m, rho, noise=0.0)
    eps = tr["strain"].to_numpy() / np.sqrt(2)
    p, s = stresses_3b6(eps, m.B(rho), m.B_over_A, cs.Delta_c, 0.3 * cs.Delta_c,
                        m.lam * cs.f, m.lam1 * cs.f)
    assert np.max(np.abs(p / tr["P"] - 1)) < 1e-3
    assert np.max(np.abs(s[1:] / tr["sigma_s"][1:] - 1)) < 1e-3
    noisy = _transient_table(m, rho, noise=0.01)
    follows = transients.fit_transient_gsh(eps, noisy["P"], noisy["sigma_s"], m.B_over_A)
    paper = transients.fit_transient_gsh(eps, noisy["P"], noisy["sigma_s"], 5 / 3)
    for name, truth in (("B", m.B(rho)), ("Delta_c", cs.Delta_c)):
        assert abs(follows.params[name] - truth) <= 3 * follows.errors[name], name
        assert abs(paper.params[name] - truth) > 5 * paper.errors[name], name


def test_no_gsh_constant_is_written_in_comparisons():
    """The numbers of the model live in gsh_model: B/A = 5/3, the exponent 0.15 of B(rho),
    the 20/9 and 11/9 of rho_bar (eq. 2b-4) and their inverse 9/20, the 1/3 of T_k."""
    pattern = re.compile(r"5(\.0)?\s*/\s*3|\b0\.15\b|\b0\.45\b|\b20(\.0)?\s*\*|\b11(\.0)?\s*\*"
                         r"|B_OVER_A\s*=")
    hits = [f"{p.name}:{i}: {line.strip()}" for p in (ROOT / "comparisons").glob("*.py")
            for i, line in enumerate(p.read_text().splitlines(), 1) if pattern.search(line)]
    assert hits == []


def _minimal(df: pd.DataFrame) -> pd.DataFrame:
    return df[REQUIRED + [f"{c}_err" for c in WITH_ERRORS]].copy()


def test_a_table_with_the_required_columns_fits(tmp_path, tables):
    """Only the documented required columns (no phi_target, v_s, mu_s, engine, ...): the
    report runs, also when called without columns.check."""
    summary = report.run_fits({"results": _minimal(tables["results"])}, tmp_path / "a")
    assert summary["rheology"]["n_runs"] == len(tables["results"])
    assert len(summary["bagnold"]) == 3


def test_a_missing_column_is_one_clear_error(tmp_path, tables):
    bad = _minimal(tables["results"]).drop(columns=["T_k_err", "friction"])
    with pytest.raises(TableError) as info:
        report.run_fits({"results": bad}, tmp_path / "b")
    assert "T_k_err" in str(info.value) and "friction" in str(info.value)
    assert not (tmp_path / "b").exists()
    with pytest.raises(TableError, match=r"\['T_k'\]"):
        check_table("cessation", tables["cessation"].drop(columns=["T_k"]))


@pytest.mark.parametrize("edit, expect", [
    (lambda t: t.iloc[:0], "results table has no rows"),
    (lambda t: t.assign(P=t["P"].astype(object).where(t.index != 0, "abc")),
     "column 'P': not a number in run(s)"),
    (lambda t: t.assign(P=t["P"].where(t.index != 0, -5.0)),
     "column 'P' [Pa]: allowed 0 < value; run(s)"),
    (lambda t: t.assign(P_err=t["P_err"].where(t.index != 0, -1.0)),
     "column 'P_err': allowed 0 <= value (an error)"),
    (lambda t: t.assign(phi=t["phi"].where(t.index != 0, 1.5)),
     "column 'phi': allowed 0 < value <= 0.74"),
    (lambda t: t.assign(restitution=1.2), "column 'restitution': allowed 0 < value <= 1"),
])
def test_bad_values_in_a_results_table_are_one_line_naming_column_and_range(
        tmp_path, tables, capsys, edit, expect):
    """A results table whose values no run can have: ``workbench fit`` exits 2 with one line
    naming the column, its allowed range and the run, before any fit (they raised
    numpy/scipy errors, or fitted phi = 1.5, review of 2026-12-24)."""
    from workbench.cli import main

    path = tmp_path / "bad.csv"
    edit(_minimal(tables["results"])).to_csv(path, index=False)
    assert main(["fit", str(path), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and expect in err[0] and "Traceback" not in err[0], err
    assert not (tmp_path / "out").exists()


def test_an_empty_results_file_is_one_line(tmp_path, capsys):
    from workbench.cli import main

    (tmp_path / "empty.csv").write_text("")
    assert main(["fit", str(tmp_path / "empty.csv")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "an empty file" in err[0], err
