"""``workbench gsh``: a continuum scene in, CSV + PNG + JSON out; bad scenes refused."""

from __future__ import annotations

import json
import warnings

import pandas as pd
import pytest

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


def test_gsh_shear_stress_scene_under_pressure(tmp_path, capsys):
    """A scene with kind = "shear_stress" and protocol.pressure (eq. sta2 at constant P,
    gsh_model.pressure): initial rho left out (solved on the manifold from P at the initial
    T_g), P constant in the written series, the run ends in the critical state at the
    pressure (the fixed point, an attractor here); pi_s_over_pi_c with pressure is refused
    (it refers to pi_c at a fixed density)."""
    from gsh_model import Material, critical_state
    from gsh_model.pressure import critical_at_pressure

    m = Material.default()
    pi_s, pressure = critical_state(m, 1500.0).pi_c, 8600.0
    fp = critical_at_pressure(m, pi_s, pressure)
    scene = tmp_path / "stress_pressure.toml"
    scene.write_text(f'[protocol]\nkind = "shear_stress"\npi_s = {pi_s!r}\n'
                     f'pressure = {pressure!r}\n[initial]\nT_g = {0.5 * fp.T_g!r}\n'
                     f'[run]\nt_end = {35 / abs(fp.rate)!r}\nrtol = 1e-10\nn_out = 200\n')
    out = tmp_path / "o"
    assert main(["gsh", str(scene), "--out", str(out), "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["status"] == "finished" and summary["protocol"] == "shear_stress"
    df = pd.read_csv(out / "timeseries.csv")
    assert len(df) == 200
    assert (df.P_Pa / pressure - 1).abs().max() < 1e-9
    assert df.rho_kg_m3.iloc[0] < 1500.0  # the colder start sits looser on the manifold
    assert abs(summary["final"]["T_g"] / fp.T_g - 1) < 1e-9
    assert abs(summary["final"]["rho"] / fp.rho - 1) < 1e-10
    assert abs(df.pi_s_Pa.iloc[-1] / pi_s - 1) < 1e-9
    scene.write_text(f'[protocol]\nkind = "shear_stress"\npi_s_over_pi_c = 0.9\n'
                     f'pressure = {pressure!r}\n[run]\nt_end = 1.0\n')
    assert main(["gsh", str(scene), "--out", str(tmp_path / "r")]) == 2
    assert "give pi_s in Pa" in capsys.readouterr().err
    assert not (tmp_path / "r").exists()


BASE = {"protocol": 'kind = "shear_rate"\nv_s = 10.0\n', "initial": "", "run": "t_end = 1e-3\n"}


def _scene(tmp_path, **extra) -> str:
    """A small shear-rate scene with extra lines per section (``run="rtol = -1.0"``)."""
    text = "".join(f"[{sec}]\n{BASE.get(sec, '')}{extra.get(sec, '')}\n"
                   for sec in ("protocol", "initial", "run") + tuple(set(extra) - set(BASE)))
    path = tmp_path / "scene.toml"
    path.write_text(text)
    return str(path)


REFUSED = [  # (section, line, the field named in the one-line refusal)
    ("run", "rtol = -1.0", "run.rtol"), ("run", "rtol = nan", "run.rtol"),
    ("run", "rtol = 1e-20", "run.rtol"), ("run", "rtol = 2.0", "run.rtol"),
    ("run", "n_out = 0", "run.n_out"), ("run", "n_out = 1", "run.n_out"),
    ("run", "n_out = 2.5", "run.n_out"), ("run", "n_out = true", "run.n_out"),
    ("run", 'method = "Euler"', "run.method"), ("run", "effects = { nope = true }", "run.effects"),
    ("protocol", "T_e = -1.0", "protocol.T_e"), ("protocol", "pressure = inf", "protocol.pressure"),
    ("initial", "T_g = nan", "initial.T_g"), ("initial", "Delta = -1e-4", "initial.Delta"),
    ("initial", "rho = inf", "initial.rho"), ("initial", "rho = 3000.0", "initial"),
    ("material", "lam1 = inf", "material.lam1"),
]


@pytest.mark.parametrize(("section", "line", "field"), REFUSED,
                         ids=[f"{s}.{ln}" for s, ln, _ in REFUSED])
def test_gsh_numbers_are_refused_before_anything_runs(tmp_path, capsys, section, line, field):
    """Every number of a scene is checked before the integration: one line naming the field and
    what is allowed, exit 2, no warning from the solver or numpy, nothing written. Before,
    rtol = -1 warned and was refused by scipy ("`atol` must be positive"), n_out = 0 raised
    IndexError (exit 1) and lam1 = inf ran to NaN."""
    scene = _scene(tmp_path, **{section: line + "\n"})
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert main(["gsh", scene, "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and field in err
    assert "allowed" in err or field in ("initial", "run.effects")
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize("run", ["t_end = inf", "t_end = nan", "t_end = -1.0", "t_end = 0.0",
                                 "t_end_strain = inf", "t_end_strain = 1e308"])
def test_gsh_end_time_refused_without_a_warning(tmp_path, capsys, run):
    """t_end = inf printed a numpy RuntimeWarning (np.linspace) before it was refused."""
    path = tmp_path / "s.toml"
    path.write_text(f'[protocol]\nkind = "shear_rate"\nv_s = 1e-300\n[run]\n{run}\n')
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert main(["gsh", str(path), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert "run.t_end" in err and "finite" in err


def test_gsh_binary_scene_is_refused_naming_the_file(tmp_path, capsys):
    path = tmp_path / "binary.toml"
    path.write_bytes(b"\xff\xfe\x00[run]\n")
    assert main(["gsh", str(path), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert str(path) in err and "UTF-8" in err and "codec" not in err


def test_gsh_error_during_the_integration_is_a_failure_not_a_refusal(tmp_path, capsys,
                                                                    monkeypatch):
    """An error raised once the integration has started is exit 1 (a failure), not exit 2 (a
    refusal: nothing ran); the scene itself was accepted."""
    from gsh_model import scene as gsh_scene

    def broken(*args, **kwargs):
        raise ValueError("something inside the solver")

    monkeypatch.setattr(gsh_scene, "simulate_homogeneous", broken)
    assert main(["gsh", _scene(tmp_path), "--out", str(tmp_path / "o")]) == 1
    assert "something inside the solver" in capsys.readouterr().err


def test_overrides_of_a_fitted_material_must_keep_its_gauge(tmp_path, capsys):
    """A fitted material holds in its gauge f(rho_ref) = 1 (its [parameters.rho_ref] and
    [parameters.b_ref]). Overrides of b0, b1, a that move b(rho_ref) off b_ref are refused
    naming them and f(rho_ref) (they ran silently with f = 0.108); overrides that keep it run.
    Reference: Material.b of the default material, which the file is."""
    from gsh_model import Material

    m = Material.default()
    rho_ref = 1500.0
    b_ref = m.b(rho_ref)
    (tmp_path / "material.toml").write_text(
        m.to_toml() + f'\n[parameters.rho_ref]\nstatus = "fixed by assumption"\nvalue = '
        f'{rho_ref!r}\n\n[parameters.b_ref]\nstatus = "derived"\nvalue = {b_ref!r}\n'
        f'error = {0.03 * b_ref!r}\n')
    scene = ('[material]\nfile = "material.toml"\n{over}\n[protocol]\nkind = "shear_rate"\n'
             'v_s = 10.0\n[initial]\nT_g = 10.0\nu_s = 0.0\nDelta = 0.01\nrho = 1500.0\n'
             '[run]\nt_end_strain = 0.2\nn_out = 5\n')
    bad = tmp_path / "bad.toml"
    bad.write_text(scene.format(over="b0 = 1e-3\nb1 = 0.0\na = 0.1"))
    assert main(["gsh", str(bad), "--out", str(tmp_path / "o1")]) == 2
    err = capsys.readouterr().err.strip()
    assert "a, b0, b1 give b(rho_ref = 1500 kg/m^3)" in err and "f(rho_ref) = " in err, err
    assert "\n" not in err and not (tmp_path / "o1").exists()
    good = tmp_path / "good.toml"   # b(rho) = b1 / rho alone, with b(rho_ref) kept
    good.write_text(scene.format(over=f"b0 = 0.0\nb1 = {b_ref * rho_ref!r}"))
    assert main(["gsh", str(good), "--out", str(tmp_path / "o2")]) == 0
    # the file's own b0 edited (no override): refused the same way (it was accepted)
    text = (tmp_path / "material.toml").read_text()
    (tmp_path / "material.toml").write_text(text.replace(f"b0 = {m.b0!r}", f"b0 = {4 * m.b0!r}"))
    plain = tmp_path / "plain.toml"
    plain.write_text(scene.format(over=""))
    assert main(["gsh", str(plain), "--out", str(tmp_path / "o3")]) == 2
    err = capsys.readouterr().err.strip()
    assert "the file's b0, the file's b1, the file's a give b(rho_ref" in err, err
    assert "\n" not in err and not (tmp_path / "o3").exists()


def test_a_coefficient_that_is_no_number_is_refused_naming_it(tmp_path, capsys):
    """In a material file (it was a raw TypeError, exit 1) as inline: one line, exit 2."""
    from gsh_model import Material

    (tmp_path / "m.toml").write_text(Material.default().to_toml().replace(
        "R_T = ", 'R_T = "one"\n# R_T = ', 1))
    path = tmp_path / "s.toml"
    path.write_text('[material]\nfile = "m.toml"\n[protocol]\nkind = "shear_rate"\n'
                    'v_s = 10.0\n[initial]\nT_g = 10.0\nu_s = 0.0\nDelta = 0.01\n'
                    'rho = 1500.0\n[run]\nt_end_strain = 0.2\nn_out = 5\n')
    assert main(["gsh", str(path), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip()
    assert "material.file: R_T = 'one'; allowed: a finite number" in err, err
    assert "\n" not in err and "TypeError" not in err
