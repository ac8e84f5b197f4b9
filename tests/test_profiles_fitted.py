"""1-D profiles with a fitted material (comparisons.profiles_fitted, ``workbench profiles``).

References: the plain comparison with a full gsh_model.Material (comparisons.profiles), which
a fitted material that determines every coefficient must reproduce; the definition of
``xi_T = ell sqrt|1 - r|`` at a fixed shape (an undetermined coefficient counts only if moving
it moves ``r``, checked here by evaluating ``r`` directly); the real profile of a baseline job
(tests/golden/profiles_1d, no DEM run here) and a material.toml that the real fit chain writes
from gsh_model-made tables."""

from __future__ import annotations

import math
import shutil
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from gsh_tables import RHO_P, no_plots, steady_table, tapping_table  # noqa: I001

from comparisons import profiles as pr
from comparisons import report
from comparisons.fitted_material import COEFFICIENTS, FittedMaterial
from comparisons.material_fit import write_material
from comparisons.profiles_fitted import compare_fitted, densities
from gsh_model import Material
from workbench import open_job
from workbench.cli.main import main
from workbench.examples import example_shear_job
from workbench.pipeline import profiles_1d as p1d

FIXTURE = Path(__file__).parent / "golden" / "profiles_1d" / "ci-shear-a95e78e78761"
RUN_ID = "a95e78e78761"
FULL = Material.default().replace(dilatancy_stress=False)


@pytest.fixture(scope="module")
def real():
    return p1d.read_profile(open_job(FIXTURE), errors=FIXTURE / "profile_errors.csv")


def _fitted(drop=(), rel=1e-3) -> FittedMaterial:
    """FULL as a fitted material: every coefficient but ``drop`` determined, errors ``rel``."""
    vals = {n: getattr(FULL, n) for n in COEFFICIENTS if n not in drop}
    return FittedMaterial.from_values(vals, {n: rel * abs(v) for n, v in vals.items()},
                                      rho_p=RHO_P, rho_ref=1500.0)


def test_a_fitted_material_that_determines_everything_gives_the_plain_comparison(real):
    """Same r, xi_T and phi(y) as compare_profile with the Material itself; the phi(y) z-scores
    carry the material's predictive error on top of the DEM's, so they can only shrink."""
    plain = pr.compare_profile(real, FULL)
    fc = compare_fitted(real, _fitted())
    row, ref = fc.row(), plain.row()
    assert fc.comparison.r == pytest.approx(plain.r, rel=1e-12)
    assert row["xi_T_d"] == pytest.approx(ref["xi_T_d"], rel=1e-9)
    assert row["xi_T_status"] == "determined" and row["phi_status"] == "predicted"
    np.testing.assert_allclose(fc.comparison.phi_pred, plain.phi_pred, rtol=1e-9)
    assert np.all(np.abs(fc.phi.z) <= np.abs(plain.z_phi) + 1e-12)
    assert 0.9 * ref["z_rms_phi"] < row["z_rms_phi"] <= ref["z_rms_phi"]
    assert row["material"] == "" and row["vx_rms_rel"] == ref["vx_rms_rel"]


def test_an_undetermined_coefficient_that_moves_r_leaves_xi_T_not_determined(real):
    """Delta_c sets mu1 and so r: halved or doubled, it moves xi_T (at the fixed shape) by
    more than 0.1 of xi_T's error, so xi_T is not given; xi_T itself does not enter r, so
    leaving it undetermined leaves the fitted xi_T."""
    base = compare_fitted(real, _fitted())
    xi, dxi = base.comparison.xi_fit.params["xi_T"], base.comparison.xi_fit.errors["xi_T"]
    rho = real.meta["phi_mean"] * real.rho_p
    fm = _fitted(drop=("Delta_c",))
    alt = fm.material(densities(real), {"Delta_c": 2.0})
    r_alt = pr.stress_ratio(alt, rho, real.P, real.sigma_s, real.shear_rate)
    moved = xi * math.sqrt(abs(1 - r_alt) / abs(1 - base.comparison.r))
    assert abs(moved - xi) > 0.1 * dxi    # the move the rule must see
    row = compare_fitted(real, fm).row()
    assert row["xi_T_status"] == "not determined" and math.isnan(row["xi_T_d"])
    assert "Delta_c" in row["xi_T_error"] and "needs Delta_c: " in row["xi_T_error"]
    assert math.isfinite(row["ell_d"])          # the material-free length stays
    kept = compare_fitted(real, _fitted(drop=("xi_T",))).row()
    assert kept["xi_T_status"] == "determined"
    assert kept["xi_T_d"] == pytest.approx(base.row()["xi_T_d"], rel=1e-9)


def test_phi_y_not_predicted_where_its_rate_term_is_undetermined(real):
    """phi(y) solves P = P_c(rho) + e_p(rho) v_s(y)^2 with the middle pinned to the DEM; its
    variation across the gap is the rate term, whose b(rho_ref) = eta1 / (R_T rho_ref) in the
    fit's gauge: without R_T phi(y) is not predicted, its z-scores are NaN and the reason
    names R_T and the run that would fix it; v_x(y) needs no material."""
    row = compare_fitted(real, _fitted(drop=("R_T",))).row()
    assert row["phi_status"] == "not predicted"
    assert "(R_T)" in row["phi_reason"] and "cessation" in row["phi_reason"]
    assert math.isnan(row["z_rms_phi"]) and math.isnan(row["phi_rms_abs"])
    assert row["vx_rms_rel"] == pr.compare_profile(real, FULL).row()["vx_rms_rel"]


@pytest.fixture(scope="module")
def material_toml(tmp_path_factory):
    """A material.toml as ``workbench fit --material`` writes it, from gsh_model-made steady
    shear at three densities and a tapping run."""
    true = FULL.replace(B0=1e6, lam=60.0, lam1=15.0, Delta_c=0.05, a=0.3,
                        rho_lp=0.585 * RHO_P, rho_cp=0.632 * RHO_P)
    out = tmp_path_factory.mktemp("fits")
    points = [(f"r{phi}-{v}", phi, v) for phi in (0.59, 0.6, 0.61)
              for v in (1.0, 10.0, 50.0, 150.0, 300.0)]
    tables = {"results": steady_table(true, points, 0.003, 7), "tapping": tapping_table(true)}
    with no_plots():
        summary = report.run_fits(tables, out)
    write_material(summary, RHO_P, out)
    return out / "material.toml"


@pytest.fixture
def runs(tmp_path):
    """The baseline job and a Lees-Edwards stand-in (no walls: skipped, named)."""
    runs = tmp_path / "runs"
    shutil.copytree(FIXTURE, runs / f"ci-shear-{RUN_ID}")
    example_shear_job(runs, {"geometry.boundary": "lees_edwards", "numerics.engine": "lammps"})
    return runs


def test_workbench_profiles_compares_with_the_fitted_material(runs, material_toml, tmp_path,
                                                              capsys):
    """The command line: one line per run, the table with the material's path, the same
    material-free length as run_profiles without a material; the errors are cached."""
    out = tmp_path / "prof"
    cache = out / "profile_errors" / f"{RUN_ID}.b8.csv"
    cache.parent.mkdir(parents=True)
    shutil.copy(FIXTURE / "profile_errors.csv", cache)  # the job has no dump here
    assert main(["profiles", str(runs), "--material", str(material_toml),
                 "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert RUN_ID in text and "ell = " in text and "xi_T" in text and "phi(y)" in text
    assert "skipped (not plane shear between walls): " in text
    table = pd.read_csv(out / "profiles_1d.csv")
    assert list(table["run_id"].astype(str)) == [RUN_ID]
    assert table["material"][0] == str(material_toml)
    plain = p1d.run_profiles([runs / f"ci-shear-{RUN_ID}"], tmp_path / "plain",
                             errors={RUN_ID: FIXTURE / "profile_errors.csv"})
    assert table["ell_d"][0] == pytest.approx(plain["rows"][0]["ell_d"], rel=1e-12)
    assert set(table["xi_T_status"]) <= {"determined", "not determined"}


def test_workbench_profiles_refuses_bad_input_in_one_line(runs, material_toml, tmp_path,
                                                          capsys):
    """A missing material, a folder, a --select key no job has, a runs folder without a
    wall-shear job: one line each, exit 2, before any profile is read."""
    (tmp_path / "empty").mkdir()
    cases = [
        (["--material", str(tmp_path / "nope.toml")], "no such material file"),
        (["--material", str(material_toml.parent)], "a folder; give one flow's"),
        (["--material", str(material_toml), "--select", "protocol.shear_rat=8"],
         "closest: protocol.shear_rate"),
    ]
    for extra, message in cases:
        assert main(["profiles", str(runs), *extra, "--out", str(tmp_path / "o")]) == 2
        err = capsys.readouterr().err.strip()
        assert message in err and "\n" not in err and "Traceback" not in err
    assert not (tmp_path / "o").exists()
    le = tmp_path / "le"
    example_shear_job(le, {"geometry.boundary": "lees_edwards", "numerics.engine": "lammps"})
    assert main(["profiles", str(le), "--material", str(material_toml)]) == 2
    err = capsys.readouterr().err.strip()
    assert "no selected finished job is plane shear between walls" in err and "\n" not in err


def test_a_sweep_report_folder_compares_that_sweeps_jobs_only(runs, material_toml, tmp_path):
    """RUNS may be a sweep's report folder: its sweep.json's finished/cached jobs, not every
    job of the runs directory (another wall-shear job there is left alone)."""
    import json

    other = example_shear_job(runs, {"protocol.shear_rate": 77.0})
    report_dir = tmp_path / "report-x"
    report_dir.mkdir()
    (report_dir / "sweep.json").write_text(json.dumps({"runs": str(runs), "jobs": [
        {"path": str(runs / f"ci-shear-{RUN_ID}"), "state": "cached"},
        {"path": str(other), "state": "failed"}]}))
    out = tmp_path / "prof"
    cache = out / "profile_errors" / f"{RUN_ID}.b8.csv"
    cache.parent.mkdir(parents=True)
    shutil.copy(FIXTURE / "profile_errors.csv", cache)
    res = p1d.profiles_of_runs(report_dir, material_toml, out)
    assert [r["run_id"] for r in res["rows"]] == [RUN_ID] and res["skipped"] == []
    every = p1d.profiles_of_runs(runs, material_toml, tmp_path / "all")
    assert {r["run_id"] for r in every["rows"]} == {RUN_ID, other.name.rsplit("-", 1)[1]}
    # no cache there and no dump in either job: a row saying so, not a crash
    assert all("cannot read the particle dump" in r["error"] for r in every["rows"])
