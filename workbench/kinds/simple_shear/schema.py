"""The simple-shear scene tables (``[geometry]``, ``[protocol]``), its observables and the
checks across keys that only this kind has. SI units; lengths ending in ``_d`` are in mean
grain diameters.

>>> PROTOCOL["volume_fraction"].describe_range()
'0 < value < 0.74'
"""

from __future__ import annotations

from typing import Any

from dem_inputs.geometry import shear_box
from workbench.core.fields import NUM, Field, Problem

GEOMETRY = {
    "boundary": Field(str, "walls", "'walls': plane shear between rough walls of grains; "
                      "'lees_edwards': homogeneous shear in a periodic sheared box (no walls; "
                      "numerics.engine = 'lammps')", choices=("walls", "lees_edwards")),
    "lx_d": Field(NUM, 8.0, "periodic extent along the flow (x)", "d", lo=3, hi=1000),
    "lz_d": Field(NUM, 8.0, "periodic extent along the vorticity (z)", "d", lo=3, hi=1000),
    "wall_layer_d": Field(NUM, 1.2, "thickness of the rigidly moving grain layer at each wall "
                          "(boundary 'walls'; a Lees-Edwards box has none)", "d", lo=0.8, hi=5),
}

PROTOCOL = {
    "volume_fraction": Field(NUM, None, "target solid volume fraction (constant volume); "
                             "give this or 'pressure'", lo=0, hi=0.74, lo_open=True,
                             hi_open=True),
    "pressure": Field(NUM, None, "normal load on the free top wall (pressure control); "
                      "give this or 'volume_fraction'", "Pa", lo=0, hi=1e10, lo_open=True),
    "initial_volume_fraction": Field(NUM, 0.55, "packing prepared before a "
                                     "pressure-controlled run", lo=0.05, hi=0.66),
    "shear_rate": Field(NUM, 50.0, "nominal shear rate: wall speed difference / gap", "1/s",
                        lo=0, hi=1e6, lo_open=True),
    "strain": Field(NUM, 8.0, "total nominal shear strain", lo=0, hi=1e4, lo_open=True),
    "steady_strain": Field(NUM, 2.0, "strain discarded as transient before averaging",
                           lo=0, hi=1e4),
    "grow_steps": Field(int, 8000, "timesteps to grow the grains to the target packing",
                        lo=100, hi=10_000_000),
    "relax_steps": Field(int, 4000, "timesteps to relax the grown packing", lo=0,
                         hi=10_000_000),
    "cessation": Field(bool, False, "after the averaging window the walls stop and T_k(t) "
                       "is recorded (shear cessation; constant volume only)"),
    "cessation_time": Field(NUM, 10.0, "how long the cessation is followed, in units of "
                            "1/shear_rate", "1/shear_rate", lo=0, hi=1e5, lo_open=True),
    "cessation_frames": Field(int, 100, "snapshots after the walls stop, at intervals "
                              "doubling in four stages (roughly log-spaced)", lo=8,
                              hi=100_000),
}

#: ``"vtk"``: LIGGGHTS writes VTK files for ParaView beside the dumps (not a default:
#: ``vtk/particles_<step>.vtp`` and ``vtk/contacts_<step>.vtp``, see
#: ``dem_inputs.liggghts.vtk``)
OBSERVABLES = ("stress", "wall_stress", "velocity_profile", "T_k", "phi", "contacts", "vtk")
DEFAULT_OBSERVABLES = ("stress", "wall_stress", "velocity_profile", "T_k", "phi")


def check(s: dict[str, Any], given: set[str]) -> list[Problem]:
    """Exactly one of volume fraction and pressure; the window after the transient; cessation
    at constant volume; keys only used with another key; a gap wide enough for the walls."""
    p: list[Problem] = []
    prot, part = s["protocol"], s["particles"]
    has_phi, has_p = prot["volume_fraction"] is not None, prot["pressure"] is not None
    if has_phi == has_p:
        p.append(Problem("protocol.volume_fraction", prot["volume_fraction"],
                         "give exactly one of protocol.volume_fraction (constant volume) "
                         "and protocol.pressure (pressure control)"))
    if prot["steady_strain"] >= prot["strain"]:
        p.append(Problem("protocol.steady_strain", prot["steady_strain"],
                         f"must be below protocol.strain = {prot['strain']:g}; allowed "
                         f"0 <= value < {prot['strain']:g}"))
    if prot["cessation"] and has_p:
        p.append(Problem("protocol.cessation", True, "shear cessation is run at constant "
                         "volume; use protocol.volume_fraction, or set cessation = false"))
    for key in ("cessation_time", "cessation_frames"):
        if f"protocol.{key}" in given and not prot["cessation"]:
            p.append(Problem(f"protocol.{key}", prot[key], "only used with "
                             "protocol.cessation = true"))
    if not has_p and "protocol.initial_volume_fraction" in given:
        p.append(Problem("protocol.initial_volume_fraction", prot["initial_volume_fraction"],
                         "only used with protocol.pressure"))
    lees_edwards = s["geometry"]["boundary"] == "lees_edwards"
    if lees_edwards:
        if prot["cessation"]:
            p.append(Problem("protocol.cessation", True, "shear cessation is run between "
                             "walls; use geometry.boundary = 'walls'"))
        if not p:
            p += _streaming_problems(s)
    if not p and not lees_edwards:
        box = shear_box(s)
        need = 2 * s["geometry"]["wall_layer_d"] + 4.0
        if box.gap_d < need:
            p.append(Problem("particles.count", part["count"],
                             f"gives a gap of {box.gap_d:.2f} d between the walls; need at "
                             f"least {need:.1f} d (raise the count or lower geometry.lx_d / "
                             "geometry.lz_d)"))
    return p


#: the largest streaming displacement per timestep at the top of a Lees-Edwards cell, as a
#: fraction of the neighbour skin. LAMMPS checks neighbour lists by absolute displacement (and
#: the sheared box's own deformation), so the streaming motion ``gamma_dot ly`` alone decides how
#: often it rebuilds. Measured on ci-shear at 50/s (8 d x 8 d cross-section, skin 0.2 d):
#: 1/17 (1,000 grains) rebuilds every 5 steps, 1/8.6 (2,000) every 3 steps, both with no
#: dangerous build; 1/4.3 (4,000 grains, a cell 60 d tall) every 2 steps with 55 dangerous
#: builds, which the runner rightly fails.
MAX_STREAMING_STEP = 1 / 6


def _streaming_problems(s: dict[str, Any]) -> list[Problem]:
    """A Lees-Edwards cell so tall (or a rate so high) that its streaming motion crosses the
    neighbour skin in a few timesteps: refused before LAMMPS runs, with what to change."""
    from dem_inputs.timescales import dem_timestep

    box = shear_box(s)
    dt, _ = dem_timestep(s)
    skin = s["numerics"]["skin_d"] * box.d
    step = s["protocol"]["shear_rate"] * box.ly * dt
    if step <= MAX_STREAMING_STEP * skin:
        return []
    cube = (box.lx * box.ly * box.lz) ** (1 / 3) / box.d
    return [Problem("particles.count", s["particles"]["count"],
                    f"gives a Lees-Edwards cell of {box.lx / box.d:.3g} d x {box.ly / box.d:.3g}"
                    f" d x {box.lz / box.d:.3g} d whose streaming speed gamma_dot ly = "
                    f"{s['protocol']['shear_rate'] * box.ly:.3g} m/s moves grains "
                    f"{step / skin:.2g} of the neighbour skin per timestep (allowed <= "
                    f"1/{1 / MAX_STREAMING_STEP:.0f}: beyond it LAMMPS rebuilds its neighbour "
                    f"lists nearly every step and reports dangerous builds); make the cell less "
                    f"tall "
                    f"(geometry.lx_d = geometry.lz_d = {cube:.3g} gives a cube), lower "
                    f"protocol.shear_rate, or raise numerics.skin_d to >= "
                    f"{step / MAX_STREAMING_STEP / box.d:.2g}")]
