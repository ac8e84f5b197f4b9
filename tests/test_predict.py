"""Predictions of held-out runs (issue 14 items 4 and 7). Synthetic round trip: 'DEM' tables
made by gsh_model from a known material (with noise and the columns comparisons/columns.py
requires) are fitted (run_fits + write_material); the material is recovered within its
errors; held-back runs of the same material are predicted within errors, and held-back runs
of another material are flagged. Then the command line's refusals, and one real small sweep
through fit -> material -> predict."""

from __future__ import annotations

import json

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

from comparisons import report
from comparisons.claims import verdicts
from comparisons.fitted_material import FittedMaterial
from comparisons.material_fit import fit_material, write_material
from comparisons.predict import predict_tables
from comparisons.predict_eval import NOT_PREDICTED, PREDICTED
from gsh_model import Material
from workbench.cli import main

#: the generating material; its b(rho) shape (a, b1/b0) differs from the placeholder's
#: (Material.default()), so that nothing predicted can lean on the placeholder's shape
TRUE = Material.default().replace(B0=1e6, lam=60.0, lam1=15.0, Delta_c=0.05, a=0.3,
                                  b1=3.0e-4, rho_lp=0.585 * RHO_P, rho_cp=0.632 * RHO_P)
#: the negative control: slower cooling and a different critical strain ratio
OTHER = TRUE.replace(R_T=TRUE.R_T * 0.5, lam=TRUE.lam * 1.5)


def _steady(m, points, rel=0.003, seed=0):
    return steady_table(m, points, rel, seed)


def _transient(m, run_id, d0_ratio, seed):
    return transient_table(m, run_id, d0_ratio, 0.01, seed)


def _cessation(m, run_id, v_s0, seed):
    return cessation_table(m, run_id, v_s0, seed)


def _tapping(m, seed=3):
    return tapping_table(m, "tap", seed)


FIT_POINTS = [("tr" if (phi, v) == (0.6, 1.0) else f"r{phi}-{v}", phi, v)
              for phi in (0.59, 0.6, 0.61) for v in (1.0, 10.0, 50.0, 150.0, 300.0)]
#: held back: a new slow rate at the gauge density, a phi between the fitted ones
HELD_POINTS = [("h-slow", 0.6, 3.0), ("h-between", 0.595, 20.0)]


def _held(m, tag, seed):
    steady = _steady(m, [(f"{tag}{rid}", phi, v) for rid, phi, v in HELD_POINTS] +
                     [(f"{tag}c", 0.6, 7.0)], seed=seed)
    return {"results": steady, "transients": _transient(m, f"{tag}h-slow", 0.6, seed + 1),
            "cessation": _cessation(m, f"{tag}c", 7.0, seed + 2)}


@pytest.fixture(scope="module")
def fitted(tmp_path_factory):
    out = tmp_path_factory.mktemp("fits")
    tables = {"results": _steady(TRUE, FIT_POINTS), "transients": _transient(TRUE, "tr", 0.3, 1),
              "cessation": _cessation(TRUE, "c", 4.0, 2), "tapping": _tapping(TRUE)}
    with no_plots():   # plots: tested in test_plots
        summary = report.run_fits(tables, out)
    write_material(summary, RHO_P, out)
    return summary, out, tables


def _truth():
    """The generating coefficients in the fit's gauge f(rho_ref) = 1 (test_material_fit)."""
    f = TRUE.f(RHO_REF)
    return {"rho_cp": TRUE.rho_cp, "rho_lp": TRUE.rho_lp, "B0": TRUE.B0,
            "Delta_c": TRUE.Delta_c, "lam": TRUE.lam * f, "lam1": TRUE.lam1 * f,
            "R_T": TRUE.R_T * f, "eta1": TRUE.eta1 * f, "a": TRUE.a}


def test_the_material_is_recovered_within_its_errors(fitted):
    """Truth: the generating material, in the gauge; one realisation, |z| <= 3 each."""
    summary, out, _ = fitted
    fm = FittedMaterial.from_toml(out / "material.toml")
    assert fm.rho_ref == pytest.approx(RHO_REF) and fm.rho_p == pytest.approx(RHO_P)
    assert sorted(fm.undetermined) == ["b0", "b1", "xi_T"]
    for name, truth in _truth().items():
        z = (fm.values[name] - truth) / fm.errors[name]
        assert abs(z) <= 3, (name, fm.values[name], truth, z)
    assert fit_material(summary, RHO_P)["rho_ref"].value == pytest.approx(RHO_REF)


def _by(preds):
    return {(p.run_id, p.quantity): p for p in preds}


def _scalars(preds):
    """The steady (scalar) predictions by (run, quantity): a run's start-up series of the
    same quantity does not shadow them."""
    return {(p.run_id, p.quantity): p for p in preds if not p.is_series}


def test_held_back_runs_of_the_same_material_are_predicted_within_errors(fitted):
    """Truth: runs gsh_model made from the generating material, not fitted."""
    _, out, tables = fitted
    fm = FittedMaterial.from_toml(out / "material.toml")
    held = _held(TRUE, "", 10)
    preds = predict_tables(fm, held, set(tables["results"]["run_id"]))
    got = _by([p for p in preds if not p.is_series])   # h-slow's start-up series: below
    # at the gauge density and a slow rate everything steady is determined by the material
    for q in ("P", "mu_s", "T_k"):
        p = got[("h-slow", q)]
        assert p.status == PREDICTED, (q, p.reason)
        assert abs(p.z[0]) < 3, (q, p.gsh, p.dem, p.z)
        assert p.gsh_err[0] > 0
    # between the fitted phi f(rho) depends on b(rho)'s shape: its exponent a is fitted (e_p /
    # c_T across the three densities) and the split of b_ref between b0 and b1 barely moves
    # f there, so mu_s is predicted too; T_k = eta1 v_s^2 / (3 R_T rho) does not depend on it
    p = got[("h-between", "mu_s")]
    assert p.status == PREDICTED and abs(p.z[0]) < 3, (p.reason, p.z)
    p = got[("h-between", "T_k")]
    assert p.status == PREDICTED and abs(p.z[0]) < 3
    # the time series: start-up stresses and cooling
    for key in (("h-slow", "mu_s"), ("c", "T_k_ratio"), ("c", "T_k")):
        series = [x for x in preds if (x.run_id, x.quantity) == key and x.is_series]
        assert series and series[0].status == PREDICTED, key
        z = series[0].z
        assert np.sqrt(np.mean(z**2)) < 2.0, (key, np.sqrt(np.mean(z**2)))
    # the ratio's normalisation (the steady T_k of the run) is one error common to every
    # point: it reaches the verdict's chi-square as such (claims_stats.predictions_chi2)
    ratio = next(x for x in preds if (x.run_id, x.quantity) == ("c", "T_k_ratio"))
    row = held["results"].set_index("run_id").loc["c"]
    assert ratio.info["common_rel_err"] == pytest.approx(row["T_k_err"] / row["T_k"])
    assert not any(p.info["in_fit"] for p in preds)


def test_the_held_back_runs_plots_show_every_quantity_with_their_text_inside(fitted):
    """The figures of the held-back runs (a start-up and a cessation, each with its steady
    window's scalars, and a steady run): one panel per series and one of the scalars, nothing
    outside the figure and no tick labels overlapping (comparisons.plotstyle.layout_problems,
    as tests/test_plots.py checks the fit figures)."""
    from comparisons.plotstyle import layout_problems, pyplot
    from comparisons.predict_plots import run_figure

    _, out, _ = fitted
    fm = FittedMaterial.from_toml(out / "material.toml")
    preds = predict_tables(fm, _held(TRUE, "", 10))
    panels = {"h-slow": 4, "c": 3, "h-between": 1}
    for run_id, n in panels.items():
        fig = run_figure(run_id, [p for p in preds if p.run_id == run_id])
        assert len(fig.axes) == n, run_id
        assert layout_problems(fig) == [], run_id
        series = [p for p in preds if p.run_id == run_id and p.is_series]
        for ax, p in zip(fig.axes, series, strict=False):   # a quick rise is not clipped
            lo, hi = ax.get_ylim()
            assert lo <= np.min(p.gsh) and hi >= np.max(p.gsh), (run_id, p.quantity)
        pyplot().close(fig)


def test_held_back_runs_of_another_material_are_flagged(fitted):
    """Negative control: the same protocols run by a material with half R_T and 1.5 lam."""
    _, out, _ = fitted
    fm = FittedMaterial.from_toml(out / "material.toml")
    got = {(p.run_id, p.quantity, p.is_series): p for p in
           predict_tables(fm, _held(OTHER, "x", 20))}
    assert abs(got[("xh-slow", "T_k", False)].z[0]) > 5   # T_k = eta1 v^2 / (3 R_T rho)
    assert abs(got[("xh-slow", "mu_s", False)].z[0]) > 5  # mu1 from u_c / Delta_c
    ratio = got[("xc", "T_k_ratio", True)]
    assert np.sqrt(np.mean(ratio.z**2)) > 5               # slower cooling


def test_a_dem_value_without_an_error_is_compared_without_a_z(fitted, tmp_path):
    """A held-out run whose results give T_k without an error (NaN) and P with a zero one:
    both are compared with GSH without a z, saying so (T_k was 'predicted' with z NaN, P as
    if the DEM were exact); mu_s, whose error is there, keeps its z; the run is left out of
    the verdicts that weigh by P's error, and the files and plots carry the rows."""
    from comparisons.predict_report import write_predictions
    from comparisons.predict_unscored import NO_DEM_ERROR, scored_rows

    summary, out, tables = fitted
    fm = FittedMaterial.from_toml(out / "material.toml")
    held = _held(TRUE, "", 10)
    res = held["results"]
    slow = res["run_id"] == "h-slow"
    res.loc[slow, "T_k_err"] = np.nan
    res.loc[slow, "P_err"] = 0.0
    preds = predict_tables(fm, held, set(tables["results"]["run_id"]))
    got = {(p.run_id, p.quantity): p for p in preds if not p.is_series}
    for q in ("T_k", "P"):
        p = got[("h-slow", q)]
        assert p.status == NO_DEM_ERROR and p.z is None, (q, p.status, p.reason)
        assert p.reason.startswith(f"no DEM error: the DEM gives no standard error for {q}")
        row = p.row()
        assert np.isfinite(row["gsh"]) and row["gsh_err"] > 0 and "z" not in row, row
    assert got[("h-slow", "mu_s")].status == PREDICTED
    assert got[("h-between", "T_k")].status == PREDICTED   # the other runs are untouched
    assert list(scored_rows(res)["run_id"]) == ["h-between", "c"]
    v = {x["claim"]: x for x in verdicts(summary, tables["results"], preds,
                                         scored_rows(res), fm)}
    assert "no DEM error" in v["T_k ~ T_g^2"]["verdict"]
    written = write_predictions(preds, [], tmp_path, plots=False)
    assert written["n_no_dem_error"] == 2
    rows = pd.read_csv(tmp_path / "predictions.csv", dtype={"run_id": str})
    bare = rows[rows["status"] == NO_DEM_ERROR]
    assert sorted(bare["quantity"]) == ["P", "T_k"] and bare["z"].isna().all()
    assert bare["gsh"].notna().all()
    assert "| no DEM error |" in (tmp_path / "predictions.md").read_text()


def test_verdicts_name_numbers_and_missing_runs(fitted):
    summary, out, tables = fitted
    fm = FittedMaterial.from_toml(out / "material.toml")
    held = _held(TRUE, "", 10)
    preds = predict_tables(fm, held, set(tables["results"]["run_id"]))
    v = {x["claim"]: x for x in verdicts(summary, tables["results"], preds, held["results"], fm)}
    # the generating law is GSH: eq. 27 predicts the held-out rate at phi 0.6 within errors
    assert v["eq. 27"]["status"] == "holds", v["eq. 27"]
    assert "eq. 27 chi2/dof = " in v["eq. 27"]["verdict"]
    assert v["Haff cooling"]["status"] == "holds", v["Haff cooling"]
    assert v["3b-6 approach"]["status"] == "holds", v["3b-6 approach"]
    assert v["T_k ~ T_g^2"]["status"] == "holds", v["T_k ~ T_g^2"]
    assert v["compaction"]["verdict"].endswith("(the dose per tap is not a material "
                                               "coefficient)")
    # this material's mu1 = pi_c/P_c depends on the density (f(rho) does): one gsh-mu across
    # the three fitted phi is inconsistent with the fitted runs' mu_s = sigma_s/P, and the
    # claim fails on them whatever the two held-out runs at phi 0.6 say
    m = v["mu(I_hat) vs mu(I)"]
    assert m["status"] == "fails" and "on the 15 fitted runs: gsh-mu in I_hat chi2/dof" in \
        m["verdict"], m
    # an exponent the harness did not validate decides nothing (it was 'holds')
    from comparisons.claims import haff
    unvalidated = {"cooling": [{"m_estimate": 1.4, "m": None, "m_verdict": "cannot decide",
                                "phi": 0.56, "z_m_vs_2": None}]}
    assert haff(unvalidated, [])["status"] == "undecided"
    # no data for a claim: it says so and names the runs
    none = {x["claim"]: x for x in verdicts(None, None, [], None)}
    assert none["Haff cooling"]["status"] == "too little data"
    assert "cessation" in none["Haff cooling"]["missing"]


@pytest.mark.parametrize("args, needle", [
    (["predict", "{tmp}/none", "--material", "{tmp}/m.toml"], "no such material file"),
    (["predict", "{tmp}/none", "--material", "{tmp}/good.toml"], "no such runs directory"),
    (["predict", "{tmp}/runs", "--material", "{tmp}/bad.toml"], "not a material file"),
    (["predict", "{tmp}/runs", "--material", "{tmp}/junk.toml"], "not a TOML material"),
    (["predict", "{tmp}/runs", "--material", "{tmp}/good.toml", "--select",
      "protocol.shear_rate=1234"], "no finished job of {tmp}/runs matches (the finished jobs: "
     "protocol.shear_rate has 50)"),
    (["predict", "{tmp}/runs", "--material", "{tmp}/good.toml", "--select",
      "protocol.shear_rat=8"], "--select protocol.shear_rat: not a scene key of the finished "
     "jobs of {tmp}/runs (closest: protocol.shear_rate"),
    (["predict", "{tmp}/runs", "--material", "{tmp}/good.toml", "--select",
      "numerics.engin=lammps"], "(closest: numerics.engine"),
    (["predict", "{tmp}/runs", "--material", "{tmp}/good.toml", "--select",
      "protocl.shear_rate=8"], "(closest: protocol.shear_rate)"),
    (["predict", "{tmp}/runs", "--material", "{tmp}/good.toml", "--select",
      "nosuch.x=1"], "(the sections: contact, effects, geometry, numerics, outputs"),
    (["predict", "{tmp}/runs", "--material", "{tmp}/good.toml", "--select", "nokey"],
     "expected a dotted scene key"),
    (["predict", "{tmp}/runs", "--material", "{tmp}/word.toml"],
     "[material] lam = 'abc' must be a finite number"),
    (["predict", "{tmp}/runs", "--material", "{tmp}/empty.toml"], "holds no coefficient"),
    # each was accepted (R_T's error taken as exact; the flat key ignored) or refused naming
    # rho_lp ("rho_lp = 1450 must be below rho_cp = -5")
    (["predict", "{tmp}/runs", "--material", "{tmp}/neg_err.toml"],
     "[parameters.R_T] error = -1.0 must be a finite number >= 0 (0: exact)"),
    (["predict", "{tmp}/runs", "--material", "{tmp}/flat.toml"],
     "[parameters] R_T = 3 must be a table ([parameters.R_T] with status, value, error)"),
    (["predict", "{tmp}/runs", "--material", "{tmp}/neg_cp.toml"],
     "[material] rho_cp = -5.0 must be > 0 (kg/m^3)"),
    # each was accepted and gave "predicted" rows, or was silently ignored (review of
    # 2026-12-24)
    (["predict", "{tmp}/runs", "--material", "{tmp}/big_dc.toml"],
     "[material] Delta_c = 5.0 must be > 0 and < 1"),
    (["predict", "{tmp}/runs", "--material", "{tmp}/dil.toml"],
     "[material] dilatancy_stress = True must be false"),
    (["predict", "{tmp}/runs", "--material", "{tmp}/disagree.toml"],
     "[parameters.lam] value = 5.0 disagrees with [material] lam = 50.0"),
    (["predict", "{tmp}/runs", "--material", "{tmp}/nd.toml"],
     "[material] lam = 50.0 is given, but [parameters.lam] says status = 'not determined'"),
    (["predict", "{tmp}/runs", "--material", "{tmp}/noerr.toml"],
     "[parameters.lam] is determined but has no error"),
    # a hand-edited b0 that moves f(rho_ref) off 1 was accepted (review of 2026-12-24);
    # reference: eq. 2b-5 with Material.default()'s b1 = 1e-4, a = 0.1, rho_cp = 1600 and
    # b0 = 4 x 2.4e-5: b(1500) = 1e-4/1500 + 9.6e-5 (1/16)^0.1 = 7.282e-5, against the
    # default's 1.826e-5, so f(rho_ref) = sqrt(1.826/7.282) = 0.5
    (["predict", "{tmp}/runs", "--material", "{tmp}/gauge.toml"],
     "[material] b0, b1, a, rho_cp give b(rho_ref = 1500 kg/m^3) = 7.282e-05, but "
     "[parameters.b_ref] = 1.826e-05 (within 3.7e-07) is the gauge f(rho_ref) = 1 lam, lam1, "
     "R_T, eta1 were fitted in (here f(rho_ref) = 0.501)"),
])
def test_bad_input_is_one_line_exit_2(tmp_path, capsys, args, needle):
    from workbench.examples import example_shear_job

    example_shear_job(tmp_path / "runs", P=120.0, mu=0.4)
    (tmp_path / "bad.toml").write_text("[other]\nx = 1\n")
    (tmp_path / "junk.toml").write_text("not = [toml\n")
    (tmp_path / "word.toml").write_text('[material]\nlam = "abc"\n')
    (tmp_path / "empty.toml").write_text("[material]\n")
    (tmp_path / "neg_err.toml").write_text('[material]\nR_T = 1.0\n[parameters.R_T]\nstatus = '
                                           '"determined"\nvalue = 1.0\nerror = -1.0\n')
    (tmp_path / "flat.toml").write_text("[material]\nR_T = 1.0\n[parameters]\nR_T = 3\n")
    (tmp_path / "neg_cp.toml").write_text("[material]\nrho_lp = 1450.0\nrho_cp = -5.0\n")
    (tmp_path / "good.toml").write_text(Material.default().to_toml())
    (tmp_path / "big_dc.toml").write_text("[material]\nDelta_c = 5.0\n")
    (tmp_path / "dil.toml").write_text("[material]\nlam = 50.0\ndilatancy_stress = true\n")
    lam = '[material]\nlam = 50.0\n[parameters.lam]\n'
    (tmp_path / "disagree.toml").write_text(lam + 'status = "determined"\nvalue = 5.0\n'
                                            'error = 1.0\n')
    (tmp_path / "nd.toml").write_text(lam + 'status = "not determined"\n')
    (tmp_path / "noerr.toml").write_text(lam + 'status = "determined"\nvalue = 50.0\n')
    d = Material.default()
    (tmp_path / "gauge.toml").write_text(
        d.replace(b0=4 * d.b0).to_toml() + '\n[parameters.rho_ref]\nvalue = 1500.0\n'
        f'\n[parameters.b_ref]\nvalue = {d.b(1500.0)!r}\nerror = {0.01 * d.b(1500.0)!r}\n')
    rc = main([a.format(tmp=tmp_path) for a in args])
    err = capsys.readouterr().err.strip()
    needle = needle.format(tmp=tmp_path)
    assert rc == 2 and needle in err and "\n" not in err and "Traceback" not in err, err


def test_a_close_packing_denser_than_spheres_can_pack_is_refused(tmp_path):
    """rho_cp above 0.7405 rho_p (fcc) is no packing of spheres: refused where the grain
    density is known (given, or the results.csv beside the material); accepted, unchecked,
    where it is not."""
    from comparisons.fitted_material import FittedMaterial, FittedMaterialError

    path = tmp_path / "big_cp.toml"
    path.write_text("[material]\nrho_lp = 1450.0\nrho_cp = 3000.0\n")
    with pytest.raises(FittedMaterialError, match=r"rho_cp = 3000.0 must be <= 0.7405 rho_p "
                                                  r"= 1851.25 kg/m\^3"):
        FittedMaterial.from_toml(path, rho_p=2500.0)
    assert FittedMaterial.from_toml(path).values["rho_cp"] == 3000.0


def test_a_finished_job_without_its_series_file_is_a_warning_not_a_crash(tmp_path, capsys):
    """The stand-in jobs of workbench.examples have no series.txt: predict warns that their
    transient rows were not collected and goes on (it stopped with FileNotFoundError)."""
    from workbench.examples import example_shear_job

    example_shear_job(tmp_path / "runs", P=120.0, mu=0.4)
    (tmp_path / "m.toml").write_text("[material]\nrho_lp = 1450.0\nrho_cp = 1500.0\n")
    rc = main(["predict", str(tmp_path / "runs"), "--material", str(tmp_path / "m.toml"),
               "--out", str(tmp_path / "out")])
    err = capsys.readouterr().err
    assert rc == 0 and "transients rows not collected" in err and "series.txt" in err, err
    assert (tmp_path / "out" / "verdicts.md").is_file()


SHORT = ('"protocol.strain" = 3.0, "protocol.steady_strain" = 1.0, "outputs.frames" = 30, '
         '"protocol.grow_steps" = 5000, "protocol.relax_steps" = 2000, '
         '"protocol.volume_fraction" = 0.57')
HELD_SWEEP = f"""
[sweep]
name = "heldout"

[[study]]
base = "ci-shear"
label = "fit"
set = {{{SHORT}}}
grid = {{"protocol.shear_rate" = [25.0, 100.0]}}

[[study]]
base = "ci-shear"
label = "held"
held_out = true
set = {{{SHORT}, "protocol.shear_rate" = 35.0}}
"""


@pytest.mark.liggghts
def test_a_real_sweep_goes_through_fit_material_and_predict(tmp_path, capsys):
    """Three short LIGGGHTS runs: two fitted (one phi, two rates), one held out (another
    rate); the report folder holds the material of the two and the prediction of the
    third, and the sweep's summary ends with the verdicts."""
    f = tmp_path / "held.toml"
    f.write_text(HELD_SWEEP)
    runs = tmp_path / "runs"
    assert main(["sweep", str(f), "--runs", str(runs), "--jobs", "2"]) == 0
    text = capsys.readouterr().out
    report_dir = runs / "report-heldout"
    fitted = pd.read_csv(report_dir / "fits" / "results.csv", dtype={"run_id": str})
    assert len(fitted) == 2 and (report_dir / "fits" / "material.toml").is_file()
    pred = json.loads((report_dir / "predict" / "predict.json").read_text())
    assert pred["n_runs"] == 1
    # the report's summaries name the files where they are, not in the folder they were built in
    for name in ("predict/predict.json", "fits/fits.json"):
        written = (report_dir / name).read_text()
        assert ".tmp" not in written and str(report_dir) in written, name
    rows = pd.read_csv(report_dir / "predict" / "predictions.csv", dtype={"run_id": str})
    assert set(rows["run_id"]) - set(fitted["run_id"]) == set(rows["run_id"])
    # each row names the material that predicted it, where the report ends up
    assert set(rows["material"]) == {str(report_dir / "fits" / "material.toml")}
    assert not rows["in_fit"].any()
    # every row is a number with its z or says why it is not predicted
    for _, r in rows.iterrows():
        assert (r["status"] == PREDICTED and np.isfinite(r["z"])) or \
            (r["status"] == NOT_PREDICTED and len(str(r["reason"])) > 20), r.to_dict()
    assert "verdicts:" in text and "eq. 27:" in text.split("verdicts:")[-1]
    assert (report_dir / "predict" / "plots").is_dir()


def test_a_flows_verdicts_read_the_compaction_fitted_once_for_all_flows(tmp_path):
    """With several flows the tapping runs are fitted once (no geometry): the fit folder's
    fits.json holds their compaction beside the flows; a flow's material reads it there."""
    from workbench.pipeline.predict import _fit_of

    flow = tmp_path / "fits" / "liggghts-walls"
    flow.mkdir(parents=True)
    (flow / "material.toml").write_text("[material]\n")
    (flow / "fits.json").write_text(json.dumps({"rheology": None}))
    rows = [{"gamma": 2.0, "preferred": "inverse_log"}]
    (tmp_path / "fits" / "fits.json").write_text(json.dumps(
        {"compaction": rows, "flows": {"liggghts-walls": {}}}))
    summary, _ = _fit_of(flow / "material.toml")
    assert summary["compaction"] == rows
    # a material outside a fit of several flows does not borrow a neighbour's sections
    (tmp_path / "fits" / "fits.json").write_text(json.dumps({"compaction": rows}))
    assert "compaction" not in _fit_of(flow / "material.toml")[0]


def test_tapping_runs_beside_several_flows_are_predicted_once_by_the_whole_fit(fitted,
                                                                               tmp_path):
    """Runs of two flows and a tapping run, from a fit folder of one material per flow: each
    flow's runs go to its folder with its material, the tapping run (fitted once for all
    flows) once to tapping/, its row naming the fit's fits.json as what predicted it and its
    verdict the compaction fitted there (it went with the first flow's material, silently)."""
    import shutil

    from workbench.pipeline.predict import predict_gathered

    _, out, _ = fitted
    fit = tmp_path / "fits"
    flows = ("lammps-lees_edwards", "liggghts-walls")
    for flow in flows:
        (fit / flow).mkdir(parents=True)
        shutil.copy(out / "material.toml", fit / flow / "material.toml")
    rows = [{"gamma": 2.0, "preferred": "gsh", "aic_inverse_log": 20.0, "aic_gsh": 3.0}]
    (fit / "fits.json").write_text(json.dumps({"compaction": rows,
                                               "flows": {f: {} for f in flows}}))
    res = _steady(TRUE, [("w1", 0.6, 3.0), ("l1", 0.6, 5.0)])
    res["engine"] = ["liggghts", "lammps"]
    res["geometry"] = ["walls", "lees_edwards"]
    summary = predict_gathered({"results": res, "tapping": _tapping(TRUE)}, fit,
                               tmp_path / "pred", plots=False)
    assert set(summary["flows"]) == {*flows, "tapping"}
    for flow, run in zip(flows, ("l1", "w1"), strict=True):
        got = pd.read_csv(tmp_path / "pred" / flow / "predictions.csv", dtype={"run_id": str})
        assert set(got["run_id"]) == {run}, flow
        assert set(got["material"]) == {str(fit / flow / "material.toml")}
    tap = pd.read_csv(tmp_path / "pred" / "tapping" / "predictions.csv", dtype={"run_id": str})
    assert tap["run_id"].tolist() == ["tap"] and tap["status"].tolist() == [NOT_PREDICTED]
    assert tap["material"].tolist() == [f"{fit / 'fits.json'} (compaction, fitted once for "
                                        "all flows)"]
    once = summary["flows"]["tapping"]
    assert [v["claim"] for v in once["verdicts"]] == ["compaction"]
    assert once["verdicts"][0]["status"] == "holds" and "Gamma 2" in once["verdict_lines"][0]
    # one flow and a tapping run: the same split (the flow's material has no compaction)
    one = predict_gathered({"results": res.iloc[:1], "tapping": _tapping(TRUE)}, fit,
                           tmp_path / "one", plots=False)
    assert set(one["flows"]) == {"liggghts-walls", "tapping"}


def test_a_quantity_led_by_a_far_placeholder_is_not_predicted(fitted):
    """With lam undetermined its placeholder (Material.default()'s, far above a fitted value)
    controls mu_s: not predicted, even where the DEM errors are so wide that no absolute move
    counts; T_k = eta1 v_s^2/(3 R_T rho) does not involve lam and stays predicted. (On the
    2026-12-16 demo's Lees-Edwards material, whose lam is undetermined, mu_s was 'predicted' at
    5e-5 against the DEM's 0.57-0.67 before the relative criterion of
    comparisons.predict_eval._moves; now none of its 57 quantities is.)"""
    summary, out, tables = fitted
    full = FittedMaterial.from_toml(out / "material.toml")
    values = {k: v for k, v in full.values.items() if k != "lam"}
    fm = FittedMaterial.from_values(values, {k: full.errors.get(k, 0.0) for k in values},
                                    rho_p=full.rho_p, rho_ref=full.rho_ref)
    res = _held(TRUE, "", 10)["results"]
    for col in ("P", "sigma_s", "tau", "mu"):   # DEM errors so wide that no absolute move counts
        res[f"{col}_err"] = res[f"{col}_err"] * 1e4
    preds = {(p.run_id, p.quantity): p for p in predict_tables(fm, {"results": res})}
    mu = preds[("h-slow", "mu_s")]
    assert mu.status == NOT_PREDICTED and "lam" in mu.reason, mu
    assert preds[("h-slow", "T_k")].status == PREDICTED



def test_a_placeholder_that_silences_a_term_is_moved_far_enough_to_show_it(monkeypatch):
    """The 2026-12-16 demo's wall material after the review: B0 = 3.6e4 Pa (anchored by the
    transients' B), eta1 = 0.456 Pa s^2, lam1 = 1.46, rho_lp, rho_cp from tapping; Delta_c,
    lam, R_T undetermined. Material.default()'s Delta_c = 1e-4 then makes the elastic stress
    (B Delta^1.5 ~ 0.04 Pa) vanish against the viscous one, so halving or doubling it moved
    the start-up sigma_s by nothing: 'predicted' at 29 Pa against the DEM's 6386 Pa (z 16).
    Moved by x0.01 and x100 too (fitted_material.WIDE), sigma_s is not predicted, naming
    Delta_c or lam; without those factors it is 'predicted'."""
    from comparisons import fitted_material

    values = {"rho_cp": 1565.08, "rho_lp": 1525.91, "B_over_A": 5.0 / 3.0, "lam1": 1.46,
              "eta1": 0.456, "B0": 3.6e4}
    errors = {"rho_cp": 0.29, "rho_lp": 5.5, "lam1": 0.46, "eta1": 0.059, "B0": 1.8e4}
    fm = FittedMaterial.from_values(values, errors, rho_p=2500.0, rho_ref=1511.9)
    # the held-out run's start-up as the demo sampled it: 107 snapshots to eps_s = 7.9 at a
    # bulk 11.3 /s, P ~ 9500 Pa and sigma_s ~ 6400 Pa with 4-6 % scatter
    rng = np.random.default_rng(4)
    strain = np.linspace(0.0, 7.92 * np.sqrt(2.0), 107)
    g = pd.DataFrame({"run_id": "h", "phi": 0.609, "shear_rate_measured": 11.3,
                      "strain": strain, "P": 9500.0 * (1 + 0.05 * rng.normal(size=107)),
                      "sigma_s": 6400.0 * (1 + 0.06 * rng.normal(size=107)),
                      "youngs_modulus": 1e7})

    def sigma_s():
        return next(p for p in predict_tables(fm, {"transients": g}) if p.quantity ==
                    "sigma_s" and p.protocol.startswith("start-up"))

    got = sigma_s()
    assert got.status == NOT_PREDICTED, (got.status, got.reason)
    assert "Delta_c" in got.reason or "lam" in got.reason, got.reason
    monkeypatch.setattr(fitted_material, "WIDE", ())
    assert sigma_s().status == PREDICTED


def test_a_material_of_another_flow_is_refused(tmp_path):
    """A material fitted between walls is not applied to Lees-Edwards runs (the results.csv
    beside it names the flow it was fitted on)."""
    from workbench.core.fields import Refusal
    from workbench.pipeline.predict import _same_flow

    (tmp_path / "material.toml").write_text("[material]\n")
    pd.DataFrame({"engine": ["liggghts"], "geometry": ["walls"]}).to_csv(
        tmp_path / "results.csv", index=False)
    _same_flow(tmp_path / "material.toml", "liggghts-walls")
    with pytest.raises(Refusal, match="fitted on liggghts-walls runs"):
        _same_flow(tmp_path / "material.toml", "lammps-lees_edwards")


def test_the_placeholder_window_holds_the_gauge_density():
    """A density variant (rho_cp's margin halved) for a run below the gauge density keeps
    rho_cp above rho_ref, so f(rho_ref) = 1 still holds (it put rho_cp at phi 0.6246, below
    rho_ref at 0.6336, and the b_ref rescaling was skipped)."""
    from gsh_model.material import B_OVER_A_PAPER

    fm = FittedMaterial.from_values({"lam": 9.0, "lam1": 2.0, "Delta_c": 0.05, "R_T": 5.0,
                                     "eta1": 0.3, "B_over_A": B_OVER_A_PAPER}, rho_p=2500.0,
                                    rho_ref=0.6336 * 2500.0)
    m = fm.material([0.609 * 2500.0], {"rho_cp": 0.5})
    assert m.rho_cp > 0.6336 * 2500.0
    assert m.f(0.6336 * 2500.0) == pytest.approx(1.0, rel=1e-12)


def test_the_predictive_errors_move_what_the_fits_measured_not_the_coefficients(fitted):
    """B0 = B(rho_tr) / B_shape(rho_tr; rho_lp, rho_cp), Delta_c = 1/(lam r) and one 3b-6
    fit's B, Delta_c, lambda f are nearly +-1 correlated: the errors move each fit's results
    (the transient's jointly, by its covariance in fits.json) and derive the coefficients by
    the material fit. The steady P at the transients' density was predicted to +-24.5 % and
    mu_s to +-3.5 %; over 50 seeds (README) both come out 0.14-0.16 % with held-out z rms
    0.9-1.2 (it was 0.012 for P and 0.14 for mu_s). So a material with B0 x1.3 (P +30 %; its
    z was 1.2) or Delta_c x0.9 is flagged."""
    _, out, _ = fitted
    fm = FittedMaterial.from_toml(out / "material.toml")
    assert "primaries of fits.json (transients (the 3b-6 fit's covariance)" in \
        fm.inputs().what
    got = _scalars(predict_tables(fm, _held(TRUE, "", 10)))
    for q, bound in (("P", 0.005), ("mu_s", 0.005), ("T_k", 0.03)):
        p = got[("h-slow", q)]
        assert p.status == PREDICTED and abs(p.z[0]) < 3, (q, p.z)
        assert 0 < p.gsh_err[0] / p.gsh[0] < bound, (q, p.gsh_err[0] / p.gsh[0])
        assert "primaries of fits.json" in p.error_method, p.error_method
    for other, quantity in ((TRUE.replace(B0=1.3 * TRUE.B0), "P"),
                            (TRUE.replace(Delta_c=0.9 * TRUE.Delta_c), "mu_s")):
        preds = [p for p in predict_tables(fm, {"results": _held(other, "n", 11)["results"]})
                 if p.run_id == "nh-slow" and p.quantity == quantity and not p.is_series]
        assert preds[0].status == PREDICTED and abs(preds[0].z[0]) > 3, preds[0].z


def test_without_fits_json_delta_c_follows_lam_and_the_strain_ratio(fitted, tmp_path):
    """material.toml alone (no fit summary beside it): the coefficients are moved on their
    own, but Delta_c = 1/(lam r) with r from [parameters.strain_ratio], so mu_s, fixed by r
    (0.17 %), is not blurred by lam's 2.5 % and Delta_c's 1.8 % drawn apart (3.5 %)."""
    import shutil

    _, out, _ = fitted
    shutil.copy(out / "material.toml", tmp_path / "material.toml")
    fm = FittedMaterial.from_toml(tmp_path / "material.toml", rho_p=RHO_P)
    assert fm.summary is None and "strain_ratio" in fm.inputs().labels
    assert "Delta_c" not in fm.inputs().labels
    held = {"results": _held(TRUE, "", 10)["results"]}
    mu = _scalars(predict_tables(fm, held))[("h-slow", "mu_s")]
    assert mu.status == PREDICTED and mu.gsh_err[0] / mu.gsh[0] < 0.005, mu.gsh_err
    assert "no fits.json beside the material" in mu.error_method, mu.error_method


def test_an_undetermined_b0_is_anchored_to_the_transients_b(fitted, tmp_path):
    """The review's seed 102: rho_lp not resolved by the tapping, so B0 is not determined. Its
    placeholder was Material.default()'s 7e9 Pa against the true 1e6 Pa, and halving or
    doubling it could not show that mu_s at v_s = 1000/s depends on it: 'predicted' 0.409 +-
    0.011 against the DEM's 0.360, z -4.3 (here on this module's fit). Anchored to the
    transients' B (B0 = B / B_shape of the placeholder window), mu_s there is not predicted
    (the rate terms need the shape of b(rho)); at a slow rate at the transients' density P and
    mu_s are predicted within errors, and at another density P depends on rho_lp."""
    summary, _, _ = fitted
    s = json.loads(json.dumps(summary, default=float))
    s["compaction"][0]["phi_lp_err"] = 0.5   # the compaction does not resolve phi_lp
    write_material(s, RHO_P, tmp_path)
    (tmp_path / "fits.json").write_text(json.dumps(s))
    fm = FittedMaterial.from_toml(tmp_path / "material.toml", rho_p=RHO_P)
    assert {"B0", "rho_lp"} <= set(fm.undetermined) and fm.b0_mode() == "anchored"
    assert "B0" not in {name for name, _ in fm.variants()}
    (rho, b, _), = fm.anchor_list()
    assert fm.material([rho]).B(rho) == pytest.approx(b, rel=1e-12)
    held = _steady(TRUE, [("v1000", 0.6, 1000.0), ("slow", 0.6, 3.0), ("off", 0.595, 3.0)],
                   seed=4)
    got = _scalars(predict_tables(fm, {"results": held}))
    assert got[("v1000", "mu_s")].status == NOT_PREDICTED
    assert "B0" not in got[("v1000", "mu_s")].reason and "a" in got[("v1000", "mu_s")].reason
    for q in ("P", "mu_s"):
        p = got[("slow", q)]
        assert p.status == PREDICTED and abs(p.z[0]) < 3, (q, p.reason, p.z)
    assert got[("off", "P")].status == NOT_PREDICTED and "rho_lp" in got[("off", "P")].reason


def test_transients_outside_the_fitted_window_give_b0_a_scale_and_wide_alternatives():
    """B0 not determined because the transients lie below the tapping's rho_bar: B0 is their
    B's geometric mean, its alternatives a decade either way; with no transient at all
    Material.default()'s and x0.5, x2."""
    values = {"rho_lp": 0.60 * RHO_P, "rho_cp": 0.632 * RHO_P, "R_T": 1.0, "eta1": 0.01}
    summary = {"transients": [{"phi": 0.55, "B": 1.0e6, "B_err": 3e4},
                              {"phi": 0.56, "B": 4.0e6, "B_err": 1e5}]}
    fm = FittedMaterial.from_values(values, {}, RHO_P, RHO_REF, summary=summary)
    assert fm.b0_mode() == "scale"
    assert fm.material([RHO_REF]).B0 == pytest.approx(2.0e6)
    assert [s["B0"] for n, s in fm.variants() if n == "B0"] == [0.1, 10.0]
    bare = FittedMaterial.from_values(values, {}, RHO_P, RHO_REF)
    assert bare.b0_mode() == "default" and bare.material([RHO_REF]).B0 == Material.default().B0
    assert [s["B0"] for n, s in bare.variants() if n == "B0"] == [0.5, 2.0]


def _fitted_at(seed: int, out) -> FittedMaterial:
    """The material fitted (into ``out``) to one seeded synthetic sweep of TRUE: the steady
    grid, a start-up transient, a cessation and a tapping run (seeds ``seed`` .. ``seed + 3``)."""
    tables = {"results": _steady(TRUE, FIT_POINTS, seed=seed),
              "transients": _transient(TRUE, "tr", 0.3, seed + 1),
              "cessation": _cessation(TRUE, "c", 4.0, seed + 2),
              "tapping": _tapping(TRUE, seed + 3)}
    with no_plots():
        summary = report.run_fits(tables, out)
    write_material(summary, RHO_P, out)
    return FittedMaterial.from_toml(out / "material.toml")


@pytest.mark.slow
def test_held_out_z_over_seeds_is_of_order_one_and_other_materials_are_flagged(tmp_path):
    """30 synthetic round trips (seeds 100-129, fitted as this module's fixture; about 2 min):
    the steady P, mu_s and T_k of two held-out runs at the gauge density have z rms of order
    one, and a material with B0 x1.3 or Delta_c x0.9 is flagged in every seed. Measured over 50
    seeds (100-149; README): z rms P 0.98-1.02, mu_s 1.03-1.08, T_k 0.71-0.75 (eta1's error
    from eq. 27 is conservative); |z| of the wrong materials' P or mu_s at least 44. With the
    coefficients drawn apart they were 0.012 (P) and 0.14 (mu_s), B0 x1.3 z 1.2."""
    z: dict[str, list[float]] = {"P": [], "mu_s": [], "T_k": []}
    wrong = (("B0", TRUE.replace(B0=1.3 * TRUE.B0), "P"),
             ("Delta_c", TRUE.replace(Delta_c=0.9 * TRUE.Delta_c), "mu_s"))
    for seed in range(100, 130):
        fm = _fitted_at(seed, tmp_path / str(seed))
        points = [("slow", 0.6, 3.0), ("c", 0.6, 7.0)]
        got = _scalars(predict_tables(fm, {"results": _steady(TRUE, points, seed=1000 + seed)}))
        for (run, q), p in got.items():
            assert p.status == PREDICTED, (seed, run, q, p.reason)
            z[q].append(float(p.z[0]))
        for name, m, q in wrong:
            bad = _scalars(predict_tables(fm, {"results": _steady(m, points, seed=seed)}))
            assert min(abs(bad[(run, q)].z[0]) for run, _, _ in points) > 3, (seed, name)
    rms = {q: float(np.sqrt(np.mean(np.square(v)))) for q, v in z.items()}
    assert 0.7 < rms["P"] < 1.4 and 0.7 < rms["mu_s"] < 1.4 and 0.5 < rms["T_k"] < 1.4, rms


@pytest.mark.slow
def test_held_out_runs_between_the_fitted_densities_over_seeds(tmp_path):
    """20 synthetic round trips (seeds 200-219, ~2.5 min): held-out steady runs at phi 0.595
    and 0.605, between the fitted densities, where f(rho) needs b(rho)'s shape. Where the
    fit determines the exponent a (19 of 20 seeds, measured 2026-12-25; 14 while the tapping
    gate refused correct runs), P and mu_s are predicted with z rms 0.94-0.99, max |z| 2.1;
    T_k in every seed, z rms 0.74-0.77 (eta1's error is conservative). Where a is not
    determined they are not predicted, never guessed."""
    z: dict[tuple[str, str], list[float]] = {}
    for seed in range(200, 220):
        fm = _fitted_at(seed, tmp_path / str(seed))
        points = [("between", 0.595, 20.0), ("between2", 0.605, 50.0)]
        got = _scalars(predict_tables(fm, {"results": _steady(TRUE, points, seed=1000 + seed)}))
        for (run, q), p in got.items():
            if q != "T_k" and "a" in fm.undetermined:
                assert p.status == NOT_PREDICTED, (seed, run, q)
                continue
            assert p.status == PREDICTED, (seed, run, q, p.reason)
            z.setdefault((run, q), []).append(float(p.z[0]))
    assert len(z[("between", "mu_s")]) >= 10
    for key, v in z.items():
        rms = float(np.sqrt(np.mean(np.square(v))))
        assert 0.5 < rms < 1.4 and max(map(abs, v)) < 4, (key, rms, v)


def test_a_start_up_is_predicted_from_its_pressure_at_the_start_of_shear():
    """Delta_0 comes from the pressure at eps_s = 0 (u_s = 0 there, where the closed form
    starts); it came from the first sheared snapshot, which started the curve one snapshot
    late: the noise-free start-up of the generating material, predicted from that material
    itself, came out 6.9 % low in P at the first point and 4.5 % at the sixth."""
    from comparisons.fitted_material import COEFFICIENTS
    from comparisons.predict import predict_transient

    clean = transient_table(TRUE, "tr0", 0.6, 0.0, 1)
    fm = FittedMaterial.from_values({n: getattr(TRUE, n) for n in COEFFICIENTS}, rho_p=RHO_P,
                                    rho_ref=RHO_REF)
    got = {p.quantity: p for p in predict_transient(fm, clean, None)}
    for q in ("P", "sigma_s", "mu_s"):
        assert np.max(np.abs(got[q].gsh / got[q].dem - 1)) < 1e-4, q


def test_a_barely_determined_rho_lp_still_draws(fitted, tmp_path):
    """rho_lp's error at 0.45 of the window rho_cp - rho_lp, just inside the material fit's
    rule for densities (material_params.resolved_density). The review's seed 105 (rho_lp =
    1325 +- 639 kg/m^3, then "determined") lost 478 of 512 draws to the fit's error rule and
    even T_k came out not predicted; that rho_lp is now refused as not determined, and the
    draws are not refused for their nominal errors (fitted_inputs lifts the rule inside a
    draw): a rho_lp at the rule's edge still gives every steady quantity at the gauge
    density, predicted by Monte Carlo."""
    summary, _, _ = fitted
    s = json.loads(json.dumps(summary, default=float))
    tap = s["compaction"][0]
    tap.update(phi_lp_err=0.45 * (tap["phi_cp"] - tap["phi_lp"]), phi_lp_lo=None,
               phi_lp_hi=None)
    write_material(s, RHO_P, tmp_path)
    (tmp_path / "fits.json").write_text(json.dumps(s))
    fm = FittedMaterial.from_toml(tmp_path / "material.toml", rho_p=RHO_P)
    window = fm.values["rho_cp"] - fm.values["rho_lp"]
    assert fm.errors["rho_lp"] > 0.4 * window and "B0" in fm.values
    got = _scalars(predict_tables(fm, {"results": _held(TRUE, "", 10)["results"]}))
    for q in ("P", "mu_s", "T_k"):
        p = got[("h-slow", q)]
        assert p.status == PREDICTED and abs(p.z[0]) < 3, (q, p.reason, p.z)
        assert p.error_method.startswith("monte carlo: sample sd of 64"), p.error_method
