"""``workbench gsh``: a continuum scene in, CSV + PNG + JSON out; bad scenes refused."""

from __future__ import annotations

import json

import pandas as pd

from workbench.cli import main


def test_gsh_example_writes_series_plot_and_summary(tmp_path, capsys):
    out = tmp_path / "gsh"
    assert main(["gsh", "critical-approach", "--out", str(out), "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["status"] == "finished" and summary["n_rhs"] > 0
    cs = summary["critical_state"]
    assert abs(summary["final"]["u_s"] / cs["u_c"] - 1) < 1e-6
    df = pd.read_csv(out / "timeseries.csv")
    assert {"t_s", "T_g_per_s", "P_Pa", "sigma_s_Pa", "Delta"} <= set(df.columns)
    assert (out / "timeseries.png").stat().st_size > 1000
    assert json.loads((out / "summary.json").read_text())["status"] == "finished"


def test_gsh_bad_scene_is_refused(tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text('[protocol]\nkind = "shear_rate"\n[run]\nt_end = 1.0\n')
    assert main(["gsh", str(bad), "--out", str(tmp_path / "o")]) == 2
    assert "needs ['v_s']" in capsys.readouterr().err
    bad.write_text('[material]\nrho_lp = 2000.0\n[protocol]\nkind = "cessation"\n'
                   '[run]\nt_end = 1.0\n')
    assert main(["gsh", str(bad), "--out", str(tmp_path / "o")]) == 2
    assert "rho_lp" in capsys.readouterr().err
    assert not (tmp_path / "o").exists()
