"""Run one scene: render -> job directory -> LIGGGHTS -> summary.

>>> from workbench.scenes import load_scene
>>> plan_job(load_scene("ci-tap"), root="runs").path.name.startswith("ci-tap-")
True
"""

from __future__ import annotations

import os
import re
import sys
import time
from pathlib import Path
from typing import Any

from tqdm import tqdm

import dem_inputs
from workbench.measure.shear import summarize_shear
from workbench.measure.tapping import summarize_tapping
from workbench.scenes import Scene

from .errors import RunError
from .jobdir import JobDir, atomic_write, atomic_write_json, job_hash
from .process import run_process
from .profiles import Profile, SerialProfile, liggghts_version

RE_THERMO = re.compile(r"^\s*(\d+)\s+(\d+)\s+[-+0-9.eE]+")
RE_TAP = re.compile(r"^WB tap (\d+) ")

SUMMARIZERS = {"simple_shear": summarize_shear, "tapping": summarize_tapping}


class Job:
    """A rendered scene bound to its job directory."""

    def __init__(self, scene: Scene, path: Path, digest: str, rendered: dem_inputs.Rendered):
        self.scene = scene
        self.dir = JobDir(path, digest)
        self.rendered = rendered

    @property
    def path(self) -> Path:
        return self.dir.path

    @property
    def plan(self) -> dict[str, Any]:
        return self.rendered.plan


def plan_job(scene: Scene, out: Path | str | None = None, root: Path | str = "runs") -> Job:
    """Render ``scene`` and choose its directory (``out`` or ``root/<name>-<hash12>``)."""
    rendered = dem_inputs.render(scene.data)
    digest = job_hash(scene.canonical_json(), dem_inputs.template_version(scene.kind),
                      liggghts_version(), rendered.files)
    path = Path(out) if out is not None else Path(root) / f"{scene.name}-{digest[:12]}"
    return Job(scene, path, digest, rendered)


def _progress_parser(plan: dict[str, Any], bar: tqdm):
    if plan["kind"] == "tapping":
        def on_line(line: str) -> None:
            m = RE_TAP.match(line)
            if m:
                bar.n = int(m.group(1)) + 1
                bar.refresh()
    else:
        def on_line(line: str) -> None:
            m = RE_THERMO.match(line)
            if m:
                bar.n = min(int(m.group(1)), bar.total)
                bar.refresh()
    return on_line


def run_job(job: Job, profile: Profile | None = None, progress: bool = True,
            timeout: float | None = None, force: bool = False) -> dict[str, Any]:
    """Run ``job`` unless it already finished; return its summary.

    The summary carries ``cached: true`` when nothing was launched. A shear job whose
    preparation finished before (``prep.done`` holds this job's hash, written when LIGGGHTS
    printed its marker after moving ``prep.restart`` into place) resumes from the prepared
    packing with ``in.resume`` (``resumed: true``); ``force`` starts from scratch.
    """
    profile = profile or SerialProfile()
    if job.dir.foreign():
        raise RunError(f"{job.path} holds another job (status.json hash differs); choose "
                       "another --out or remove that directory")
    if job.dir.is_finished() and not force:
        summary = job.dir.summary()
        summary["cached"] = True
        return summary

    job.path.mkdir(parents=True, exist_ok=True)
    atomic_write(job.path / "scene.json", job.scene.canonical_json() + "\n")
    for name, text in job.rendered.files.items():
        atomic_write(job.path / name, text)
    atomic_write_json(job.path / "plan.json", job.plan)
    (job.path / "summary.json").unlink(missing_ok=True)  # a stale summary never looks done
    deck, resumed = job.rendered.deck_name, False
    resume = job.plan.get("resume")
    marker_file = job.path / "prep.done"
    if resume and force:
        marker_file.unlink(missing_ok=True)
    elif resume and marker_file.exists() and marker_file.read_text() == job.dir.digest \
            and (job.path / resume["file"]).exists():
        deck, resumed = resume["deck"], True  # the preparation finished before: skip it
    cmd = profile.command(deck)
    job.dir.set_state("created", scene=job.scene.name, kind=job.scene.kind, command=cmd,
                      np=profile.np, liggghts=liggghts_version(), resumed=resumed)
    total = job.plan.get("total_steps") or job.plan.get("progress_units")
    bar = tqdm(total=total, disable=not progress, file=sys.stderr, leave=False,
               desc=job.scene.name, unit="step" if job.scene.kind != "tapping" else "tap")
    job.dir.set_state("running", pid=os.getpid())
    t0 = time.time()
    progress_line = _progress_parser(job.plan, bar)

    def on_line(line: str) -> None:
        progress_line(line)
        if resume and line.startswith(resume["marker"]):
            atomic_write(marker_file, job.dir.digest)  # the restart file is complete

    try:
        result = run_process(cmd, job.path, on_line=on_line, timeout=timeout)
        summary = SUMMARIZERS[job.scene.kind](job.path, job.plan)
    except BaseException as exc:
        tail = getattr(exc, "log_tail", "")
        job.dir.set_state("failed", error=f"{type(exc).__name__}: {str(exc).splitlines()[0]}",
                          log_tail=tail[-4000:], wall_time_s=time.time() - t0)
        raise
    finally:
        bar.close()
    summary.update(scene=job.scene.name, hash=job.dir.digest, job_dir=str(job.path),
                   wall_time_s=result.wall_time_s, np=profile.np, liggghts=liggghts_version(),
                   warnings=result.warnings, cached=False, resumed=resumed)
    atomic_write_json(job.path / "summary.json", summary)
    job.dir.set_state("finished", wall_time_s=result.wall_time_s)
    return summary


def run_scene(scene: Scene, out: Path | str | None = None, profile: Profile | None = None,
              progress: bool = True, timeout: float | None = None, force: bool = False,
              root: Path | str = "runs") -> dict[str, Any]:
    """Render, run (or reuse) and summarise one scene."""
    return run_job(plan_job(scene, out, root), profile, progress, timeout, force)
