"""The two DEM engines side by side (``python -m benchmarks engine_cost``, part of ``make
bench``; needs LAMMPS: ``pip install '.[lammps]'``), all runs serial and one after the other:

* seconds per particle-step of LIGGGHTS and LAMMPS on the same rough-wall scene (ci-shear);
* the cost of precision, Lees-Edwards against walls on LAMMPS at the same nominal phi and rate:
  ``err * sqrt(CPU s)`` of mu and of T_k (relative), the constant of ``err ~ t^-1/2``
  (smaller is cheaper precision), with each run's I beside it;
* the finite-size systematic of homogeneous shear: P, mu and T_k at N = 1,000, 2,000, 4,000
  and 8,000 grains (Lees-Edwards, constant volume, cubic cells: all three periods grow with N,
  and the streaming speed ``gamma_dot ly`` stays within what LAMMPS's neighbour lists take, see
  ``workbench.kinds.simple_shear.schema.MAX_STREAMING_STEP``), against the largest.
"""

from __future__ import annotations

import math
import time

from workbench.runner import profile_for, run_scene
from workbench.scenes import load_scene

from .common import RESULTS, write_report

QUICK = {"protocol.grow_steps": 4000, "protocol.relax_steps": 2000}
LE = {"numerics.engine": "lammps", "geometry.boundary": "lees_edwards"}
SIZES = (1000, 2000, 4000, 8000)


def cubic(n: int) -> dict:
    """The overrides of a cubic Lees-Edwards cell of ``n`` ci-shear grains (``lx = ly = lz``).

    >>> from workbench.scenes import load_scene
    >>> from dem_inputs.geometry import shear_box
    >>> box = shear_box(load_scene("ci-shear", {**LE, **cubic(8000)}))
    >>> round(box.lx / box.ly, 6), round(box.lz / box.ly, 6)
    (1.0, 1.0)
    """
    from dem_inputs.geometry import shear_box

    box = shear_box(load_scene("ci-shear", {**LE, "particles.count": 1000}))
    side = (box.lx * box.ly * box.lz * n / 1000) ** (1 / 3) / box.d
    return {"particles.count": n, "geometry.lx_d": side, "geometry.lz_d": side}


def _run(overrides: dict, runs) -> dict:
    scene = load_scene("ci-shear", {**QUICK, **overrides})
    t0 = time.time()
    s = run_scene(scene, profile=profile_for(1, scene.engine), progress=False, root=runs,
                  force=True)
    return {"scene": overrides, "engine": s.engine, "geometry": scene["geometry"]["boundary"],
            "n": s.n_particles, "steps": s.steps, "engine_s": s.wall_time_s,
            "s_per_particle_step": s.wall_time_s / (s.n_particles * s.steps),
            "wall_s": time.time() - t0, **{k: s[k] for k in (
                "mu", "mu_err", "P", "P_err", "T_k", "T_k_err", "phi", "I",
                "shear_rate_measured")}}


def main() -> None:
    """The engine benchmark: ci-shear between walls on LIGGGHTS and on LAMMPS and in a Lees-Edwards
    cell on LAMMPS (time per particle-step, mu, P, T_k, phi, I, the cost of precision), and the
    Lees-Edwards finite-size series; writes ``benchmarks/results/engine_cost.{md,json}`` and prints
    the Markdown. Needs both engines."""
    runs = RESULTS / "runs" / "engine_cost"
    walls = {name: _run(over, runs) for name, over in
             (("liggghts-walls", {}), ("lammps-walls", {"numerics.engine": "lammps"}))}
    le = _run(LE, runs)
    precision = {}
    for name, r in (("lammps-walls", walls["lammps-walls"]), ("lammps-lees_edwards", le)):
        t = r["engine_s"]
        precision[name] = {"I": r["I"], "mu_err_sqrt_s": r["mu_err"] * math.sqrt(t),
                           "T_k_relerr_sqrt_s": r["T_k_err"] / r["T_k"] * math.sqrt(t),
                           "cpu_s": t}
    sizes = [_run({**LE, **cubic(n)}, runs) for n in SIZES]
    ref = sizes[-1]
    for r in sizes:
        for k in ("P", "mu", "T_k"):
            r[f"{k}_dev_rel"] = r[k] / ref[k] - 1
            r[f"{k}_z"] = (r[k] - ref[k]) / math.hypot(r[f"{k}_err"], ref[f"{k}_err"]) \
                if r is not ref else 0.0
    ratio = walls["lammps-walls"]["s_per_particle_step"] / \
        walls["liggghts-walls"]["s_per_particle_step"]
    md = ["# The two engines side by side (ci-shear, serial, one run after the other)", "",
          "| run | grains | s / particle-step | mu | P (Pa) | T_k (m^2/s^2) | phi | I |",
          "|---|---|---|---|---|---|---|---|"]
    for name, r in [*walls.items(), ("lammps-lees_edwards", le)]:
        md.append(f"| {name} | {r['n']} | {r['s_per_particle_step']:.3g} | "
                  f"{r['mu']:.4f} ± {r['mu_err']:.4f} | {r['P']:.1f} ± {r['P_err']:.1f} | "
                  f"{r['T_k']:.3e} ± {r['T_k_err']:.1e} | {r['phi']:.4f} | {r['I']:.3f} |")
    md += ["", f"LAMMPS / LIGGGHTS time per particle-step on the wall scene: {ratio:.2f}.", "",
           "Cost of precision (err x sqrt(CPU s); smaller is cheaper):", "",
           "| flow | I | mu | T_k (relative) | CPU s |", "|---|---|---|---|---|"]
    for name, p in precision.items():
        md.append(f"| {name} | {p['I']:.3f} | {p['mu_err_sqrt_s']:.4f} | "
                  f"{p['T_k_relerr_sqrt_s']:.4f} | {p['cpu_s']:.1f} |")
    md += ["", "Finite size, Lees-Edwards, cubic cells (deviation from the 8,000-grain run):",
           "", "| grains | cell side (d) | P (Pa) | P dev | mu dev | T_k dev | CPU s |",
           "|---|---|---|---|---|---|---|"]
    for n, r in zip(SIZES, sizes, strict=True):
        md.append(f"| {r['n']} | {cubic(n)['geometry.lx_d']:.1f} | {r['P']:.1f} ± "
                  f"{r['P_err']:.1f} | {100 * r['P_dev_rel']:+.1f} % "
                  f"(z {r['P_z']:+.1f}) | {100 * r['mu_dev_rel']:+.1f} % | "
                  f"{100 * r['T_k_dev_rel']:+.1f} % | {r['engine_s']:.1f} |")
    path = write_report("engine_cost", {"walls": walls, "lees_edwards": le,
                                        "precision": precision, "sizes": sizes,
                                        "lammps_over_liggghts_s_per_particle_step": ratio},
                        "\n".join(md) + "\n")
    print("\n".join(md))
    print(f"wrote {path}")
