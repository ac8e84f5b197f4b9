"""``workbench fit RUNS --hold-out KEY=VALUE`` (review 14): jobs matching a scene value are
left out of the fit and named in ``fits.json``, so that ``workbench predict`` of them from
the material takes them as held out (they were predicted as fitted runs, ``in_fit`` true,
and every verdict called the held-out runs missing). Stand-in jobs of made-up numbers
(:mod:`workbench.examples`), fitted without plots."""

from __future__ import annotations

import json

import pandas as pd
import pytest
from gsh_tables import NoPlots

from comparisons import exponent_report, report
from workbench.cli.main import main
from workbench.examples import example_shear_job

RATES = (10.0, 20.0, 35.0, 50.0)


@pytest.fixture
def runs(tmp_path, monkeypatch):
    """Four pressure-controlled stand-in jobs at four shear rates (P rising as v^2)."""
    monkeypatch.setattr(report, "plots", NoPlots())
    monkeypatch.setattr(exponent_report, "save", lambda fig, path: None)
    monkeypatch.setattr(report, "write_html", lambda out, summary, files: out / "report.html")
    names = {r: example_shear_job(tmp_path / "runs", {"protocol.shear_rate": r},
                                  preset="shear-pressure", P=100.0 + 0.01 * r * r,
                                  mu=0.4 + 0.001 * r, T_k=1e-4 * r * r).name for r in RATES}
    return tmp_path, names


def test_held_out_jobs_are_left_out_of_the_fit_and_predicted_as_held_out(runs, capsys):
    tmp, names = runs
    fits = tmp / "fits"
    assert main(["fit", str(tmp / "runs"), "--out", str(fits), "--material", "--hold-out",
                 "protocol.shear_rate=35"]) == 0
    held = names[35.0]
    assert f"3 runs fitted; 1 held out (protocol.shear_rate=35): {held}" in \
        capsys.readouterr().out
    fitted = pd.read_csv(fits / "results.csv", dtype={"run_id": str})
    assert len(fitted) == 3 and not any(held.endswith(i) for i in fitted["run_id"])
    record = json.loads((fits / "fits.json").read_text())["held_out"]
    assert record["select"] == {"protocol.shear_rate": 35} and record["jobs"] == [held]
    assert main(["predict", str(tmp / "runs"), "--material", str(fits / "material.toml"),
                 "--select", "protocol.shear_rate=35", "--out", str(tmp / "pred"),
                 "--no-plots"]) == 0
    rows = pd.read_csv(tmp / "pred" / "predictions.csv", dtype={"run_id": str})
    assert len(rows) and not rows["in_fit"].any() and held.endswith(rows["run_id"].iloc[0])
    verdicts = (tmp / "pred" / "verdicts.md").read_text()
    assert "held-out steady shear runs (held_out = true)" not in verdicts


@pytest.mark.parametrize("args, needle", [
    (["--hold-out", "protocol.shear_rat=35"], "--hold-out protocol.shear_rat: not a scene key "
     "of the finished jobs of {tmp}/runs (closest: protocol.shear_rate"),
    (["--hold-out", "protocol.shear_rate=36"], "--hold-out protocol.shear_rate=36: no finished "
     "job of {tmp}/runs matches (the finished jobs: protocol.shear_rate has 10, 20, 35, 50)"),
    (["--hold-out", "nokey"], "--hold-out 'nokey': expected a dotted scene key"),
    (["--hold-out", "numerics.engine=liggghts"], "every finished job of {tmp}/runs is held out"),
])
def test_a_bad_hold_out_is_one_line_exit_2(runs, capsys, args, needle):
    tmp, _ = runs
    rc = main(["fit", str(tmp / "runs"), "--out", str(tmp / "fits"), *args])
    err = capsys.readouterr().err.strip()
    assert rc == 2 and needle.format(tmp=tmp) in err and "\n" not in err, err
    assert not (tmp / "fits" / "fits.json").exists()
