"""Tapping: a column of grains under gravity on a flat mesh base that is tapped.

Periodic in x and y; the z boundary is shrink-wrapped with a minimum (``boundary p p m``), so
grains thrown up by a strong tap enlarge the box instead of being lost. The base is an STL
square (``fix mesh/surface``) moved by ``fix move/mesh ... linear/variable``.

One tap is a half-sine displacement pulse of the base, ``z(t) = a sin(omega t)`` for
``0 <= t <= pi/omega``, with ``Gamma = a omega^2 / g`` (``omega = 2 pi f``); the base is back
at z = 0 afterwards. The base velocity is evaluated at mid-step, and the timestep divides the
pulse exactly, so the base returns to z = 0 to round-off after every tap. After each pulse the
column relaxes until its kinetic energy is below ``ke_threshold * N m g d`` (checked every
``check_steps``), at most ``max_relax_time``; no fixed long cycle is simulated.

The initial column is settled with ``protocol.settle_friction`` (a high value gives a loose
packing), then with the scene's friction, before the first tap.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from .contacts import compute_line, contact_columns, dump_lines
from .deck import Deck, Rendered, contact_models, fmt, material_lines, preamble, thermo_lines
from .geometry import G, size_classes, tapping_column
from .particles import balanced_types, column_lattice, data_file
from .shear import timestep

TEMPLATE_VERSION = "tapping/1"
TAP_DUMP_COLUMNS = ["id", "type", "x", "y", "z", "radius", "mass"]
REST_COLUMNS = ["id", "type", "x", "y", "z", "vx", "vy", "vz", "radius", "mass"]
SETTLE_TIME = 5.0  # s, bound on each settling stage


def base_stl(lx: float, ly: float) -> str:
    """A flat square base at z = 0 covering the periodic cell, as two facets (ASCII STL)."""
    corners = [(0.0, 0.0), (lx, 0.0), (lx, ly), (0.0, ly)]

    def facet(a, b, c):
        verts = "".join(f"      vertex {fmt(x)} {fmt(y)} 0.0\n" for x, y in (a, b, c))
        return f"  facet normal 0 0 1\n    outer loop\n{verts}    endloop\n  endfacet\n"

    return ("solid base\n" + facet(corners[0], corners[1], corners[2])
            + facet(corners[0], corners[2], corners[3]) + "endsolid base\n")


def render(scene: dict[str, Any]) -> Rendered:
    part, prot, out = scene["particles"], scene["protocol"], scene["outputs"]
    classes = size_classes(part)
    n = part["count"]
    types = balanced_types(n, len(classes), scene["numerics"]["seed"])
    lx, ly = scene["geometry"]["lx_d"] * part["diameter"], scene["geometry"]["ly_d"] * \
        part["diameter"]
    conf, height = column_lattice(types, classes, lx, ly, scene["numerics"]["seed"])
    col = tapping_column(scene, height)

    dt_max, t_r = timestep(scene)
    half_period = 0.5 / prot["frequency"]
    npulse = max(10, math.ceil(half_period / dt_max))
    dt = half_period / npulse  # the pulse is an exact number of steps
    omega = 2 * math.pi * prot["frequency"]
    check = prot["check_steps"]
    m_mean = float(np.mean(part["density"] * np.pi / 6 * classes**3))
    ke_thr = prot["ke_threshold"] * n * m_mean * G * part["diameter"]
    max_checks = max(1, math.ceil(prot["max_relax_time"] / (check * dt)))
    settle_checks = max(1, math.ceil(SETTLE_TIME / (check * dt)))
    models = contact_models(scene)
    dump_cols = " ".join(TAP_DUMP_COLUMNS)

    d = Deck()
    d.comment(f"LIGGGHTS deck for scene '{scene['scene']['name']}' (kind tapping), "
              f"template {TEMPLATE_VERSION}")
    d.comment("Rendered by the granular workbench; SI units throughout.")
    d.comment(f"dt = {dt:.6g} s ({dt / t_r:.4g} x Rayleigh time {t_r:.6g} s), "
              f"{npulse} steps per pulse")
    d.comment(f"tap: Gamma = {prot['gamma']:g}, f = {prot['frequency']:g} Hz, "
              f"amplitude a = {col.amplitude:.6g} m")
    preamble(d, scene, "p p m", "column.data", scene["numerics"]["skin_d"] * part["diameter"],
             dt)
    d.section("materials and contact law (settling friction first)")
    d.add(*material_lines(scene, len(classes), friction=prot["settle_friction"]))
    d.add(f"pair_style gran {models}", "pair_coeff * *")
    obs = set(out["observables"])
    want_stress, want_contacts = "stress" in obs, "contacts" in obs
    if want_stress:  # both computes must exist before the first run
        d.add("compute sp all stress/atom pair")
    if want_contacts:
        d.add(compute_line(out["contact_columns"]))
    d.section("base, gravity, integration")
    d.add("fix base all mesh/surface file base.stl type 1",
          f"fix basewall all wall/gran {models} mesh n_meshes 1 meshes base",
          f"fix gravity all gravity {fmt(G)} vector 0.0 0.0 -1.0",
          "fix integr all nve/sphere", "compute cke all ke")
    d.add(*thermo_lines(check, "c_cke"))
    d.add("variable zero equal 0.0",
          f"variable vz equal {fmt(col.amplitude * omega)}*cos({fmt(omega)}*(elapsed+0.5)*dt)")

    def relax_loop(label: str, checks: int, on_timeout: str) -> None:
        d.add(f"variable k loop {checks}", f"label {label}", f"run {check}",
              f'if "$(c_cke) < {fmt(ke_thr)}" then "jump SELF {label}_done"', "next k",
              f"jump SELF {label}", f'print "{on_timeout}"', f"label {label}_done",
              "variable k delete")

    d.section("settle the column")
    d.add('print "WB stage settle"')
    relax_loop("settle", settle_checks, "WB relax_timeout settle")
    d.add(*material_lines(scene, len(classes)))
    relax_loop("settle2", settle_checks, "WB relax_timeout settle2")
    def rest_snapshot(tag: str) -> None:
        """Full-precision snapshots of the column at rest (a dump on the single step of a
        'run 0', so that the per-atom virial is tallied for it)."""
        if not (want_stress or want_contacts):
            return
        cols = REST_COLUMNS + (["c_sp[1]", "c_sp[2]", "c_sp[3]", "c_sp[4]", "c_sp[5]",
                                "c_sp[6]"] if want_stress else [])
        d.add(f"dump rest all custom 1 rest_{tag}.particles " + " ".join(cols),
              'dump_modify rest sort id format "%d %d' + " %.17g" * (len(cols) - 2) + '"')
        if want_contacts:
            d.add(*dump_lines(out["contact_columns"], "restc", 1, f"rest_{tag}.contacts"))
        d.add("run 0", "undump rest")
        if want_contacts:
            d.add("undump restc")

    d.add('print "WB tap 0 step $(step) ke $(c_cke)"',
          f"write_dump all custom tap_0.dump {dump_cols}")
    rest_snapshot("0")

    d.section("taps")
    d.add(f"variable tap loop {prot['taps']}", "label tap",
          "fix pulse all move/mesh mesh base linear/variable v_zero v_zero v_vz",
          f"run {npulse}", "unfix pulse")
    relax_loop("relax", max_checks, "WB relax_timeout tap ${tap}")
    d.add('print "WB tap ${tap} step $(step) ke $(c_cke)"',
          f"write_dump all custom tap_${{tap}}.dump {dump_cols}")
    rest_snapshot("${tap}")
    d.add("next tap", "jump SELF tap", 'print "WB done"')

    plan = {
        "kind": "tapping", "template": TEMPLATE_VERSION, "dt": dt, "t_rayleigh": t_r,
        "n_particles": n, "n_types": len(classes), "diameters": classes.tolist(),
        "d_mean": part["diameter"], "density": part["density"], "box_xy": [lx, ly],
        "area": lx * ly, "gamma": prot["gamma"], "frequency": prot["frequency"],
        "amplitude": col.amplitude, "taps": prot["taps"], "pulse_steps": npulse,
        "check_steps": check, "ke_threshold_J": ke_thr, "max_relax_checks": max_checks,
        "files": {"tap_dump": "tap_{n}.dump",
                  "rest_particles": "rest_{n}.particles" if want_stress or want_contacts
                  else None, "rest_contacts": "rest_{n}.contacts" if want_contacts else None},
        "columns": {"tap_dump": TAP_DUMP_COLUMNS,
                    "contacts": contact_columns(out["contact_columns"]) if want_contacts
                    else []},
        "observables": sorted(out["observables"]), "progress_units": prot["taps"] + 1,
    }
    box = ((0.0, lx), (0.0, ly), (col.zlo, col.zhi))
    return Rendered({"in.deck": d.text(), "column.data": data_file(conf, part["density"], box),
                     "base.stl": base_stl(lx, ly)}, plan)
