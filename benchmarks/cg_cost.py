"""Coarse-graining: kernel-width study and cost against the DEM, measured in one run.

A short ci-shear run with the contact dump; then Lucy profiles of tau(y) for kernel widths
from d/4 to 4 d (the plateau of the slab-mean tau and its spread across the slab justify the
default width d), and the throughput in particle-frames/s and contact-frames/s of box averages
and profiles, with the ratio CG time / DEM wall time.
"""

from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np

from workbench.cg import CoarseGrainer, Coordinates, Kernel
from workbench.cg.analysis import CoarseGrainedStress
from workbench.cg.readers import ParticleFrames
from workbench.measure.dumps import read_ids
from workbench.runner import run_scene
from workbench.scenes import load_scene

from .common import RESULTS, write_report

SCENE = {"protocol.strain": 6.0, "protocol.steady_strain": 2.0,
         "outputs.observables": ["stress", "contacts"]}


def main() -> None:
    summary = run_scene(load_scene("ci-shear", SCENE), progress=False,
                        root=RESULTS / "runs")
    jd = Path(summary["job_dir"])
    plan = json.loads((jd / "plan.json").read_text())
    lengths, d = tuple(plan["box"]), plan["d_mean"]
    walls = np.union1d(read_ids(jd / "wall_top.ids"), read_ids(jd / "wall_bottom.ids"))
    y1, y2 = plan["slab"]
    rows = []
    for factor in (0.25, 0.5, 1.0, 2.0, 4.0):
        grid = np.linspace(0.0, lengths[1], 121)
        cg = CoarseGrainer(Coordinates(lengths, (True, False, True), axis=1, grid=grid),
                           Kernel("lucy", factor * d))
        t0 = time.perf_counter()
        res = CoarseGrainedStress(ParticleFrames(jd / "dump.particles", dt=plan["dt"]), cg,
                                  contacts_path=jd / "dump.contacts", exclude_ids=walls
                                  ).run().results
        wall = time.perf_counter() - t0
        inner = (grid >= y1) & (grid <= y2)
        rows.append({"width_d": factor, "tau_slab": float(np.mean(res.tau[inner])),
                     "tau_spread": float(np.std(res.tau[inner]) / np.mean(res.tau[inner])),
                     "P_slab": float(np.mean(res.P[inner])), "cg_wall_s": wall,
                     "frames": int(len(res.steps))})
    t0 = time.perf_counter()
    box = CoarseGrainedStress(ParticleFrames(jd / "dump.particles", dt=plan["dt"]),
                              CoarseGrainer(Coordinates(lengths, (True, False, True))),
                              contacts_path=jd / "dump.contacts", exclude_ids=walls).run()
    box_wall = time.perf_counter() - t0
    t0 = time.perf_counter()  # the same box average with the workbench's own particle reader
    CoarseGrainedStress(ParticleFrames(jd / "dump.particles", dt=plan["dt"], reader="numpy"),
                        CoarseGrainer(Coordinates(lengths, (True, False, True))),
                        contacts_path=jd / "dump.contacts", exclude_ids=walls).run()
    box_wall_np = time.perf_counter() - t0
    n_frames = len(box.results.steps)
    n_part = plan["n_particles"]
    n_contacts = sum(1 for _ in open(jd / "dump.contacts")) / n_frames - 9
    dem = summary["wall_time_s"]
    prof = next(r for r in rows if r["width_d"] == 1.0)
    cost = {"dem_wall_s": dem, "box_cg_wall_s": box_wall, "profile_cg_wall_s": prof["cg_wall_s"],
            "box_cg_wall_s_numpy_reader": box_wall_np,
            "ratio_box_cg_to_dem_numpy_reader": box_wall_np / dem,
            "ratio_box_cg_to_dem": box_wall / dem, "ratio_profile_cg_to_dem":
            prof["cg_wall_s"] / dem, "particle_frames_per_s_box": n_part * n_frames / box_wall,
            "contact_frames_per_s_box": n_contacts * n_frames / box_wall,
            "particle_frames_per_s_profile": n_part * n_frames / prof["cg_wall_s"],
            "target_ratio": 0.05}
    lines = ["# Coarse-graining: kernel width and cost", "",
             f"ci-shear with contacts, {n_frames} frames, {n_part} grains, "
             f"~{n_contacts:.0f} contacts per frame.", "",
             "| width / d | tau slab (Pa) | spread across slab | P slab (Pa) | CG wall (s) |",
             "|---|---|---|---|---|"]
    lines += [f"| {r['width_d']:g} | {r['tau_slab']:.1f} | {r['tau_spread']:.3f} | "
              f"{r['P_slab']:.1f} | {r['cg_wall_s']:.2f} |" for r in rows]
    lines += ["", f"DEM wall time {dem:.2f} s; box-average CG {box_wall:.2f} s "
              f"(ratio {cost['ratio_box_cg_to_dem']:.2f}); profile CG {prof['cg_wall_s']:.2f} s "
              f"(ratio {cost['ratio_profile_cg_to_dem']:.2f}); target ratio 0.05. "
              f"Box average with the numpy particle reader instead of MDAnalysis: "
              f"{box_wall_np:.2f} s (ratio {cost['ratio_box_cg_to_dem_numpy_reader']:.2f}).",
              f"Throughput: {cost['particle_frames_per_s_box']:.3g} particle-frames/s and "
              f"{cost['contact_frames_per_s_box']:.3g} contact-frames/s (box), "
              f"{cost['particle_frames_per_s_profile']:.3g} particle-frames/s (profile)."]
    path = write_report("cg_cost", {"kernel_width": rows, "cost": cost}, "\n".join(lines) + "\n")
    print("\n".join(lines))
    print(f"\nwritten to {path}")
