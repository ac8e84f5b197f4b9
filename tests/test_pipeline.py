"""The batch pipeline: sweep expansion and refusal, executors, caching, resume after a kill,
failure reporting, and a Dask LocalCluster sweep equal to the local-pool one.

The LIGGGHTS tests count launches through a wrapper (``$WORKBENCH_LIGGGHTS``) that logs every
deck it is asked to run and then execs the real binary; the version line it prints is the real
one, so the job hashes are those of a plain run.
"""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest

from workbench.pipeline import (
    SweepError,
    check_slots,
    format_states,
    job_states,
    list_sweeps,
    load_sweep,
    run_sweep,
    sweep_from_mapping,
)
from workbench.pipeline.executors import jobqueue_config

TINY = {"protocol.strain": 4.0, "protocol.steady_strain": 1.0, "outputs.frames": 30,
        "protocol.grow_steps": 4000, "protocol.relax_steps": 1500}
TINY_SWEEP = f"""
[sweep]
name = "tiny"

[[study]]
base = "ci-shear"
set = {json.dumps(TINY).replace('": ', '" = ')}
grid = {{"protocol.volume_fraction" = [0.55, 0.57], "protocol.shear_rate" = [50.0, 100.0]}}
"""


# --- expansion and refusal (no LIGGGHTS) --------------------------------------------------

def test_grid_cases_and_seeds_expand_to_concrete_scenes():
    sw = sweep_from_mapping({"base": "ci-shear",
                             "grid": {"protocol.shear_rate": [25, 50],
                                      "protocol.volume_fraction": [0.55, 0.57]},
                             "cases": [{}, {"protocol.cessation": True}], "seeds": [1, 2]})
    assert len(sw.cases) == 2 * 2 * 2 * 2
    combos = {(c.scene.get("protocol.shear_rate"), c.scene.get("protocol.volume_fraction"),
               c.scene.get("protocol.cessation"), c.scene.get("numerics.seed"))
              for c in sw.cases}
    assert len(combos) == 16
    # the base's own values stay where the sweep does not override them
    assert {c.scene.get("contact.friction") for c in sw.cases} == {0.5}


def test_bad_grid_is_refused_naming_key_and_value():
    with pytest.raises(SweepError) as err:
        sweep_from_mapping({"base": "ci-shear",
                            "grid": {"protocol.volume_fraction": [0.55, 0.8],
                                     "protocol.shear_rat": [10]}})
    text = str(err.value)
    assert "protocol.shear_rat" in text and "unknown key" in text
    with pytest.raises(SweepError) as err:
        sweep_from_mapping({"base": "ci-shear", "grid": {"protocol.volume_fraction": [0.55, 0.8]}})
    text = str(err.value)
    assert "protocol.volume_fraction = 0.8" in text and "0 < value < 0.74" in text


@pytest.mark.parametrize("raw, needle", [
    ({"base": "no-such-preset"}, "neither a scene file nor a preset"),
    ({"base": "ci-shear", "gird": {}}, "study[0].gird"),
    ({"base": "ci-shear", "grid": {"protocol.shear_rate": 50}}, "non-empty list"),
    ({"base": "ci-shear", "seeds": [-1]}, "study[0].seeds"),
    ({"sweep": {"nmae": "x"}, "base": "ci-shear"}, "sweep.nmae"),
    ({"sweep": {"target": ["nu=0.1"]}, "base": "ci-shear"}, "sweep.target"),
])
def test_malformed_sweeps_are_refused(raw, needle):
    with pytest.raises(SweepError) as err:
        sweep_from_mapping(raw)
    assert needle in str(err.value)


def test_a_job_both_fitted_and_held_out_is_refused_before_anything_runs(tmp_path):
    """A grid point of a fitted study that a held-out study repeats is one job: it was fitted
    or held out by whichever case came first; the sweep is refused, naming both studies and
    the case (the same scene with other studies' labels stays one job, as before)."""
    fit = {"base": "ci-shear", "label": "fit", "grid": {"protocol.shear_rate": [25.0, 35.0]}}
    held = {"base": "ci-shear", "label": "held", "held_out": True,
            "set": {"protocol.shear_rate": 35.0}}
    with pytest.raises(SweepError) as err:
        sweep_from_mapping({"study": [fit, held]})
    text = str(err.value)
    assert "study.held_out" in text and "'fit' (fit[protocol.shear_rate=35.0])" in text
    assert "held-out study 'held' (held[protocol.shear_rate=35.0])" in text
    assert "25.0" not in text  # only the shared job is named
    twice = {**fit, "label": "again"}   # two fitted studies sharing a job: still fine
    assert len(sweep_from_mapping({"study": [fit, twice]}).cases) == 4
    elsewhere = {**held, "set": {"protocol.shear_rate": 50.0}}
    assert sum(c.held_out for c in sweep_from_mapping({"study": [fit, elsewhere]}).cases) == 1
    # a sweep put together in code is refused by run_sweep, before it plans or runs a job
    from dataclasses import replace

    sw = sweep_from_mapping({"study": [fit]})
    sw.cases.append(replace(sw.cases[1], study="held", held_out=True))
    with pytest.raises(SweepError, match="held-out study 'held'"):
        run_sweep(sw, runs=tmp_path / "runs", progress=False)
    assert not (tmp_path / "runs").exists()


def test_bundled_sweeps_validate():
    assert {"ci", "demo"} <= set(list_sweeps())
    for name in list_sweeps():
        assert load_sweep(name).cases


def test_jobs_times_ranks_may_not_oversubscribe():
    check_slots(2, 1, cores=2)
    with pytest.raises(ValueError, match="allowed jobs x np <= 2"):
        check_slots(1, 3, cores=2)


def test_cluster_file_is_checked(tmp_path):
    f = tmp_path / "c.toml"
    f.write_text('type = "slurm"\njobs = 3\n[options]\ncores = 8\nmemory = "16GB"\n')
    assert jobqueue_config(f) == ("SLURMCluster", 3, {"cores": 8, "memory": "16GB"})
    f.write_text('type = "condor"\n')
    with pytest.raises(ValueError, match="allowed one of"):
        jobqueue_config(f)


def test_status_lists_states_and_spots_interrupted_jobs(tmp_path):
    import socket

    host = socket.gethostname()
    for name, st in (("a-1", {"state": "finished"}), ("b-2", {"state": "failed", "error": "boom"}),
                     ("c-3", {"state": "running", "pid": 2**22 + 12345, "host": host}),
                     ("d-4", {"state": "finished", "extending": 1, "pid": 2**22 + 12346})):
        (tmp_path / name).mkdir()
        (tmp_path / name / "status.json").write_text(json.dumps({"host": host, **st}))
    for name in ("a-1", "d-4"):
        (tmp_path / name / "summary.json").write_text("{}")
    states = {r["job"]: r["state"] for r in job_states(tmp_path)}
    # a-1's summary has no checksum: not trusted (a finished job with a sealed summary is
    # listed as finished: tests/test_reliability.py)
    assert states == {"a-1": "corrupt", "b-2": "failed", "c-3": "interrupted",
                      "d-4": "interrupted"}
    text = format_states(job_states(tmp_path))
    assert text.splitlines()[0] == "1 corrupt, 1 failed, 2 interrupted" and "boom" in text


# --- real sweeps -------------------------------------------------------------------------

@pytest.fixture(scope="module")
def wrapper(tmp_path_factory):
    """A LIGGGHTS wrapper that logs each deck run; decks of scenes named 'failme' fail."""
    d = tmp_path_factory.mktemp("bin")
    log = d / "launches.log"
    script = d / "liggghts"
    real = shutil.which("liggghts") or "liggghts"
    script.write_text(f"""#!/bin/sh
for a in "$@"; do
  if [ -f "$a" ] && grep -q "scene 'failme'" "$a"; then
    echo "ERROR: injected failure for the test"; exit 3
  fi
done
case " $* " in *" -in "*) echo "$PWD" >> {log};; esac
exec {real} "$@"
""")
    script.chmod(0o755)
    return script, log


@pytest.fixture
def use_wrapper(wrapper, monkeypatch):
    script, log = wrapper
    monkeypatch.setenv("WORKBENCH_LIGGGHTS", str(script))
    return log


def _launches(log: Path) -> int:
    return len(log.read_text().splitlines()) if log.exists() else 0


def _table(summary) -> pd.DataFrame:
    return pd.read_csv(summary["table"]).sort_values("run_id").reset_index(drop=True)


@pytest.fixture(scope="module")
def tiny_file(tmp_path_factory):
    f = tmp_path_factory.mktemp("sweeps") / "tiny.toml"
    f.write_text(TINY_SWEEP)
    return f


@pytest.fixture(scope="module")
def reference(tiny_file, tmp_path_factory, wrapper):
    """The uninterrupted local-pool sweep, run twice: (first summary, second summary,
    launches during the first, launches during the second)."""
    script, log = wrapper
    old = os.environ.get("WORKBENCH_LIGGGHTS")
    os.environ["WORKBENCH_LIGGGHTS"] = str(script)
    try:
        runs = tmp_path_factory.mktemp("ref")
        n0 = _launches(log)
        first = run_sweep(load_sweep(tiny_file), runs=runs, jobs=2, progress=False)
        n1 = _launches(log)
        # the cache is what is tested the second time: no fit (the first run's is checked)
        second = run_sweep(load_sweep(tiny_file), runs=runs, jobs=2, progress=False, fit=False)
        n2 = _launches(log)
    finally:
        if old is None:
            os.environ.pop("WORKBENCH_LIGGGHTS")
        else:
            os.environ["WORKBENCH_LIGGGHTS"] = old
    return first, second, n1 - n0, n2 - n1


@pytest.mark.liggghts
@pytest.mark.serial
def test_second_run_of_a_sweep_launches_nothing(reference):
    first, second, launched_first, launched_second = reference
    assert first["jobs_total"] == 4 and first["jobs_run"] == 4 and first["jobs_failed"] == 0
    assert launched_first == 4
    assert second["jobs_cached"] == 4 and second["jobs_run"] == 0 and launched_second == 0
    pd.testing.assert_frame_equal(_table(first), _table(second))
    assert Path(first["tables"]["results_parquet"]).exists()
    assert {"jobs_total", "jobs_run", "jobs_cached", "jobs_failed", "table", "fits"} <= set(first)


def _procs_in(folder: Path) -> list[int]:
    """PIDs whose working directory lies under ``folder``."""
    pids = []
    for p in Path("/proc").glob("[0-9]*"):
        try:
            if str(Path(os.readlink(p / "cwd"))).startswith(str(folder)):
                pids.append(int(p.name))
        except OSError:
            continue
    return pids


@pytest.mark.liggghts
@pytest.mark.serial
def test_killed_sweep_resumes_with_the_same_table(reference, tiny_file, tmp_path, use_wrapper):
    runs = tmp_path / "runs"
    cmd = [sys.executable, "-m", "workbench", "sweep", str(tiny_file), "--runs", str(runs),
           "--jobs", "1", "--json"]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.time() + 300
    while time.time() < deadline:
        if any(r["state"] == "finished" for r in job_states(runs)):
            break
        time.sleep(0.2)
    else:
        proc.kill()
        pytest.fail("no job finished within 300 s")
    proc.send_signal(signal.SIGKILL)  # the machine is lost: no clean-up runs
    proc.wait()
    time.sleep(1.0)
    assert _procs_in(runs) == []  # workers and LIGGGHTS died with the sweep
    finished_before = sum(r["state"] == "finished" for r in job_states(runs))
    assert 1 <= finished_before < 4

    resumed = run_sweep(load_sweep(tiny_file), runs=runs, jobs=2, progress=False, fit=False)
    assert resumed["jobs_cached"] == finished_before
    assert resumed["jobs_run"] == 4 - finished_before and resumed["jobs_failed"] == 0
    # deterministic serial LIGGGHTS: the resumed table equals the uninterrupted one exactly
    pd.testing.assert_frame_equal(_table(resumed), _table(reference[0]))


@pytest.mark.liggghts
@pytest.mark.serial
def test_failed_job_is_reported_and_the_others_finish(tmp_path, use_wrapper):
    f = tmp_path / "fail.toml"
    f.write_text(f"""
base = "ci-shear"
set = {json.dumps(TINY).replace('": ', '" = ')}
cases = [{{}}, {{"scene.name" = "failme"}}]
""")
    from workbench.cli import main

    rc = main(["sweep", str(f), "--runs", str(tmp_path / "runs"), "--jobs", "2"])
    assert rc == 1
    summary = json.loads((tmp_path / "runs" / "report-fail" / "sweep.json").read_text())
    assert summary["jobs_failed"] == 1 and summary["jobs_run"] == 1
    failure = summary["failures"][0]
    assert "failme" in failure["path"] and "injected failure" in failure["log_tail"]
    states = {r["job"].split("-")[0]: r["state"] for r in job_states(tmp_path / "runs")}
    assert states == {"ci": "finished", "failme": "failed"}


@pytest.mark.liggghts
@pytest.mark.serial
def test_dask_localcluster_sweep_equals_the_local_pool(reference, tiny_file, tmp_path,
                                                       use_wrapper):
    distributed = pytest.importorskip("distributed")
    from workbench.pipeline import DaskExecutor

    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  host="127.0.0.1", dashboard_address=None) as cluster:
        ex = DaskExecutor(cluster.scheduler_address)
        try:
            assert ex.jobs == 2
            # two of the four jobs (one per Dask worker): the rows of the local pool's table
            half = tmp_path / "half.toml"
            half.write_text(TINY_SWEEP.replace("[0.55, 0.57]", "[0.57]"))
            summary = run_sweep(load_sweep(half), runs=tmp_path / "runs", executor=ex,
                                progress=False, fit=False)
        finally:
            ex.close()
    assert summary["jobs_run"] == 2 and summary["jobs_failed"] == 0
    ref = _table(reference[0])
    ours = _table(summary)
    assert len(ours) == 2 and set(ours["run_id"]) < set(ref["run_id"])
    pd.testing.assert_frame_equal(ours, ref[ref["run_id"].isin(ours["run_id"])]
                                  .reset_index(drop=True))


def test_cluster_file_builds_the_jobqueue_cluster_it_describes(tmp_path, monkeypatch):
    """No Slurm here: a stand-in dask_jobqueue records what the executor asks of it."""
    import types

    from workbench.pipeline.executors import jobqueue_cluster

    made = {}

    class FakeSLURMCluster:
        def __init__(self, **options):
            made["options"] = options

        def scale(self, jobs):
            made["jobs"] = jobs

    monkeypatch.setitem(sys.modules, "dask_jobqueue",
                        types.SimpleNamespace(SLURMCluster=FakeSLURMCluster))
    f = tmp_path / "slurm.toml"
    f.write_text('type = "slurm"\njobs = 4\n[options]\ncores = 16\nprocesses = 16\n'
                 'memory = "64GB"\nwalltime = "02:00:00"\n')
    cluster = jobqueue_cluster(f)
    assert isinstance(cluster, FakeSLURMCluster)
    assert made == {"options": {"cores": 16, "processes": 16, "memory": "64GB",
                                "walltime": "02:00:00"}, "jobs": 4}


@pytest.mark.liggghts
@pytest.mark.mpi
@pytest.mark.serial
def test_mpi_ranks_inside_sweep_jobs(tmp_path, use_wrapper):
    """--np 2 runs each job as mpirun -np 2; the job records it and the sweep succeeds."""
    sw = sweep_from_mapping({"base": "ci-shear", "set": TINY})
    out = run_sweep(sw, runs=tmp_path, jobs=1, np=2, progress=False, fit=False)
    assert out["jobs_run"] == 1 and out["jobs_failed"] == 0
    status = json.loads((Path(out["jobs"][0]["path"]) / "status.json").read_text())
    assert status["np"] == 2 and "mpirun" in " ".join(status["command"])


def test_dry_run_lists_jobs_and_launches_nothing(tmp_path, capsys):
    from workbench.cli import main

    rc = main(["sweep", "ci", "--runs", str(tmp_path / "runs"), "--dry-run", "--json"])
    rows = json.loads(capsys.readouterr().out)
    assert rc == 0 and len(rows) == 4 and {r["state"] for r in rows} == {"pending"}
    runs = tmp_path / "runs"
    assert not runs.exists() or not any(runs.iterdir())  # no job directory was created
