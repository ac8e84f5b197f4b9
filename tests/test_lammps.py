"""The LAMMPS engine: homogeneous (Lees-Edwards) shear and the rough-wall cross-check with
LIGGGHTS. References: LAMMPS's own pair virial (``compute pressure NULL virial``) and pressure
(``temp/deform``), the imposed shear rate, the LIGGGHTS run of the same scene, the pressure
target. Small cases run in CI; the ``slow`` ones (minutes of DEM) with WORKBENCH_SLOW_TESTS=1.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pandas as pd
import pytest

from workbench.cg import CoarseGrainer, Coordinates, atom_stress_fields
from workbench.core.conventions import VIRIAL, VOIGT, VOIGT_INDEX
from workbench.jobs import read_plan
from workbench.measure.series import read_series
from workbench.readers import iter_frames

pytestmark = pytest.mark.lammps

LE = {"numerics.engine": "lammps", "geometry.boundary": "lees_edwards"}
QUICK = {"protocol.grow_steps": 4000, "protocol.relax_steps": 2000}


def z(a, ea, b, eb):
    return (a - b) / math.hypot(ea, eb)


@pytest.fixture(scope="module")
def le_run(run_preset):
    return run_preset("ci-shear", {**LE, **QUICK})


def test_lees_edwards_keeps_every_atom_and_shears_linearly(le_run):
    """Every atom in every snapshot (LAMMPS stops on a lost atom; the reader refuses a changed
    count), the time-averaged streaming profile linear across the whole periodic gap, and the
    measured rate consistent with the imposed one (this small case: 1,000 grains, 8 strain;
    the 1 % bound needs ~2,000 grains and 20 strain: test_slope_within_one_percent)."""
    s = le_run
    plan = read_plan(f"{s['job_dir']}/plan.json")
    frames = list(iter_frames(f"{s['job_dir']}/{plan.files['particles']}",
                              columns=plan.columns["particles"]))
    assert len(frames) == s["n_frames"] and all(len(f) == 1000 for f in frames)
    prof = pd.read_csv(f"{s['job_dir']}/profiles.csv")
    slope, icpt = np.polyfit(prof["y_m"], prof["vx_m_per_s"], 1)
    resid = prof["vx_m_per_s"] - (slope * prof["y_m"] + icpt)
    span = 50.0 * plan.box[1]
    assert np.max(np.abs(resid)) < 0.02 * span
    assert abs(slope / 50.0 - 1) < 0.03
    assert abs(z(s["shear_rate_measured"], s["shear_rate_measured_err"], 50.0, 0.0)) < 4 \
        or abs(s["shear_rate_measured"] / 50.0 - 1) < 0.02
    assert s["phi"] == pytest.approx(0.55, rel=1e-12)


def test_box_contact_stress_equals_the_engines_pair_virial(le_run):
    """The CG box average of the per-atom contact virial equals LAMMPS's own ``compute
    pressure NULL virial`` on the same steps, to 1e-6 (the series is written at %.17g), frame by
    frame, with the cell volume taken from the triclinic bounding box of the dump."""
    s = le_run
    plan = read_plan(f"{s['job_dir']}/plan.json")
    ser = read_series(f"{s['job_dir']}/series.txt", plan.columns["series"]).set_index("step")
    checked = 0
    for f in iter_frames(f"{s['job_dir']}/{plan.files['particles']}",
                         columns=plan.columns["particles"], aliases=plan.aliases):
        if f.step not in ser.index:
            continue
        lo, lengths = f.cell()
        cg = CoarseGrainer(Coordinates(tuple(lengths), (True,) * 3, origin=tuple(lo)))
        pos = np.stack([f["x"], f["y"], f["z"]], axis=1)
        ours = atom_stress_fields(cg, pos, np.stack([f[c] for c in VIRIAL], axis=1))[
            "contact_stress"][0]
        theirs = np.zeros((3, 3))
        for c, (i, j) in zip(VOIGT, VOIGT_INDEX, strict=True):
            theirs[i, j] = theirs[j, i] = ser.loc[f.step, f"pvir_{c}"]
        assert np.max(np.abs(ours - theirs)) / np.max(np.abs(theirs)) < 1e-6, f.step
        checked += 1
    assert checked >= 60
    # and the summary's P against LAMMPS's pressure with temp/deform (kinetic part about the
    # imposed profile, ours about the measured one: a few per mille of P here)
    assert s["P_check"] == pytest.approx(s["P"], rel=0.02)
    assert s["T_k_imposed"] >= s["T_k"] > 0


def test_the_same_wall_scene_on_both_engines(run_preset):
    """Rough-wall plane shear, the same scene and data file on LIGGGHTS and LAMMPS: mu, P, phi
    and T_k agree within 3 combined block errors (one realisation each; the tangential contact
    laws differ by 1-4 % per collision, README 'Engines')."""
    a = run_preset("ci-shear", QUICK)
    b = run_preset("ci-shear", {**QUICK, "numerics.engine": "lammps"})
    assert a["engine"] == "liggghts" and b["engine"] == "lammps"
    for key in ("mu", "P", "phi", "T_k"):
        assert abs(z(a[key], a[f"{key}_err"], b[key], b[f"{key}_err"])) < 3, key


def test_engine_refusals_name_the_key(tmp_path, capsys):
    from workbench.cli import main

    cases = [(["geometry.boundary=lees_edwards"], "no Lees-Edwards shear"),
             (["numerics.engine=lammps", "effects.rolling_friction=true",
               "contact.rolling_friction=0.1"], "effects.rolling_friction"),
             (["numerics.engine=lammps", "geometry.boundary=lees_edwards",
               "effects.gravity=true"], "effects.gravity"),
             (["numerics.engine=lammps", "protocol.cessation=true"], "protocol.cessation")]
    for sets, message in cases:
        args = ["run", "ci-shear", "--dry-run"] + [x for s in sets for x in ("--set", s)]
        assert main(args) == 2, sets
        assert message in capsys.readouterr().err
    assert main(["run", "ci-tap", "--set", "numerics.engine=lammps", "--dry-run"]) == 2
    assert "has no lammps template" in capsys.readouterr().err


def test_a_lees_edwards_cell_too_tall_for_its_neighbour_skin_is_refused(capsys):
    """Measured (benchmarks engine_cost, 2026-12-16): ci-shear at 4,000 grains in the 8 d x 8 d
    cross-section (a cell 60 d tall) streams 0.24 skins per step and LAMMPS reported 55 dangerous
    neighbour-list builds. Refused before it runs; the cube it suggests, or a larger skin, runs."""
    from workbench.cli import main
    from workbench.scenes import load_scene

    tall = ["--set", "numerics.engine=lammps", "--set", "geometry.boundary=lees_edwards",
            "--set", "particles.count=4000"]
    assert main(["run", "ci-shear", "--dry-run", *tall]) == 2
    err = capsys.readouterr().err
    assert "particles.count = 4000" in err and "dangerous builds" in err
    cube = float(err.split("geometry.lz_d = ")[1].split()[0])
    skin = float(err.split("numerics.skin_d to >= ")[1].split()[0])
    for fix in ({"geometry.lx_d": cube, "geometry.lz_d": cube}, {"numerics.skin_d": skin + 0.01}):
        load_scene("ci-shear", {**LE, "particles.count": 4000, **fix})
    load_scene("ci-shear", {**LE, "particles.count": 2000})  # 1/8.6 of the skin: ran clean


def test_pressure_control_follows_the_target(run_preset):
    """Box-height feedback under shear: the mean pressure over the window is within 3 of its
    block errors of the 400 Pa target (this short window: +-~3 %; the 2 % bound over a long
    window is test_pressure_within_two_percent), and the flow stays homogeneous."""
    s = run_preset("shear-pressure", {**LE, **QUICK, "protocol.pressure": 400.0,
                                      "protocol.shear_rate": 50.0, "protocol.strain": 10.0})
    assert s["control"] == "pressure"
    assert abs(z(s["P"], s["P_err"], 400.0, 0.0)) < 3 and abs(s["P"] / 400 - 1) < 0.06
    assert abs(s["shear_rate_measured"] / 50.0 - 1) < 0.05


def test_a_killed_lammps_run_resumes_from_its_prepared_packing(tmp_path):
    """As on LIGGGHTS: after the packing is prepared, a lost run resumes from prep.restart
    (re-declaring the pair style, which a LAMMPS restart does not keep; without it the run would
    have no contacts and the output patterns would stop it)."""
    from workbench.runner import plan_job, run_job
    from workbench.scenes import load_scene

    scene = load_scene("ci-shear", {**LE, **QUICK, "protocol.strain": 4.0})
    job = plan_job(scene, out=tmp_path / "job")
    first = run_job(job, progress=False)
    (job.path / "summary.json").unlink()
    job.dir.set_state("created")
    job.dir.set_state("running")
    again = run_job(plan_job(scene, out=tmp_path / "job"), progress=False)
    assert again.resumed and not first.resumed
    screen = (job.path / "screen.txt").read_text()
    assert "WB stage grow" not in screen and "WB stage steady" in screen
    # LAMMPS continues from its restart to round-off, then chaos: the numbers are a fresh
    # realisation of the same steady state, not a copy
    for key in ("P", "mu", "T_k"):
        assert abs(z(again[key], again[f"{key}_err"], first[key], first[f"{key}_err"])) < 4


# --- slow: the quantitative claims at the sizes they need --------------------------

@pytest.mark.slow
def test_slope_within_one_percent(run_preset):
    s = run_preset("ci-shear", {**LE, "particles.count": 2000, "protocol.strain": 22.0,
                                "outputs.frames": 200})
    assert abs(s["shear_rate_measured"] / 50.0 - 1) < 0.01


@pytest.mark.slow
def test_pressure_within_two_percent(run_preset):
    s = run_preset("shear-pressure", {**LE, "particles.count": 2000, "protocol.pressure": 400.0,
                                      "protocol.shear_rate": 50.0, "protocol.strain": 22.0,
                                      "outputs.frames": 200})
    assert abs(s["P"] / 400.0 - 1) < 0.02


@pytest.mark.slow
@pytest.mark.xfail(strict=True, reason="measured: at E = 10 MPa, phi 0.55, T_k/(gamma_dot d)^2 "
                   "rises ~9 % from 16.7 to 50 /s (soft grains); P scales as gamma_dot^2")
def test_bagnold_between_two_rates(run_preset):
    runs = [run_preset("ci-shear", {**LE, "particles.count": 2000, "protocol.strain": 22.0,
                                    "outputs.frames": 200, "protocol.shear_rate": r})
            for r in (50.0 / 3, 50.0)]
    scaled = [(s["P"] / (s["rho_p"] * (s["shear_rate_measured"] * s["d"]) ** 2),
               s["P_err"] / (s["rho_p"] * (s["shear_rate_measured"] * s["d"]) ** 2),
               s["T_k"] / (s["shear_rate_measured"] * s["d"]) ** 2,
               s["T_k_err"] / (s["shear_rate_measured"] * s["d"]) ** 2) for s in runs]
    (p1, e1, t1, f1), (p2, e2, t2, f2) = scaled
    assert abs(z(p1, e1, p2, e2)) < 3
    assert abs(z(t1, f1, t2, f2)) < 3


@pytest.mark.slow
def test_eight_seeds_scatter_like_their_block_errors(run_preset):
    runs = [run_preset("ci-shear", {**LE, "numerics.seed": 1000 + k}) for k in range(8)]
    table = pd.DataFrame([{k: s[k] for k in ("mu", "mu_err", "P", "P_err", "T_k", "T_k_err")}
                          for s in runs])
    for key in ("mu", "P", "T_k"):
        assert table[key].std(ddof=1) <= 1.5 * table[f"{key}_err"].mean(), key
    assert json.dumps([s["phi"] for s in runs]).count("0.55") == 8  # constant volume: exact
