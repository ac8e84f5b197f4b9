"""Nothing escapes, nothing is trusted blindly, nothing is lost: the fault matrix on the toy
kind and its fake engine (tests/toykind.py), which keeps it fast. Each case ends with the
number of a clean run (2 x 21 = 42) and says whether the engine had to run again.

Reference for "identical to a clean run": the toy engine's answer, deterministic; where the
prepared packing is reused, the resume deck (no ``prepare``) must be the one launched.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

from workbench.cli import main
from workbench.jobs import read_job
from workbench.pipeline import job_states
from workbench.runner import plan_job, run_job
from workbench.scenes import SceneError, load_scene


def launches(job) -> list[str]:
    path = job.path / "launches.txt"
    return path.read_text().split() if path.exists() else []


def fresh(tmp_path, **overrides):
    scene = load_scene("toy-preset", {f"protocol.{k}": v for k, v in overrides.items()})
    return plan_job(scene, root=tmp_path / "runs")


def first_run(tmp_path, **overrides):
    job = fresh(tmp_path, **overrides)
    s = run_job(job, progress=False)
    assert s.doubled == 42.0 and launches(job) == ["in.deck"]
    return job


# --- cached results are verified -------------------------------------------------------------

@pytest.mark.parametrize("damage", ["empty", "edited", "truncated", "garbage", "missing"])
def test_a_damaged_summary_is_never_returned_and_the_job_resumes(toy, tmp_path, damage):
    job = first_run(tmp_path)
    path = job.path / "summary.json"
    good = json.loads(path.read_text())
    if damage == "empty":
        path.write_text("{}")
    elif damage == "edited":
        path.write_text(json.dumps({**good, "doubled": 99.0}))
    elif damage == "truncated":
        path.write_text(path.read_text()[:40])
    elif damage == "garbage":
        path.write_bytes(b"\x00\xff binary")
    else:
        path.unlink()
    states = {r["job"]: r["state"] for r in job_states(tmp_path / "runs")}
    assert states[job.path.name] == ("interrupted" if damage == "missing" else "corrupt")
    again = run_job(fresh(tmp_path), progress=False)
    assert again.doubled == 42.0 and not again.cached
    assert launches(job) == ["in.deck", "in.resume"]  # the prepared packing was reused


@pytest.mark.parametrize("damage", ["empty", "edited", "other-job", "garbage", "missing"])
def test_a_damaged_plan_of_a_finished_job_is_never_trusted(toy, tmp_path, damage, caplog):
    """The summary is intact, the plan it was measured with is not: not cached, listed
    corrupt, rerun from the prepared packing, saying what was found."""
    from workbench.jobs.seal import seal

    job = first_run(tmp_path)
    path = job.path / "plan.json"
    good = json.loads(path.read_text())
    body = {k: v for k, v in good.items() if k not in ("job", "checksum")}
    if damage == "empty":
        path.write_text("{}")
    elif damage == "edited":
        path.write_text(json.dumps({**good, "value": 30.0}))
    elif damage == "other-job":  # a valid plan, sealed with another job's hash
        path.write_text(json.dumps(seal(body, "0" * 64)))
    elif damage == "garbage":
        path.write_bytes(b"\x00\xff binary")
    else:
        path.unlink()
    states = {r["job"]: r["state"] for r in job_states(tmp_path / "runs")}
    assert states[job.path.name] == "corrupt"
    again = run_job(fresh(tmp_path), progress=False)
    assert again.doubled == 42.0 and not again.cached
    assert launches(job) == ["in.deck", "in.resume"]  # the prepared packing was reused
    assert "plan.json" in caplog.text
    assert read_job(job.path).plan.value == 21.0  # rewritten by the run
    assert run_job(fresh(tmp_path), progress=False).cached


def test_a_changed_engine_output_invalidates_its_summary(toy, tmp_path):
    job = first_run(tmp_path)
    (job.path / "toy.out").write_text("99.0 and more\n")
    again = run_job(fresh(tmp_path), progress=False)
    assert again.doubled == 42.0 and not again.cached


def test_a_summary_of_another_job_is_refused(toy, tmp_path):
    a = first_run(tmp_path)
    b = run_job(fresh(tmp_path, value=30.0), progress=False)
    assert b.doubled == 60.0
    other = fresh(tmp_path, value=30.0)
    (a.path / "summary.json").write_text((other.path / "summary.json").read_text())
    again = run_job(fresh(tmp_path), progress=False)
    assert again.doubled == 42.0 and not again.cached


@pytest.mark.parametrize("damage", ["truncated", "marker-garbage", "marker-other-job"])
def test_a_damaged_prepared_packing_is_prepared_again(toy, tmp_path, damage, caplog):
    job = first_run(tmp_path)
    (job.path / "summary.json").unlink()  # the job died after its preparation
    if damage == "truncated":
        restart = job.path / "prep.restart"
        restart.write_text(restart.read_text()[:100])
    elif damage == "marker-garbage":
        (job.path / "prep.done").write_text("nonsense")
    else:
        info = json.loads((job.path / "prep.done").read_text())
        (job.path / "prep.done").write_text(json.dumps({**info, "job": "0" * 64}))
    again = run_job(fresh(tmp_path), progress=False)
    assert again.doubled == 42.0 and not again.resumed
    assert launches(job) == ["in.deck", "in.deck"]
    assert "preparing it again" in caplog.text


def test_garbage_status_breaks_no_listing_and_reruns(toy, tmp_path, capsys):
    job = first_run(tmp_path)
    other = run_job(fresh(tmp_path, value=30.0), progress=False)
    (job.path / "status.json").write_text("{not json")
    assert main(["status", str(tmp_path / "runs")]) == 0
    out = capsys.readouterr().out
    assert "1 corrupt, 1 finished" in out and Path(other.job_dir).name in out
    again = run_job(fresh(tmp_path), progress=False)
    assert again.doubled == 42.0


def test_a_missing_status_is_listed_corrupt_and_reruns(toy, tmp_path, capsys):
    job = first_run(tmp_path)
    other = run_job(fresh(tmp_path, value=30.0), progress=False)
    (job.path / "status.json").unlink()
    assert main(["status", str(tmp_path / "runs")]) == 0
    out = capsys.readouterr().out
    assert "1 corrupt, 1 finished" in out and job.path.name in out, out
    assert Path(other.job_dir).name in out and "status.json is missing" in out
    again = run_job(fresh(tmp_path), progress=False)
    assert again.doubled == 42.0 and not again.cached
    states = {r["job"]: r["state"] for r in job_states(tmp_path / "runs")}
    assert states[job.path.name] == "finished"


@pytest.mark.parametrize("how", ["moved", "copied"])
def test_a_moved_job_reports_where_it_is(toy, tmp_path, how, capsys):
    import shutil

    job = first_run(tmp_path)
    there = tmp_path / "elsewhere" / "job"
    (shutil.move if how == "moved" else shutil.copytree)(job.path, there)
    assert read_job(there).summary.job_dir == str(there)
    again = run_job(plan_job(job.scene, out=there), progress=False)
    assert again.cached and again.job_dir == str(there)
    assert main(["run", "toy-preset", "--out", str(there)]) == 0
    assert f"in {there} (cached" in capsys.readouterr().out


def test_a_damaged_plan_is_refused_when_read_and_rewritten_by_a_run(toy, tmp_path):
    from workbench.jobs import JobError

    job = first_run(tmp_path)
    (job.path / "plan.json").write_text('{"kind": "toy"')
    with pytest.raises(JobError, match="plan.json: not valid JSON"):
        read_job(job.path)
    (job.path / "summary.json").unlink()
    assert run_job(fresh(tmp_path), progress=False).doubled == 42.0
    assert read_job(job.path).plan.value == 21.0


# --- kills at each phase ---------------------------------------------------------------------

def test_kill_during_the_run_then_resume(toy, tmp_path):
    """SIGKILL the engine's process group after the packing is prepared: the rerun resumes
    from it and gives the clean number; killed before the marker, it starts from scratch."""
    for after_marker, expect in ((True, ["in.deck", "in.resume"]), (False, ["in.deck", "in.deck"])):
        root = tmp_path / ("after" if after_marker else "before")
        job = plan_job(load_scene("toy-preset", {"protocol.pause": 0.2, "protocol.steps": 300}),
                       root=root)
        result = {}

        def target(job=job, result=result):
            try:
                run_job(job, progress=False)
            except BaseException as exc:  # noqa: BLE001 - the kill is expected
                result["exc"] = exc

        t = threading.Thread(target=target)
        t.start()
        deadline = time.time() + 30
        while time.time() < deadline:
            screen = job.path / "screen.txt"
            text = screen.read_text() if screen.exists() else ""
            if (after_marker and "WB prep_done" in text) or \
                    (not after_marker and "LIGGGHTS" in text):
                break
            time.sleep(0.05)
        if not after_marker:
            (job.path / "prep.restart").unlink(missing_ok=True)
            (job.path / "prep.done").unlink(missing_ok=True)
        st = json.loads((job.path / "status.json").read_text())
        pgid = os.getpgid(int(_engine_pid(job.path)))
        os.killpg(pgid, signal.SIGKILL)
        t.join(30)
        assert "exc" in result  # the engine died: a failed run, recorded
        assert json.loads((job.path / "status.json").read_text())["state"] == "failed"
        assert st["state"] == "running"
        scene = load_scene("toy-preset", {"protocol.pause": 0.2, "protocol.steps": 300})
        again = run_job(plan_job(scene, root=root), progress=False)
        assert again.doubled == 42.0 and launches(job) == expect, after_marker


def _engine_pid(job_dir: Path) -> int:
    for proc in Path("/proc").iterdir():
        if not proc.name.isdigit():
            continue
        try:
            if os.readlink(proc / "cwd") == str(job_dir) and \
                    b"fake_engine" in (proc / "cmdline").read_bytes():
                return int(proc.name)
        except OSError:
            continue
    raise AssertionError(f"no engine process in {job_dir}")


# --- one job, one runner ---------------------------------------------------------------------

def test_two_runners_of_one_job_launch_the_engine_once(toy, tmp_path):
    """A second process (here a thread: its own lock file handle) asking for a running job
    waits for it, then takes it from the cache; the engine is launched once."""
    scene = load_scene("toy-preset", {"protocol.pause": 0.05})
    out = []

    def runner():
        out.append(run_job(plan_job(scene, root=tmp_path / "runs"), progress=False))

    threads = [threading.Thread(target=runner) for _ in range(2)]
    for t in threads:
        t.start()
        time.sleep(0.2)
    for t in threads:
        t.join(60)
    job = plan_job(scene, root=tmp_path / "runs")
    assert sorted(s.cached for s in out) == [False, True]
    assert [s.doubled for s in out] == [42.0, 42.0]
    assert launches(job) == ["in.deck"]


def test_two_identical_sweeps_share_jobs_and_both_report_everything(toy, tmp_path):
    from workbench.pipeline import run_sweep, sweep_from_mapping

    raw = {"sweep": {"name": "twice"}, "base": "toy-preset",
           "grid": {"protocol.value": [1.0, 2.0, 3.0]}, "set": {"protocol.pause": 0.05}}
    results = []

    def sweep():
        results.append(run_sweep(sweep_from_mapping(raw), runs=tmp_path / "runs", jobs=1,
                                 progress=False, fit=False))

    threads = [threading.Thread(target=sweep) for _ in range(2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join(120)
    assert len(results) == 2
    for s in results:
        assert s["jobs_failed"] == 0 and s["jobs_total"] == 3
        table = Path(s["tables"]["toy"]).read_text().splitlines()
        assert len(table) == 4 and Path(s["report"]).is_dir()
    total = sum(len((p / "launches.txt").read_text().split())
                for p in (tmp_path / "runs").glob("toy-preset-*"))
    assert total == 3  # each job ran once


# --- names and limits ------------------------------------------------------------------------

@pytest.mark.parametrize("name", ["../../escaped", "/abs/path", "a/b", "bad\x00nul", "two\nlines",
                                  "", "x" * 300, "..", ".hidden", "sp ace"])
def test_unsafe_names_are_refused(name, tmp_path, capsys):
    with pytest.raises(SceneError, match="scene.name"):
        load_scene("ci-shear", {"scene.name": name})
    scene_file = tmp_path / "s.toml"
    scene_file.write_text('[scene]\nkind = "tapping"\nname = ' + json.dumps(name) + "\n")
    assert main(["run", str(scene_file), "--runs", str(tmp_path / "runs")]) == 2
    assert "scene.name" in capsys.readouterr().err
    assert not (tmp_path / "runs").exists() and sorted(os.listdir(tmp_path)) == ["s.toml"]


@pytest.mark.parametrize("name", ["x" * 300, "x" * 300 + ".toml"])
def test_a_name_too_long_for_the_system_is_refused(name, tmp_path, capsys):
    """A scene or sweep base longer than a file name may be is no scene, not an OSError."""
    assert main(["run", name, "--dry-run"]) == 2
    assert "Errno" not in capsys.readouterr().err
    (tmp_path / "s.toml").write_text(f'base = "{name}"\n[sweep]\nname = "fz"\n')
    code = main(["sweep", str(tmp_path / "s.toml"), "--dry-run", "--runs", str(tmp_path / "r")])
    assert code == 2 and "Errno" not in capsys.readouterr().err


def test_unsafe_sweep_names_are_refused(tmp_path):
    from workbench.pipeline import SweepError, sweep_from_mapping

    for name in ("x/../../../ESC", "", "a b", "y" * 65):
        with pytest.raises(SweepError, match="sweep.name"):
            sweep_from_mapping({"sweep": {"name": name}, "base": "ci-shear"})


@pytest.mark.parametrize("args, message", [
    (["--set", "outputs.frames=1000000"], "GB of dumps"),
    (["--set", "protocol.shear_rate=1e6"], "fewer timesteps than snapshots"),
    (["--timeout", "-1"], "not a positive finite number of seconds"),
    (["--timeout", "nan"], "not a positive finite number of seconds"),
    (["--np", "0"], "allowed a whole number >= 1"),
])
def test_limits_are_refused_before_launch(args, message, tmp_path, capsys):
    code = main(["run", "ci-shear", "--runs", str(tmp_path / "runs"), *args])
    assert code == 2 and message in capsys.readouterr().err
    assert not (tmp_path / "runs").exists()


@pytest.mark.parametrize("preset, setting, key, message", [
    ("ci-tap", "protocol.taps=100000", "protocol.taps", "GB of dumps"),
    ("ci-tap", "protocol.frequency=1e-6", "protocol.frequency", "allowed at most 1e+09"),
    ("ci-shear", "protocol.shear_rate=1e-6", "protocol.shear_rate", "allowed at most 1e+09"),
])
def test_costs_are_refused_naming_the_keys_that_matter(preset, setting, key, message,
                                                       tmp_path, capsys):
    for dry in ([], ["--dry-run"]):
        code = main(["run", preset, "--runs", str(tmp_path / "runs"), "--set", setting, *dry])
        err = capsys.readouterr().err
        assert code == 2 and message in err and f"- {key} = " in err, err
        if preset == "ci-tap":  # tapping has no outputs.frames to lower
            assert "outputs.frames" not in err, err
    assert not (tmp_path / "runs").exists()


def test_the_output_bound_can_be_raised(tmp_path, capsys, monkeypatch):
    monkeypatch.delenv("WORKBENCH_MAX_OUTPUT_GB", raising=False)
    args = ["run", "ci-shear", "--dry-run", "--set", "outputs.frames=2000",
            "--set", "particles.count=20000"]
    assert main(args) == 2 and "GB of dumps" in capsys.readouterr().err
    assert main([*args[:1], *args[1:], "--max-output-gb", "100"]) == 0
    assert "to run" in capsys.readouterr().out


@pytest.mark.parametrize("bound", ["nan", "inf", "1e400", "abc", "-1", "0", ""])
def test_an_invalid_output_bound_is_refused_naming_it(bound, tmp_path, capsys, monkeypatch):
    monkeypatch.setenv("WORKBENCH_MAX_OUTPUT_GB", bound)
    code = main(["run", "ci-shear", "--dry-run", "--runs", str(tmp_path / "runs")])
    err = capsys.readouterr().err
    assert code == 2 and "$WORKBENCH_MAX_OUTPUT_GB" in err and "positive finite" in err, err
    assert not (tmp_path / "runs").exists()
    monkeypatch.setenv("WORKBENCH_MAX_OUTPUT_GB", "0.5")  # a valid bound still bounds
    assert main(["run", "ci-shear", "--dry-run", "--set", "outputs.frames=2000",
                 "--set", "particles.count=20000"]) == 2
    assert "allowed up to 0.5 GB" in capsys.readouterr().err


# --- every user error is one line and an exit code -------------------------------------------

ROOT = Path(__file__).resolve().parents[1]  # this checkout's workbench, whatever the cwd


def _cli(*args, cwd=None, env=None):
    path = os.pathsep.join(p for p in (str(ROOT), os.environ.get("PYTHONPATH")) if p)
    return subprocess.run([sys.executable, "-m", "workbench", *args], capture_output=True,
                          text=True, cwd=cwd, timeout=120,
                          env={**os.environ, "PYTHONPATH": path, **(env or {})})


@pytest.mark.parametrize("case", ["binary-scene", "dir-scene", "out-is-file", "out-a-file",
                                  "out-a-file-dry", "unwritable",
                                  "fit-missing", "status-missing", "cg-missing"])
def test_user_errors_are_one_line(case, tmp_path):
    if case == "binary-scene":
        (tmp_path / "s.toml").write_bytes(b"\x89PNG\r\n\x1a\n\x00\x00")
        args = ["run", str(tmp_path / "s.toml")]
    elif case == "dir-scene":
        (tmp_path / "d.toml").mkdir()
        args = ["run", str(tmp_path / "d.toml")]
    elif case == "out-is-file":
        (tmp_path / "f").write_text("x")
        args = ["run", "ci-tap", "--out", str(tmp_path / "f" / "job")]
    elif case.startswith("out-a-file"):  # --out names an existing file itself
        (tmp_path / "f").write_text("x")
        args = ["run", "ci-tap", "--out", str(tmp_path / "f")]
        args += ["--dry-run"] if case.endswith("dry") else []
    elif case == "unwritable":  # a folder nobody may create, root included
        args = ["run", "ci-tap", "--runs", "/proc/workbench-runs"]
    elif case == "fit-missing":
        args = ["fit", str(tmp_path / "nothere.csv")]
    elif case == "status-missing":
        args = ["status", str(tmp_path / "nothere")]
    else:
        args = ["cg", str(tmp_path / "nothere.bin")]
    r = _cli(*args, cwd=tmp_path)
    assert r.returncode == 2, r.stderr
    assert len(r.stderr.strip().splitlines()) <= 4 and "Traceback" not in r.stderr, r.stderr
    assert r.stderr.startswith("workbench: ")
    if case.startswith("out-a-file"):
        assert "a file is in the way" in r.stderr and (tmp_path / "f").read_text() == "x"


def test_json_errors_and_closed_pipes(tmp_path):
    r = _cli("run", "no-such-preset", "--json", cwd=tmp_path)
    assert r.returncode == 2 and json.loads(r.stdout)["exit_code"] == 2
    assert "neither a scene file nor a preset" in json.loads(r.stdout)["error"]
    r = subprocess.run(f"{sys.executable} -m workbench presets | head -c 10 > /dev/null; "
                       "echo ${PIPESTATUS[0]}", shell=True, executable="/bin/bash",
                       capture_output=True, text=True, cwd=tmp_path, timeout=60,
                       env={**os.environ, "PYTHONPATH": str(ROOT)})
    assert "Traceback" not in r.stderr and r.stdout.strip() == "0"


def _closed_stdout(*args, cwd):
    """Run the CLI with its stdout a pipe whose reader has already gone (as `| head -0`)."""
    path = os.pathsep.join(p for p in (str(ROOT), os.environ.get("PYTHONPATH")) if p)
    proc = subprocess.Popen([sys.executable, "-m", "workbench", *args], cwd=cwd,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env={**os.environ, "PYTHONPATH": path})
    proc.stdout.close()
    err = proc.stderr.read()
    return proc.wait(timeout=120), err


def test_a_closed_stdout_changes_no_exit_code(tmp_path):
    """The work is done (or refused) before the reader's going matters: the exit code is the
    one the work earned, every time, and nothing is said about the pipe."""
    from workbench.examples import example_shear_job

    example_shear_job(tmp_path / "runs")  # a finished job that `run ci-shear` takes cached
    cases = [(["run", "ci-shear", "--runs", "runs"], 0),
             (["run", "ci-shear", "--out", "D", "--dry-run"], 0),
             (["status", "runs", "--json"], 0), (["run", "no-such-preset", "--json"], 2)]
    for args, expect in cases:
        for _ in range(2):
            code, err = _closed_stdout(*args, cwd=tmp_path)
            assert code == expect, (args, code, err)
            assert "Traceback" not in err and "pipe" not in err, (args, err)


@pytest.mark.parametrize("jobs", [1, 2])
def test_the_progress_bar_counts_running_jobs_truthfully(toy, tmp_path, monkeypatch, jobs):
    """The bar's ``running=`` is the number of jobs started and not yet back: the workers'
    count while more jobs wait than there are workers, then what is left, and 0 at the end
    (it once counted every job not yet done, running or not). The reference is the number of
    records still outstanding after each one returns."""
    from workbench.pipeline import run as pipeline_run
    from workbench.pipeline import run_sweep, sweep_from_mapping

    shown: list[dict] = []

    class Bar:
        def __init__(self, *a, **k):
            pass

        def set_postfix(self, **k):
            shown.append(k)

        def update(self, n):
            pass

        def close(self):
            pass

    monkeypatch.setattr(pipeline_run, "tqdm", Bar)
    raw = {"sweep": {"name": f"bar{jobs}"}, "base": "toy-preset",
           "grid": {"protocol.value": [1.0, 2.0, 3.0, 4.0, 5.0]}}
    out = run_sweep(sweep_from_mapping(raw), runs=tmp_path / "runs", jobs=jobs, progress=True,
                    fit=False)
    assert out["jobs_failed"] == 0
    running = [k["running"] for k in shown]
    assert running == [min(jobs, 5 - done) for done in range(6)]
    assert shown[-1]["finished"] == 5


@pytest.mark.parametrize("quiet", [False, True])
def test_engine_warnings_reach_the_console_and_the_summary(toy, tmp_path, capsys, quiet):
    """A WARNING line the engine prints (the fake engine prints one for value 7) is shown on
    stderr, naming the scene and engine, and kept in summary.json; ``-q`` silences the console,
    never the summary."""
    args = (["-q"] if quiet else []) + ["run", "toy-preset", "--set", "protocol.value=7",
                                        "--runs", str(tmp_path / "runs")]
    assert main(args) == 0
    err = capsys.readouterr().err
    warning = "WARNING: Contact model 'fake' is not tested (../fake.cpp:7)"
    assert (warning in err) is not quiet
    if not quiet:
        line = next(ln for ln in err.splitlines() if warning in ln)
        assert "toy" in line and "LIGGGHTS" in line
    (job,) = (tmp_path / "runs").glob("toy-preset-*")
    assert warning in json.loads((job / "summary.json").read_text())["warnings"]


def test_verbose_says_what_the_runner_does(toy, tmp_path, capsys):
    """``-v`` adds progress notes (it added only tracebacks): the launch with its command, a
    cached job, a resumed one; without ``-v`` none of them."""
    runs = ["--runs", str(tmp_path / "runs")]
    assert main(["-v", "run", "toy-preset", *runs]) == 0
    err = capsys.readouterr().err
    assert "launching" in err and "in.deck" in err, err
    assert main(["-v", "run", "toy-preset", *runs]) == 0
    assert "finished before, its summary verified: nothing to run" in capsys.readouterr().err
    assert main(["run", "toy-preset", *runs]) == 0
    assert "nothing to run" not in capsys.readouterr().err
