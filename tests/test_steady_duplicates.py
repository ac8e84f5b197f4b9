"""A cessation run's steady state is the grid run's of the same scene otherwise (review
finding: both entered the fits, fit_per_phi's n_runs 5 for 4 measurements, and a held-out
cessation at a fitted rate was predicted from a fit of its own steady numbers). Steady rows
made by gsh_model (tests/gsh_tables.py); the collect test runs the toy kind's fake engine."""

from __future__ import annotations

import dataclasses
from unittest import mock

import pandas as pd
import pytest
from gsh_tables import NoPlots, steady_table  # noqa: I001  (the tests' own helper module)

from comparisons import exponent_report, report
from comparisons.columns import check
from comparisons.duplicates import drop_steady_duplicates
from comparisons.rheology import eq27_summary, fit_per_phi
from gsh_model import Material
from workbench.kinds import TableSpec, register
from workbench.pipeline.collect import gather
from workbench.pipeline.sweep import SweepError, sweep_from_mapping

TRUE = Material.default().replace(B0=1e6, lam=60.0, lam1=15.0, Delta_c=0.05)
RATES = (1.0, 10.0, 50.0, 150.0)


def _grid_and_cessation():
    """Four rates at phi 0.6, and the cessation run of the 50 /s scene: the same row under
    another run id (as LIGGGHTS gives it), sharing the grid run's steady_group."""
    res = steady_table(TRUE, [(f"r{v}", 0.6, v) for v in RATES], rel=0.003, seed=0)
    res["steady_group"] = [f"g{v}" for v in RATES]
    ces = res[res["run_id"] == "r50.0"].assign(run_id="ces")
    return res, pd.concat([res, ces], ignore_index=True)


def test_a_cessation_runs_steady_state_enters_the_fits_once(tmp_path):
    """With the cessation twin the per-phi fits see 4 runs, as without it, and give the same
    eq.-27 numbers; the summary names the run left out, the eq.-27 row lists it among its
    runs (the gauge counts the cessation as at that density), the report says so."""
    alone, both = _grid_and_cessation()
    with mock.patch.object(report, "plots", NoPlots()), \
            mock.patch.object(exponent_report, "plot_local", lambda *a: None):  # test_plots
        got = report.run_fits({"results": both}, tmp_path / "both")
    assert got["steady_duplicates"] == [{"run_id": "ces", "same_as": "r50.0",
                                         "by": "steady_group"}]
    (row,), (want,) = got["eq27"], eq27_summary(fit_per_phi(check(alone)))
    assert row["n_runs"] == want["n_runs"] == 4 and got["rheology"]["n_runs"] == 4
    assert row["e_s"] == want["e_s"] and row["e_s_err"] == want["e_s_err"]
    assert row["run_ids"] == want["run_ids"] + ["ces"]
    assert "ces (= r50.0)" in (tmp_path / "both" / "report.html").read_text()
    assert len(pd.read_csv(tmp_path / "both" / "results.csv")) == 5   # every run given


def test_identical_steady_numbers_are_one_run_and_their_start_up_series_too():
    """Without steady_group (a table from elsewhere) identical steady numbers decide; the
    duplicate's transients rows (the same start-up series) leave the 3b-6 fit with it, its
    cessation rows (its own) stay. Another seed (one number differs) is another run."""
    _, both = _grid_and_cessation()
    both = both.drop(columns="steady_group")
    other = both.iloc[[0]].assign(run_id="seed2", P=both["P"].iloc[0] * (1 + 1e-12))
    tr = pd.DataFrame({"run_id": ["r50.0", "ces", "r1.0"], "strain": 0.1, "P": 1.0})
    ces = pd.DataFrame({"run_id": ["ces"], "t_s": [0.0], "T_k": [1.0]})
    out, dropped = drop_steady_duplicates({"results": pd.concat([both, other]),
                                           "transients": tr, "cessation": ces})
    assert dropped == [{"run_id": "ces", "same_as": "r50.0", "by": "identical steady numbers"}]
    assert "seed2" in set(out["results"]["run_id"]) and len(out["results"]) == 5
    assert out["transients"]["run_id"].tolist() == ["r50.0", "r1.0"]
    assert out["cessation"] is ces


def test_collected_results_rows_carry_the_steady_group(toy, tmp_path):
    """collect gives each results row its scene's steady_group: the same for scenes that
    differ only in the kind's after_steady keys (here the toy's pause), another for another
    value."""
    from workbench.runner import plan_job, run_job
    from workbench.scenes import load_scene

    register(dataclasses.replace(toy, after_steady=("protocol.pause",), tables=(TableSpec(
        "results", lambda job: pd.DataFrame([{"run_id": job.run_id}])),)), replace=True)
    jobs = [plan_job(load_scene("toy-preset", over), root=tmp_path / "runs")
            for over in ({}, {"protocol.pause": 0.001}, {"protocol.value": 22.0})]
    for job in jobs:
        run_job(job, progress=False)
    tables, _ = gather([job.path for job in jobs])
    groups = tables["results"]["steady_group"].tolist()
    assert groups[0] == groups[1] != groups[2] and len(set(tables["results"]["run_id"])) == 3


def _study(label, held_out=False, **over):
    base = {"protocol.strain": 3.0, "protocol.volume_fraction": 0.57}
    return {"base": "ci-shear", "label": label, "held_out": held_out, "set": {**base, **over}}


def test_a_held_out_cessation_whose_steady_state_is_fitted_is_refused():
    """The review's sweep: rates fitted, a held-out cessation at the fitted 50 /s. Refused,
    naming both and the keys they differ in; a held-out cessation at another rate, and a
    fitted grid with a cessation case beside it, are not."""
    fit = {**_study("fit"), "grid": {"protocol.shear_rate": [25.0, 50.0]}}
    held = _study("held", True, **{"protocol.shear_rate": 50.0, "protocol.cessation": True,
                                   "protocol.cessation_time": 5.0})
    with pytest.raises(SweepError) as err:
        sweep_from_mapping({"study": [fit, held]})
    (p,) = err.value.problems
    assert p.key == "study.held_out" and "the held-out study 'held'" in p.message
    assert "steady state of the fitted study 'fit'" in p.message and "rate=50.0]" in p.message
    assert "differ only in protocol.cessation, protocol.cessation_time" in p.message
    elsewhere = {**held, "set": {**held["set"], "protocol.shear_rate": 35.0}}
    assert len(sweep_from_mapping({"study": [fit, elsewhere]}).cases) == 3
    cases = {**fit, "cases": [{}, {"protocol.cessation": True}]}
    assert len(sweep_from_mapping({"study": [cases]}).cases) == 4
