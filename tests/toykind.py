"""A toy scene kind and a fake engine for the tests: it touches no file of the package.

The fake engine reads the deck: ``# value V`` (the answer is 2 V), ``prepare`` (write
``prep.restart`` and print the resume marker), ``run N`` (print thermo lines), ``sleep S``
(per thermo line, so that a test can kill or interrupt it mid-run; only on a job's first
launch: a relaunch, the run that resumes or restarts after the kill, goes at full speed).
Every launch appends a line to ``launches.txt`` in the job directory.
"""

from __future__ import annotations

import sys
from dataclasses import dataclass
from pathlib import Path

import pandas as pd

from dem_inputs import Rendered
from dem_inputs.plans import Plan, Resume
from workbench.core.fields import NUM, Field, Problem
from workbench.kinds import Progress, SceneKind, TableSpec, Template
from workbench.measure.summaries import Summary

FAKE_ENGINE = """\
import os, re, sys, time
deck_name = sys.argv[sys.argv.index("-in") + 1]
deck = open(deck_name).read()
relaunch = os.path.exists("launches.txt")
open("launches.txt", "a").write(deck_name + "\\n")
value = float(re.search(r"^# value (\\S+)", deck, re.M).group(1))
steps = int(re.search(r"^run (\\d+)", deck, re.M).group(1))
pause = 0.0 if relaunch else float((re.search(r"^sleep (\\S+)", deck, re.M) or [0, 0])[1])
print("LIGGGHTS (Version LIGGGHTS-PUBLIC 3.8.0, compiled fake)", flush=True)
if value == 7.0:
    print("WARNING: Contact model 'fake' is not tested (../fake.cpp:7)", flush=True)
if re.search(r"^prepare", deck, re.M):
    open("prep.restart.tmp", "w").write(f"packing {value}\\n" * 200)
    os.replace("prep.restart.tmp", "prep.restart")
    print("WB prep_done", flush=True)
for step in range(0, steps + 1, 10):
    print(f"  {step}  1  0.0  0.1", flush=True)
    time.sleep(pause)
open("toy.out", "w").write(f"{2 * value}\\n")
"""


@dataclass(kw_only=True)
class ToyPlan(Plan):
    value: float


@dataclass(kw_only=True)
class ToySummary(Summary):
    kind: str = "toy"
    doubled: float


def render_toy(scene):
    prot = scene["protocol"]
    value, steps = prot["value"], prot["steps"]
    plan = ToyPlan(kind="toy", engine="liggghts", template="toy/1", dt=1e-5, t_rayleigh=5e-5,
                   n_particles=scene["particles"]["count"], n_types=1, diameters=[0.002],
                   d=0.002, rho_p=2500.0, observables=list(scene["outputs"]["observables"]),
                   files={"out": "toy.out"}, columns={}, progress_total=steps,
                   estimated_steps=steps, value=value,
                   resume=Resume(deck="in.resume", marker="WB prep_done", file="prep.restart"))
    body = f"# value {value!r}\nrun {steps}\nsleep {prot['pause']!r}\n"
    return Rendered({"in.deck": "prepare\n" + body, "in.resume": body}, plan)


def summarize_toy(workdir, plan):
    doubled = float((Path(workdir) / plan.files["out"]).read_text())
    return ToySummary(n_particles=plan.n_particles, d=plan.d, rho_p=plan.rho_p, dt=plan.dt,
                      steps=plan.progress_total, doubled=doubled)


def check_toy(scene, given):
    if scene["protocol"]["value"] == 13.0:
        return [Problem("protocol.value", 13.0, "unlucky; allowed any other value")]
    return []


def toy_kind(presets: Path) -> SceneKind:
    presets.mkdir(parents=True, exist_ok=True)
    (presets / "toy-preset.toml").write_text(
        '[scene]\nkind = "toy"\nname = "toy-preset"\ndescription = "a toy"\n'
        "[protocol]\nvalue = 21.0\n")
    return SceneKind(
        name="toy", description="a toy kind for the tests",
        geometry={"size_d": Field(NUM, 4.0, "size", "d", lo=1, hi=10)},
        protocol={"value": Field(NUM, 1.0, "a value", lo=0, hi=100),
                  "steps": Field(int, 30, "steps", lo=10, hi=1000),
                  "pause": Field(NUM, 0.0, "seconds per thermo line", "s", lo=0, hi=10)},
        observables=("doubled",), default_observables=("doubled",),
        templates={"liggghts": Template(render_toy, "toy/1")},
        plan_type=ToyPlan, summary_type=ToySummary, summarize=summarize_toy,
        check=check_toy,
        tables=(TableSpec("toy", lambda job: pd.DataFrame(
            [{"run_id": job.run_id, "value": job.plan.value,
              "doubled": job.summary.doubled}])),),
        presets=presets, progress=Progress("step"),
        format_summary=lambda s: [f"  doubled = {s.doubled:g}"])


def install_fake_engine(folder: Path) -> Path:
    engine = folder / "fake_engine"
    engine.write_text(f"#!{sys.executable}\n" + FAKE_ENGINE)
    engine.chmod(0o755)
    return engine
