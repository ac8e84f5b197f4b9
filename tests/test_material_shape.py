"""The shape of b(rho) from e_p / c_T across densities (comparisons.material_shape).

References: eq.-27 rows computed by gsh_model.critical_state from a known material (exact,
then with noise through the whole fit chain of tests/gsh_tables.py); the material's own
``a``, ``b0``, ``b1`` in the gauge f(rho_ref) = 1 (``b f^2`` is what the data see)."""

from __future__ import annotations

import numpy as np
import pytest
from gsh_tables import RHO_P, no_plots, steady_table, tapping_table  # noqa: I001

from comparisons import report
from comparisons.material_fit import fit_material
from comparisons.material_params import DERIVED, DETERMINED, NOT_DETERMINED, Parameter
from comparisons.material_shape import b_shape_rows
from gsh_model import Material, critical_state

TRUE = Material.default().replace(B0=1e6, lam=60.0, lam1=15.0, Delta_c=0.05, a=0.3,
                                  b1=3.0e-4, rho_lp=0.585 * RHO_P, rho_cp=0.632 * RHO_P)
RHO_REF = 0.6 * RHO_P


def _rows(m: Material, phis, rel: float = 0.01, scale=None) -> list[dict]:
    """Exact eq.-27 rows (e_p, c_T = b f^2 / 3) with relative errors ``rel``; ``scale``
    multiplies the e_p of each row."""
    out = []
    for i, phi in enumerate(phis):
        cs = critical_state(m, phi * RHO_P)
        c_T = m.b(phi * RHO_P) * cs.f**2 / 3.0
        e_p = cs.e_p * (scale[i] if scale else 1.0)
        out.append({"phi": phi, "e_p": e_p, "e_p_err": rel * e_p, "c_T": c_T,
                    "c_T_err": rel * c_T})
    return out


def _given(m: Material) -> tuple[Parameter, Parameter]:
    f = m.f(RHO_REF)
    return (Parameter("rho_cp", DETERMINED, "kg/m^3", m.rho_cp, 0.5),
            Parameter("b_ref", DERIVED, "", m.b(RHO_REF) * f * f, 0.01 * m.b(RHO_REF) * f * f))


def test_exact_rows_give_the_generating_shape():
    """Noise-free e_p / c_T at five densities (errors 1e-4) recover a, b0 and b1 (in the
    gauge); with 1 % errors the b1 / rho term (2 % of b here) is not resolved, and neither b0
    nor b1 is given (both or neither), while a still is."""
    cp, b_ref = _given(TRUE)
    phis = (0.57, 0.585, 0.6, 0.61, 0.62)
    loose = b_shape_rows(_rows(TRUE, phis), cp, b_ref, RHO_REF, RHO_P)
    assert loose["a"].status == DETERMINED
    assert loose["b0"].status == loose["b1"].status == NOT_DETERMINED
    assert "both or neither" in loose["b0"].note
    got = b_shape_rows(_rows(TRUE, phis, rel=1e-4), cp, b_ref, RHO_REF, RHO_P)
    f2 = TRUE.f(RHO_REF) ** 2
    assert got["a"].status == DETERMINED
    assert got["a"].value == pytest.approx(TRUE.a, rel=1e-4)
    for name in ("b0", "b1"):
        assert got[name].status == DETERMINED, got[name]
        assert got[name].value == pytest.approx(getattr(TRUE, name) * f2, rel=1e-3)


def test_rows_that_no_b_of_eq_2b5_gives_are_refused():
    """One density's e_p 30 % off (1 % errors): the shape fit fails its chi-square, and nothing
    is determined, saying so; a c_T from a T_k law that misfits its data does not count."""
    cp, b_ref = _given(TRUE)
    bad = b_shape_rows(_rows(TRUE, (0.57, 0.6, 0.61, 0.62), scale=[1, 1.3, 1, 1]), cp, b_ref,
                       RHO_REF, RHO_P)
    assert all(bad[n].status == NOT_DETERMINED for n in ("a", "b0", "b1"))
    assert "does not describe e_p / c_T" in bad["a"].note
    rows = _rows(TRUE, (0.59, 0.6, 0.61))
    rows[1].update(chi2_T_k_gsh=300.0, dof_T_k_gsh=3)
    few = b_shape_rows(rows, cp, b_ref, RHO_REF, RHO_P)
    assert few["a"].status == NOT_DETERMINED
    assert "phi 0.6: T_k = c_T v_s^2 does not describe its data" in few["a"].note
    no_cp = b_shape_rows(_rows(TRUE, (0.59, 0.6, 0.61)),
                         Parameter("rho_cp", NOT_DETERMINED, "kg/m^3"), b_ref, RHO_REF, RHO_P)
    assert no_cp["a"].status == NOT_DETERMINED and "rho_cp" in no_cp["a"].note


def test_the_exponent_a_covers_the_truth_over_seeds_through_the_whole_fit(tmp_path):
    """20 synthetic sweeps (steady shear at phi 0.59, 0.60, 0.61, five rates each, 0.3 %
    noise, and a tapping run for rho_cp), fitted by report.run_fits and fit_material: where a
    is determined its 2-sigma interval holds TRUE.a in >= 90 % of the seeds (measured: 20 of
    20 determined, all covering, z mean 0.33 and sd 0.62: the errors are conservative; 15 of
    20 while the tapping's end-point gate refused correct runs), and b0/b1 come together or
    not at all (here neither: the b1 term is 2 % of b)."""
    points = [(f"r{phi}-{v}", phi, v) for phi in (0.59, 0.6, 0.61)
              for v in (1.0, 10.0, 50.0, 150.0, 300.0)]
    z, determined = [], 0
    for seed in range(20):
        tables = {"results": steady_table(TRUE, points, 0.003, 500 + seed),
                  "tapping": tapping_table(TRUE, "tap", 600 + seed)}
        with no_plots():
            summary = report.run_fits(tables, tmp_path / str(seed))
        m = fit_material(summary, RHO_P)
        assert m["b0"].status == m["b1"].status
        if m["a"].status == DETERMINED:
            determined += 1
            z.append((m["a"].value - TRUE.a) / m["a"].error)
    z = np.asarray(z)
    assert determined >= 18, determined
    assert np.mean(np.abs(z) < 2) >= 0.9, z
