"""Run one scene: render -> job directory -> engine -> summary.

>>> from workbench.scenes import load_scene
>>> plan_job(load_scene("ci-tap"), root="runs").path.name.startswith("ci-tap-")
True
"""

from __future__ import annotations

import dataclasses
import json
import logging
import os
import sys
import time
from pathlib import Path
from typing import Any

from tqdm import tqdm

from dem_inputs import Profile, Rendered, get_engine
from dem_inputs.engine import Engine
from workbench.core import layout
from workbench.core.atomic import atomic_write, atomic_write_json
from workbench.core.names import safe_child
from workbench.jobs import (
    JobDir,
    JobError,
    job_hash,
    job_lock,
    read_plan,
    read_summary,
    sha256_file,
    write_plan,
    write_summary,
)
from workbench.kinds import SceneKind, get_kind
from workbench.scenes import Scene

from .errors import MeasurementError, RunError
from .process import run_process

log = logging.getLogger("workbench.runner")


class Job:
    """A rendered scene bound to its job directory and its engine."""

    def __init__(self, scene: Scene, path: Path, digest: str, rendered: Rendered,
                 engine: Engine):
        self.scene = scene
        self.dir = JobDir(path, digest)
        self.rendered = rendered
        self.engine = engine

    @property
    def path(self) -> Path:
        """The job directory."""
        return self.dir.path

    @property
    def plan(self) -> Any:
        """The typed plan the template rendered (its kind's plan record)."""
        return self.rendered.plan

    @property
    def kind(self) -> SceneKind:
        """The registered scene kind of the job's scene."""
        return get_kind(self.scene.kind)

    def budget(self) -> Any:
        """What the job will cost (steps, snapshots, dump size), from its template."""
        template = self.kind.template(self.engine.name)
        return template.budget(self.scene.data) if template.budget else None

    def summary(self) -> Any:
        """The typed summary of the finished job (verified)."""
        return read_summary(self.path / layout.SUMMARY, expect_job=self.dir.digest)


def plan_job(scene: Scene, out: Path | str | None = None, root: Path | str = "runs") -> Job:
    """Render ``scene`` with its engine's template and choose its directory (``out`` or
    ``root/<name>-<hash12>``)."""
    engine = get_engine(scene.engine)
    template = get_kind(scene.kind).template(engine.name)
    rendered = template.render(scene.data)
    digest = job_hash(scene.canonical_json(), template.version,
                      f"{engine.name} {engine.version()}", rendered.files)
    path = Path(out) if out is not None else safe_child(root, f"{scene.name}-{digest[:12]}")
    return Job(scene, path, digest, rendered, engine)


def _progress_parser(job: Job, bar: tqdm):
    progress = job.kind.progress

    def on_line(line: str) -> None:
        if progress.marker is None:
            value = job.engine.thermo_step(line)
        else:
            m = progress.marker.match(line)
            value = int(m.group(1)) + progress.offset if m else None
        if value is not None:
            bar.n = min(value, bar.total) if bar.total else value
            bar.refresh()

    return on_line


def check_plan(job: Job) -> None:
    """Raise a :class:`JobError` unless ``plan.json`` reads as this job's plan (its checksum
    and job hash; its content may differ from the rendered plan: an extension towards a
    target appends its segments)."""
    read_plan(job.path / layout.PLAN, expect_job=job.dir.digest)


def cached_summary(job: Job) -> Any | None:
    """The summary of a finished job, verified with every record it depends on (the plan:
    its checksum and job hash; the summary: its checksum, job hash and the engine
    files it summarised), or None: not finished, or a record cannot be trusted (then the job
    runs again, from its prepared packing where that is intact, and the reason is logged)."""
    if not job.dir.is_finished():
        return None
    try:
        check_plan(job)
        return read_summary(job.path / layout.SUMMARY, expect_job=job.dir.digest)
    except JobError as exc:
        log.warning("%s", exc)
        return None


def _prepared(job: Job) -> bool:
    """Whether the prepared packing can be resumed from: ``prep.done`` names this job and
    the restart file has the size and SHA-256 recorded when the engine finished writing it."""
    resume = job.plan.resume
    marker = job.path / layout.PREP_DONE
    if resume is None or not marker.exists():
        return False
    try:
        info = json.loads(marker.read_text())
    except (json.JSONDecodeError, UnicodeDecodeError):
        info = None
    restart = job.path / resume.file
    ok = (isinstance(info, dict) and info.get("job") == job.dir.digest and restart.is_file()
          and restart.stat().st_size == info.get("size")
          and sha256_file(restart) == info.get("sha256"))
    if not ok:
        log.warning("%s: the prepared packing (%s) does not match %s; preparing it again",
                    job.path, resume.file, layout.PREP_DONE)
        marker.unlink(missing_ok=True)
    return ok


def _mark_prepared(job: Job) -> None:
    restart = job.path / job.plan.resume.file
    atomic_write_json(job.path / layout.PREP_DONE,
                      {"job": job.dir.digest, "file": job.plan.resume.file,
                       "size": restart.stat().st_size, "sha256": sha256_file(restart)})


def run_job(job: Job, profile: Profile | None = None, progress: bool = True,
            timeout: float | None = None, force: bool = False) -> Any:
    """Run ``job`` unless it already finished; return its summary (a typed record).

    The job directory is locked while this runs: a second process asking for the same job
    waits, then takes it from the cache. A finished job's summary is verified before it is
    returned (``cached``); one that fails a check is run again. A job whose preparation
    finished before (``prep.done`` records the prepared restart's size and checksum, written
    when the engine printed its marker after moving the restart into place) resumes from the
    prepared packing (``resumed``); ``force`` starts from scratch.
    """
    profile = profile or Profile(job.engine)
    job.engine.check_available()
    if profile.engine.name != job.engine.name:
        raise ValueError(f"the launch profile is for {profile.engine.name}, the job for "
                         f"{job.engine.name}")
    if job.dir.foreign():
        raise RunError(f"{job.path} holds another job ({layout.STATUS} hash differs); choose "
                       "another --out or remove that directory")
    with job_lock(job.path, on_wait=lambda: log.warning(
            "%s: another process is running this job; waiting for it", job.path)):
        if not force:
            summary = cached_summary(job)
            if summary is not None:
                log.info("%s: finished before, its summary verified: nothing to run",
                         job.path)
                return dataclasses.replace(summary, cached=True)
        return _run(job, profile, progress, timeout, force)


def _run(job: Job, profile: Profile, progress: bool, timeout: float | None,
         force: bool) -> Any:
    job.path.mkdir(parents=True, exist_ok=True)
    (job.path / layout.SUMMARY).unlink(missing_ok=True)  # a stale summary never looks done
    atomic_write(job.path / layout.SCENE, job.scene.canonical_json() + "\n")
    for name, text in job.rendered.files.items():
        atomic_write(job.path / name, text)
    write_plan(job.path, job.plan, job.dir.digest)
    deck, resumed = job.rendered.deck_name, False
    resume = job.plan.resume
    if resume and force:
        (job.path / layout.PREP_DONE).unlink(missing_ok=True)
    elif resume and _prepared(job):
        deck, resumed = resume.deck, True  # the preparation finished before: skip it
    cmd = profile.command(deck)
    log.info("%s: %s %s", job.path, "resuming from the prepared packing:" if resumed else
             "launching", " ".join(cmd))
    engine_version = job.engine.version()
    job.dir.set_state("created", scene=job.scene.name, kind=job.scene.kind,
                      engine=job.engine.name, command=cmd, np=profile.np,
                      engine_version=engine_version, resumed=resumed)
    unit = job.kind.progress.unit
    bar = tqdm(total=job.plan.progress_total, disable=not progress, file=sys.stderr,
               leave=False, desc=job.scene.name, unit=unit)
    job.dir.set_state("running", pid=os.getpid())
    t0 = time.time()
    progress_line = _progress_parser(job, bar)

    def on_line(line: str) -> None:
        progress_line(line)
        if resume and line.startswith(resume.marker):
            _mark_prepared(job)  # the restart file is complete

    try:
        result = run_process(cmd, job.path, job.engine.patterns, on_line=on_line,
                             timeout=timeout, label=job.engine.label,
                             env=profile.environment)
        try:
            summary = job.kind.summarize(job.path, job.plan)
        except (ValueError, KeyError, OSError) as exc:
            raise MeasurementError(f"{job.engine.label} finished, but its output could not "
                                   f"be measured: {type(exc).__name__}: {exc}",
                                   result.tail, str(job.path), job.engine.label) from exc
    except BaseException as exc:
        tail = getattr(exc, "log_tail", "")
        state = "interrupted" if isinstance(exc, KeyboardInterrupt) else "failed"
        first = str(exc).splitlines()[0] if str(exc) else ""
        job.dir.set_state(state, error=f"{type(exc).__name__}: {first}".rstrip(": "),
                          log_tail=tail[-4000:], wall_time_s=time.time() - t0)
        raise
    finally:
        bar.close()
    for warning in result.warnings:
        log.warning("%s (%s): %s", job.scene.name, job.engine.label, warning)
    summary = dataclasses.replace(
        summary, scene=job.scene.name, hash=job.dir.digest, job_dir=str(job.path),
        engine=job.engine.name, engine_version=engine_version,
        wall_time_s=result.wall_time_s, np=profile.np, warnings=result.warnings,
        cached=False, resumed=resumed)
    write_summary(job.path, summary, job.plan, job.dir.digest)
    job.dir.set_state("finished", wall_time_s=result.wall_time_s)
    return summary


def run_scene(scene: Scene, out: Path | str | None = None, profile: Profile | None = None,
              progress: bool = True, timeout: float | None = None, force: bool = False,
              root: Path | str = "runs") -> Any:
    """Render, run (or reuse) and summarise one scene."""
    return run_job(plan_job(scene, out, root), profile, progress, timeout, force)
