"""Target-accuracy runs: extend a shear job's averaging window until the standard error of the
named observables is below the target, reusing what is already simulated.

A finished shear job keeps its sheared state (``end.restart``). Each extension ``k`` renders
``in.extend{k}`` (``dem_inputs.shear.render(..., extend=...)``), runs it from the previous
segment's restart, appends the segment to ``plan.json`` (only after LIGGGHTS finished, so a
killed extension is simply run again) and re-summarises all segments together. The size of an
extension follows from ``err ~ window^-1/2``: the window is grown to ``1.2 (err/target)^2``
times its length (at least by a quarter), capped by the strain budget.

Targets: ``mu=0.01`` is an absolute standard error in the observable's unit (SI);
``P=2%`` is relative to the value. Observables: mu, mu_s, P, tau, sigma_s, T_k, phi.
"""

from __future__ import annotations

import json
import math
import os
import time
from typing import Any

import dem_inputs.shear as shear_template
from workbench.measure.shear import summarize_shear

from .job import Job, run_job
from .jobdir import atomic_write, atomic_write_json
from .process import run_process
from .profiles import Profile, SerialProfile

TARGETABLE = ("mu", "mu_s", "P", "tau", "sigma_s", "T_k", "phi")


def parse_target(text: str) -> tuple[str, float, bool]:
    """``"mu=0.01"`` -> ``("mu", 0.01, False)``; ``"P=2%"`` -> ``("P", 0.02, True)``.

    >>> parse_target("P=2%"), parse_target("mu=0.01")
    (('P', 0.02, True), ('mu', 0.01, False))
    """
    if "=" not in text:
        raise ValueError(f"--target {text!r}: expected NAME=VALUE, e.g. mu=0.01 or P=2%")
    name, value = (x.strip() for x in text.split("=", 1))
    if name not in TARGETABLE:
        raise ValueError(f"--target {name}: allowed observables {', '.join(TARGETABLE)}")
    relative = value.endswith("%")
    try:
        v = float(value[:-1]) / 100 if relative else float(value)
    except ValueError:
        raise ValueError(f"--target {text!r}: {value!r} is not a number") from None
    if not v > 0:
        raise ValueError(f"--target {text!r}: the target must be > 0")
    return name, v, relative


def _threshold(summary: dict[str, Any], name: str, value: float, relative: bool) -> float:
    return value * abs(summary[name]) if relative else value


def targets_met(summary: dict[str, Any], targets: list[tuple[str, float, bool]]
                ) -> dict[str, dict[str, float | bool]]:
    out = {}
    for name, value, relative in targets:
        thr = _threshold(summary, name, value, relative)
        err = summary.get(f"{name}_err", math.inf)
        out[name] = {"err": err, "target": thr, "met": bool(err <= thr)}
    return out


def check_extendable(job: Job) -> None:
    plan = job.plan
    if plan["kind"] != "simple_shear":
        raise ValueError("--target applies to simple-shear scenes")
    if plan.get("cessation"):
        raise ValueError("--target cannot extend a run with protocol.cessation (the walls "
                         "have stopped); drop one of them")
    if plan["files"].get("contacts"):
        raise ValueError("--target is not available with the 'contacts' observable (the "
                         "contact dump is not extended)")


def run_to_target(job: Job, targets: list[tuple[str, float, bool]],
                  max_strain: float | None = None, profile: Profile | None = None,
                  progress: bool = False, timeout: float | None = None) -> dict[str, Any]:
    """Run (or reuse) ``job``, then extend it until every target is met or the budget
    ``max_strain`` (nominal strain of the whole averaging window; default 10 times the scene's
    window) is spent. The summary carries ``target`` with the outcome and the cost."""
    check_extendable(job)
    profile = profile or SerialProfile()
    summary = run_job(job, profile, progress=progress, timeout=timeout)
    plan = json.loads((job.path / "plan.json").read_text())
    rate, dt = plan["shear_rate_nominal"], plan["dt"]
    steps_per_strain = 1.0 / (rate * dt)
    prot = job.scene["protocol"]
    budget = max_strain if max_strain is not None else \
        10 * (prot["strain"] - prot["steady_strain"])
    budget_steps = int(budget * steps_per_strain)
    t_start = time.time()
    while True:
        status = targets_met(summary, targets)
        window = sum(seg["steps"] for seg in plan["segments"])
        if all(s["met"] for s in status.values()) or window >= budget_steps:
            break
        factor = max(1.2 * (s["err"] / s["target"]) ** 2 for s in status.values()
                     if not s["met"])
        extra = max(int(math.ceil(window * (factor - 1))), window // 4, plan["dump_every"])
        extra = min(extra, budget_steps - window)
        extra = int(math.ceil(extra / plan["dump_every"]) * plan["dump_every"])
        k = len(plan["segments"])
        rendered = shear_template.render(job.scene.data, extend={
            "k": k, "steps": extra, "restart": plan["segments"][-1]["restart"]})
        deck = f"in.extend{k}"
        atomic_write(job.path / deck, rendered.files[deck])
        # the job stays "finished" (its segments so far are complete and summarised): a kill
        # during this extension loses only this extension, which the next call runs again
        job.dir.set_state("finished", extending=k, pid=os.getpid())
        try:
            result = run_process(profile.command(deck, log=f"log.extend{k}"), job.path,
                                 screen_file=f"screen.extend{k}.txt", timeout=timeout)
        except BaseException as exc:
            job.dir.set_state("finished", extending=None,
                              extension_failed=f"{type(exc).__name__}: {exc}"[:500])
            raise
        seg = dict(rendered.plan, wall_time_s=result.wall_time_s)
        plan["segments"].append(seg)
        plan["step_steady_end"] += extra
        plan["total_steps"] += extra
        atomic_write_json(job.path / "plan.json", plan)
        base = {k2: summary[k2] for k2 in ("scene", "hash", "job_dir", "wall_time_s", "np",
                                           "liggghts") if k2 in summary}
        summary = {**summarize_shear(job.path, plan), **base, "cached": False}
        atomic_write_json(job.path / "summary.json", summary)
        job.dir.set_state("finished", extensions=k, extending=None)
    wall_total = summary.get("wall_time_s", 0.0) + sum(
        seg.get("wall_time_s", 0.0) for seg in plan["segments"][1:])
    window = sum(seg["steps"] for seg in plan["segments"])
    summary["target"] = {
        "targets": {n: {"value": v, "relative": r} for n, v, r in targets},
        "status": status, "reached": all(s["met"] for s in status.values()),
        "extensions": len(plan["segments"]) - 1, "window_strain": window / steps_per_strain,
        "budget_strain": budget, "liggghts_wall_s_total": wall_total,
        "seconds_this_call": time.time() - t_start}
    atomic_write_json(job.path / "summary.json", summary)
    return summary
