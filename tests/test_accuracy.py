"""Target-accuracy runs and the statistical errors they rely on, checked by seeded replicas.

Independent references: the spread of 6 seeded replicas (for the block-averaged errors and for
the target-accuracy runs) and an uninterrupted run as long as an extended one.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from workbench.cli import main
from workbench.pipeline import run_sweep, sweep_from_mapping
from workbench.runner import parse_target, plan_job, run_scene, run_to_target
from workbench.scenes import load_scene

SHORT = {"protocol.strain": 5.0, "protocol.steady_strain": 1.0, "outputs.frames": 40,
         "protocol.grow_steps": 4000, "protocol.relax_steps": 1500}
SEEDS = list(range(101, 107))


@pytest.mark.parametrize("text, message", [("mu", "NAME=VALUE"), ("nu=0.1", "allowed"),
                                           ("mu=-1", "> 0"), ("P=x%", "not a number")])
def test_bad_targets_are_refused(text, message):
    with pytest.raises(ValueError, match=message):
        parse_target(text)


@pytest.mark.parametrize("override", ["protocol.cessation=true",
                                      "outputs.observables=['stress', 'contacts']"])
def test_target_refused_before_running_where_it_cannot_extend(tmp_path, override, capsys):
    rc = main(["run", "ci-shear", "--set", override, "--target", "mu=0.01",
               "--out", str(tmp_path / "job")])
    assert rc == 2 and "--target" in capsys.readouterr().err
    assert not (tmp_path / "job").exists()


@pytest.mark.liggghts
def test_extended_run_meets_its_target_and_agrees_with_a_long_run(tmp_path):
    scene = load_scene("ci-shear", SHORT)
    job = plan_job(scene, root=tmp_path)
    s = run_to_target(job, [parse_target("mu=0.005")], max_strain=40)
    t = s["target"]
    assert t["reached"] and t["extensions"] >= 1 and s["mu_err"] <= 0.005
    # every snapshot of every segment counted once
    frames = sum(seg["steps"] for seg in json_plan(job)["segments"]) // json_plan(job)[
        "dump_every"]
    assert s["n_frames"] in (frames, frames + 1)
    # a run asked for again with the same target is cached and not extended
    again = run_to_target(plan_job(scene, root=tmp_path), [parse_target("mu=0.005")], 40)
    assert again["target"]["extensions"] == t["extensions"]
    # an uninterrupted run over the same total strain: the same physics within the errors
    long = run_scene(load_scene("ci-shear", {**SHORT, "protocol.strain": 1.0 + t[
        "window_strain"]}), progress=False, root=tmp_path / "long")
    for key in ("mu", "P", "T_k", "phi"):
        z = (s[key] - long[key]) / math.hypot(s[f"{key}_err"], long[f"{key}_err"])
        assert abs(z) < 3, (key, z)


def json_plan(job):
    import json

    return json.loads((job.path / "plan.json").read_text())


def _replicas(tmp_path, target=None):
    raw = {"base": "ci-shear", "set": SHORT, "seeds": SEEDS}
    if target:
        raw["sweep"] = {"target": [target], "max_strain": 60.0}
    out = run_sweep(sweep_from_mapping(raw), runs=tmp_path, jobs=2, progress=False, fit=False)
    assert out["jobs_failed"] == 0
    import pandas as pd

    return pd.read_csv(out["table"]), pd.read_csv(out["tables"]["replicas"])


@pytest.fixture(scope="module")
def replica_runs(tmp_path_factory):
    """The 6 seeded replicas, run once: the replica table reads them, the target test extends
    a copy of them (the same jobs: a target does not enter the job hash)."""
    runs = tmp_path_factory.mktemp("replicas")
    return runs, _replicas(runs)


@pytest.mark.liggghts
@pytest.mark.serial
def test_replica_table_of_seeded_runs(replica_runs):
    """6 seeded replicas form one group whose mean, spread and error of the mean are those of
    the per-run table. (Measured here, not asserted: the spread exceeds the
    block-averaged errors, by 1.4x for mu and 2-4x for P, T_k and phi on this setting, because
    each seed builds its own rough walls, with its own slip and slab packing; see README.)"""
    runs, reps = replica_runs[1]
    assert len(reps) == 1 and int(reps["n_replicas"].iloc[0]) == len(SEEDS) == len(runs)
    r = reps.iloc[0]
    for key in ("mu", "P", "T_k", "phi"):
        assert r[f"{key}_mean"] == pytest.approx(runs[key].mean(), rel=1e-12)
        assert r[f"{key}_std"] == pytest.approx(runs[key].std(ddof=1), rel=1e-12)
        # the one replica estimator: max(spread, mean block error) / sqrt(n)
        expect = max(runs[key].std(ddof=1), runs[f"{key}_err"].mean()) / math.sqrt(len(SEEDS))
        assert r[f"{key}_err"] == pytest.approx(expect, rel=1e-12)
        assert r[f"{key}_spread_ratio"] == pytest.approx(
            runs[key].std(ddof=1) / runs[f"{key}_err"].mean(), rel=1e-12)


@pytest.mark.liggghts
@pytest.mark.serial
def test_sweep_target_extends_every_replica_until_its_error_is_met(replica_runs, tmp_path):
    """Each replica extends until its own error meets the target; checked by the replicas,
    their spread is within 1.5 x the target (measured with 8 seeds: 0.0041 for a target of
    0.006; here 6 seeds and 0.007). The replicas start from a copy of the finished runs of the
    replica table (cached, then extended)."""
    import shutil

    target = 0.007
    copy = tmp_path / "runs"
    shutil.copytree(replica_runs[0], copy, symlinks=True)
    before = replica_runs[1][0]
    assert (before["mu_err"] > target).any()  # there is something to extend
    runs, _ = _replicas(copy, f"mu={target}")
    assert (runs["mu_err"] <= target).all() and np.isfinite(runs["mu"]).all()
    assert runs["mu"].std(ddof=1) <= 1.5 * target


def test_accuracy_study_settings_validate_and_findings_read_the_table():
    import pandas as pd

    from benchmarks.accuracy_study import BASE, findings, knob_cases

    for settings in knob_cases().values():
        assert len(settings) >= 4
        for _, over in settings:
            load_scene("ci-shear", {**BASE, **over})  # every setting is a valid scene
    # a synthetic table: err ~ cost^-1/2 for one knob, flat for the other
    rows = []
    for knob, errs, zs in (("a", [0.04, 0.02, 0.01], [5.0, 1.0, 0.0]),
                           ("b", [0.01, 0.01, 0.01], [0.5, 3.0, 0.0])):
        for i, (e, z) in enumerate(zip(errs, zs, strict=True)):
            rows.append({"knob": knob, "value": float(i), "reference": i == 2,
                         "cpu_s": 4.0**i, "mu_err_rel": e,
                         **{f"{k}_z": z for k in ("mu", "P", "T_k", "phi")}})
    f = findings(pd.DataFrame(rows))
    assert f["per_knob"]["a"]["slope_err_mu_vs_cost"] == pytest.approx(-0.5)
    assert f["per_knob"]["a"]["converged_from"] == 1.0  # |z| < 2 from setting 1 on
    assert f["per_knob"]["b"]["converged_from"] is None  # setting 1 is 3 sigma off
    assert f["per_knob"]["b"]["mu_error_saturates_from"] == 0.0
    assert f["cheapest_accuracy"] == "a"


@pytest.mark.liggghts
def test_pressure_controlled_run_extends_and_keeps_its_load(tmp_path):
    """Reference: the applied load. The rigid, loaded top wall is rebuilt from each restart;
    the wall stress over all segments must still equal the 200 Pa load."""
    scene = load_scene("shear-pressure", {"protocol.strain": 4.0, "protocol.steady_strain": 1.0,
                                          "outputs.frames": 30})
    s = run_to_target(plan_job(scene, root=tmp_path), [parse_target("P=4%")], max_strain=40)
    assert s["target"]["reached"] and s["target"]["extensions"] >= 1
    assert s["P_err"] <= 0.04 * s["P"]
    assert abs(s["sigma_yy_wall"] - 200.0) < 3 * s["sigma_yy_wall_err"]


@pytest.mark.liggghts
def test_an_extension_killed_midway_is_run_again_without_double_counting(tmp_path):
    import json
    import signal
    import subprocess
    import sys
    import time

    out = tmp_path / "job"
    cmd = [sys.executable, "-m", "workbench", "run", "ci-shear", "--out", str(out),
           "--target", "mu=0.005", "--max-strain", "60"] + \
        [f"--set={k}={v}" for k, v in SHORT.items()]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.time() + 300
    while time.time() < deadline and not (out / "screen.extend1.txt").exists():
        time.sleep(0.1)
    time.sleep(1.0)  # LIGGGHTS is inside extension 1
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    plan = json.loads((out / "plan.json").read_text())
    assert len(plan["segments"]) == 1  # the killed extension was never recorded
    assert main(["run", "ci-shear", "--out", str(out), "--target", "mu=0.005",
                 "--max-strain", "60"] + [f"--set={k}={v}" for k, v in SHORT.items()]) == 0
    plan = json.loads((out / "plan.json").read_text())
    s = json.loads((out / "summary.json").read_text())
    window = sum(seg["steps"] for seg in plan["segments"])
    assert window == plan["step_steady_end"] - plan["step_steady_start"]
    assert s["target"]["reached"] and s["mu_err"] <= 0.005
    assert s["n_frames"] in (window // plan["dump_every"], window // plan["dump_every"] + 1)
