"""``workbench fit``: tables, reports and plots from a results table and from real runs."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from comparisons.columns import TableError, check
from comparisons.models import mu_of_I
from workbench.cli import main


def synthetic_table(n=24, seed=1):
    rng = np.random.default_rng(seed)
    inertial = np.logspace(-3, 0, n)
    mu = mu_of_I(inertial, 0.38, 0.64, 0.28)
    phi = np.repeat([0.55, 0.58, 0.6], n // 3)
    rate = np.tile(np.logspace(0, 2, n // 3), 3)
    tk = 1e-6 * rate**2 * (1 + 0.02 * rng.normal(size=n))
    P = 100 + 0.01 * rate**2
    df = pd.DataFrame({"run_id": [f"r{i}" for i in range(n)], "kind": "simple_shear",
                       "phi": phi, "phi_target": phi, "shear_rate_measured": rate, "d": 0.002,
                       "rho_p": 2500.0, "friction": 0.5, "restitution": 0.5, "P": P,
                       "tau": mu * P, "sigma_s": np.sqrt(2) * mu * P,
                       "mu": mu * (1 + 0.01 * rng.normal(size=n)), "I": inertial,
                       "T_k": tk})
    for c in ("phi", "shear_rate_measured", "P", "tau", "sigma_s", "I"):
        df[f"{c}_err"] = 0.01 * np.abs(df[c])
    df["mu_err"] = 0.01 * mu
    df["T_k_err"] = 0.02 * tk
    return df


def test_fit_command_writes_tables_reports_and_plots(tmp_path, capsys):
    path = tmp_path / "results.csv"
    synthetic_table().to_csv(path, index=False)
    out = tmp_path / "fits"
    assert main(["fit", str(path), "--out", str(out), "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    r = summary["rheology"]
    assert r["preferred"] == "mu_I" and r["aic_mu_I"] < r["aic_gsh"]
    assert r["mu1"] == pytest.approx(0.38, abs=0.02)
    assert len(summary["bagnold"]) == 3
    for b in summary["bagnold"]:
        assert abs(b["n"] - 2) < 3 * b["n_err"] + 0.05
    for p in summary["tables"] + summary["plots"]:
        assert (tmp_path / p).exists() or __import__("os").path.exists(p)
    table = pd.read_csv(out / "fits.csv")
    assert {"fit", "n_points", "chi2_red", "aic", "bic"} <= set(table.columns)
    assert "\\begin{tabular}" in (out / "fits.tex").read_text()


def test_incomplete_table_is_refused(tmp_path, capsys):
    df = synthetic_table().drop(columns=["T_k_err"])
    with pytest.raises(TableError, match="T_k_err"):
        check(df)
    path = tmp_path / "bad.csv"
    df.to_csv(path, index=False)
    assert main(["fit", str(path), "--out", str(tmp_path / "o")]) == 2


@pytest.mark.liggghts
def test_fit_on_real_runs(tmp_path, capsys):
    """Four short ci-shear runs at one volume fraction, collected from their job folders."""
    from workbench.runner import run_scene
    from workbench.scenes import load_scene

    for rate in (50.0, 100.0, 200.0, 400.0):
        run_scene(load_scene("ci-shear", {"protocol.shear_rate": rate, "protocol.strain": 5.0,
                                          "protocol.steady_strain": 1.5,
                                          "protocol.grow_steps": 4000,
                                          "protocol.relax_steps": 1500}),
                  progress=False, root=tmp_path / "runs")
    assert main(["fit", str(tmp_path / "runs"), "--out", str(tmp_path / "fits"),
                 "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["rheology"]["preferred"] in ("mu_I", "gsh")
    assert len(summary["bagnold"]) == 1 and summary["bagnold"][0]["n_err"] > 0
    assert (tmp_path / "fits" / "mu_vs_I.png").exists()


@pytest.mark.liggghts
def test_fit_on_real_cessation_and_tapping_runs(run_preset, tmp_path, capsys):
    """A runs directory with a shear-cessation run and a tapping run: the cooling exponent and
    both compaction laws are fitted and tabulated (reference values: GSH / Haff m = 2)."""
    ces = run_preset("ci-shear", {"protocol.cessation": True})
    tap = run_preset("ci-tap")
    # a runs directory of just these two jobs: the shared one also holds other tests' runs
    # (other engines and geometries, whose fits go to their own flow sections)
    runs = tmp_path / "runs"
    runs.mkdir()
    for s in (ces, tap):
        (runs / Path(s["job_dir"]).name).symlink_to(s["job_dir"], target_is_directory=True)
    out = tmp_path / "fits"
    assert main(["fit", str(runs), "--out", str(out), "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    cool = {c["run_id"]: c for c in summary["cooling"]}[ces["hash"][:12]]
    assert cool["m"] is not None and cool["m_err"] > 0
    # a dense frictional packing cools roughly like a granular gas: m of order 2
    assert 1.0 < cool["m"] < 4.0
    comp = summary["compaction"]
    assert any(c["gamma"] == tap["gamma"] for c in comp)
    for name in ("cooling", "compaction"):
        table = pd.read_csv(out / f"{name}.csv")
        assert len(table) >= 1 and ("aic" in table.columns or "error" in table.columns)
    for plot in ("T_k_cessation.png", "phi_vs_taps.png"):
        assert (out / plot).exists()


def test_seeded_replicas_enter_the_fits_as_one_point_with_their_spread(tmp_path, capsys):
    base = synthetic_table(n=12, seed=3)
    rng = np.random.default_rng(4)
    reps = []
    for k in range(3):  # three seeds per point, scattered by 5 % (block errors say 1 %)
        t = base.copy()
        t["run_id"] = t["run_id"] + f"s{k}"
        t["replica_group"] = base["run_id"]
        t["P"] = t["P"] * (1 + 0.05 * rng.normal(size=len(t)))
        reps.append(t)
    table = pd.concat(reps, ignore_index=True)
    path = tmp_path / "results.csv"
    table.to_csv(path, index=False)
    assert main(["fit", str(path), "--out", str(tmp_path / "fits"), "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["replica_groups_averaged"] == 12
    assert summary["rheology"]["n_runs"] == 12
    from comparisons.columns import replica_means

    avg, _ = replica_means(check(table))
    g = table[table["replica_group"] == base["run_id"][0]]
    row = avg[avg["replica_group"] == base["run_id"][0]].iloc[0]
    # the spread of the seeds, not the 1 % block errors, sets the error of the mean
    assert row["P_err"] == pytest.approx(g["P"].std(ddof=1) / np.sqrt(3))


def test_the_aic_of_the_law_that_fitted_is_reported_when_the_other_could_not_fit():
    """Three runs: mu(I) (3 parameters) cannot be fitted, GSH's mu1 + c2 I^2 can; its AIC is
    still reported (it was None beside a preferred 'gsh')."""
    from comparisons.rheology import fit_mu

    out = fit_mu(synthetic_table(n=24, seed=2).iloc[[2, 10, 20]])
    assert not isinstance(out["fits"]["mu_I"], __import__("comparisons").FitResult)
    assert out["preferred"] == "gsh"
    assert out["aic_gsh"] == out["fits"]["gsh"].aic and "aic_mu_I" not in out
