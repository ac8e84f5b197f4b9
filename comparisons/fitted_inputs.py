"""The measured quantities a fitted material is made of, moved for its predictive errors
(:mod:`comparisons.predict_eval`).

The coefficients of ``material.toml`` are not independent measurements. ``B0`` is the mean of
the transients' ``B(rho)`` over ``B_shape(rho; rho_lp, rho_cp)``, so ``B`` at the transients'
density is known far better than ``B0``; ``Delta_c = 1 / (lam r)``, ``r = u_c / Delta_c`` the
transients' strain ratio; and one 3b-6 fit's ``B``, ``Delta_c`` and ``lambda f`` are nearly
+-1 correlated. On the 50 synthetic round trips of ``tests/test_predict.py`` (seeds 100-149)
the fitted ``ln B`` scatters by 2.5 %, ``ln Delta_c`` and ``ln lambda f`` by 1.7 %, but the
plateau ``B Delta_c^1.5 (1 + r^2 / 2k)`` by 0.16 % and ``r`` by 0.18 %. Moving the
coefficients apart made the predictive error of the steady ``P`` at the transients' density
24 % and that of ``mu_s`` 3.5 %.

So the errors move the *primary* quantities -- each fit's own results, from data of their
own -- and derive the coefficients per draw with the material fit itself
(:func:`comparisons.material_fit.fit_material` on the fit summary ``fits.json`` beside the
material, its primaries moved):

* per start-up transient ``(ln B, ln lambda1 f, ln lambda f, ln r)`` (``Delta_c = 1 /
  (lambda f r)``), jointly normal with the 3b-6 fit's covariance (the summary's
  ``covariance`` of ``log_B``, ``log_Delta_c``, ``log_L1``, ``L_over_L1``), as independent
  components (its eigenvectors); a summary without it: the four independent with their
  quoted errors (``P`` at the transients' density then carries ``B``'s and ``Delta_c``'s
  errors apart, some 5 % where the plateau is known to 0.2 %: the description says so);
* per tapping Gamma ``phi_cp`` and ``phi_lp``, per cessation ``tau``, per eq.-27 density
  ``e_s``, ``e_p`` and ``c_T`` (the last two make b(rho)'s shape,
  :mod:`comparisons.material_shape`): independent, as the fit takes them.

A component that moves no coefficient the material determines, nor the transients' ``B``
(the placeholder of an undetermined ``B0`` is made from it,
:mod:`comparisons.fitted_material`), is left out. Where the runs of a coefficient disagree (the
fit scaled its error by the Birge ratio, and its note says by how much) the runs' deviations
of the quantity it is the mean of are scaled by that ratio (:data:`FEEDS`; for a transient
the four above, correlations kept), so that the spread of the derived coefficient is the
material's error.

A draw the fit refuses (a coefficient the material determines comes out not determined: the
transients' density leaves the tapping's window, ``rho_lp`` passes ``rho_cp``) is rejected;
the fit's refusal of a relative error above 50 % does not apply to a draw, whose errors are
the nominal ones (``rho_lp = 1325 +- 639`` moved by -1 sigma would be refused, and nearly
every draw of that material with it).

Without a fit summary beside the material, or with one that does not reproduce the material's
values and errors (a file edited by hand, another grain density), the determined coefficients
are moved on their own (the description says why), except ``Delta_c``: it is derived from
``lam`` and the strain ratio of ``[parameters.strain_ratio]`` where ``Delta_c lam r = 1`` (one
transient, or the fit's ``1 / (lam r)``), so that ``u_c / Delta_c = r`` keeps its own error.
"""

from __future__ import annotations

import json
import math
import re
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from . import material_params
from .averaging import wmean
from .material_fit import fit_material
from .material_params import DETERMINED, finite
from .material_rows import strain_ratio as ratio_of

#: the 3b-6 fit's parameters (comparisons.transients.fit_transient_gsh) whose covariance moves
#: a transient's ``(ln B, ln Delta_c, ln lambda1 f, ln lambda f)``
FITTED = ("log_B", "log_Delta_c", "log_L1", "L_over_L1")
#: the coefficient (or derived row) each moved quantity is averaged into, whose note gives
#: the Birge ratio of that mean: a transient's ``(ln B, ln lambda1 f, ln lambda f, ln r)``,
#: then the other sections' keys
FEEDS = {"B": "B0", "lambda1_f": "lam1", "lambda_f": "lam", "strain_ratio": "strain_ratio",
         "phi_cp": "rho_cp", "phi_lp": "rho_lp", "tau_gsh": "R_T", "e_s": "eta1",
         "e_p": "a", "c_T": "a"}
#: the fit summary's list and the moved keys of each section but the transients'
_PLAIN = {"tapping": ("compaction", ("phi_cp", "phi_lp")), "cessations": ("cooling", ("tau_gsh",)),
          "eq. 27": ("eq27", ("e_s", "e_p", "c_T"))}
_BIRGE = re.compile(r"Birge ratio sqrt\(chi\^2/dof\) = ([0-9.eE+]+)")
#: the agreement of the summary's nominal material with the file's values and errors
AGREE = 1e-9
#: the agreement of ``Delta_c lam r`` with 1 for ``Delta_c`` derived from the strain ratio
RATIO_AGREE = 1e-9


def summary_beside(path: str | Path) -> dict[str, Any] | None:
    """The fit summary ``fits.json`` beside a material file (with the tapping of the fit of
    all flows where a flow's own has none, as ``workbench fit`` writes a flow's material),
    or None."""
    path = Path(path)

    def load(p: Path) -> dict[str, Any] | None:
        try:
            data = json.loads(p.read_text()) if p.is_file() else None
        except (OSError, UnicodeDecodeError, json.JSONDecodeError):
            return None
        return data if isinstance(data, dict) else None

    summary = load(path.parent / "fits.json")
    if summary is not None and not summary.get("compaction"):
        whole = load(path.parent.parent / "fits.json")
        if whole and path.parent.name in (whole.get("flows") or {}) and whole.get("compaction"):
            summary = {**summary, "compaction": whole["compaction"], "compaction_shared": True}
    return summary


def anchors_of(summary: dict[str, Any] | None, rho_p: float | None
               ) -> tuple[tuple[float, float, float], ...]:
    """``(rho, B, B_err)`` (kg/m^3, Pa, Pa) of the summary's transients."""
    if not summary or not rho_p:
        return ()
    return tuple((float(t["phi"]) * rho_p, float(t["B"]), float(t["B_err"]))
                 for t in summary.get("transients") or []
                 if finite(t.get("phi")) and finite(t.get("B")) and finite(t.get("B_err"))
                 and t["B"] > 0 and t["B_err"] > 0)


def b0_of(anchors, rho_lp: float, rho_cp: float) -> float | None:
    """``B0`` as the material fit makes it: the weighted mean of ``B / B_shape(rho)`` over the
    anchors inside ``rho_bar < rho < rho_cp``; None without one."""
    from gsh_model.material import B_shape, rho_bar_of

    bar = rho_bar_of(rho_lp, rho_cp)
    inside = [(rho, b, e) for rho, b, e in anchors if bar < rho < rho_cp]
    if not inside:
        return None
    shapes = [B_shape(rho, rho_lp, rho_cp) for rho, _, _ in inside]
    return wmean([b / s for (_, b, _), s in zip(inside, shapes, strict=True)],
                 [e / s for (_, _, e), s in zip(inside, shapes, strict=True)]).value


@dataclass
class Inputs:
    """The primaries of one fitted material: ``labels`` (one standard normal each),
    ``what`` (for the error method) and :meth:`at`, the material they make."""

    fm: Any
    labels: list[str]
    what: str
    _cache: dict = field(default_factory=dict, repr=False)

    def at(self, u: dict[str, float]) -> Any | None:
        """The fitted material with each primary moved by ``u[label]`` standard errors (the
        others at their values); None where the fit refuses the draw."""
        key = tuple(float(u.get(n, 0.0)) for n in self.labels)
        if key not in self._cache:
            if len(self._cache) > 4096:
                self._cache.clear()
            self._cache[key] = self._at(dict(zip(self.labels, key, strict=True)))
        return self._cache[key]

    def _at(self, u: dict[str, float]) -> Any | None:  # pragma: no cover - overridden
        raise NotImplementedError


class _Coefficients(Inputs):
    """The determined coefficients moved on their own (``Delta_c`` from ``lam`` and the strain
    ratio where they agree)."""

    def __init__(self, fm, why: str):
        labels = list(fm.determined)
        self.ratio = _strain_ratio(fm) if "Delta_c" in labels else None
        if self.ratio is not None:
            labels[labels.index("Delta_c")] = "strain_ratio"
        what = (f"{len(labels)} coefficient(s) of the material moved on their own"
                + (" (Delta_c = 1/(lam r) with the strain ratio r)" if self.ratio else "")
                + (f": {why}" if why else ""))
        super().__init__(fm, labels, what)

    def _at(self, u):
        fm = self.fm
        vals = dict(fm.values)
        for name, x in u.items():
            if name in vals:
                vals[name] = vals[name] + x * fm.errors[name]
        if self.ratio is not None:
            r, err = self.ratio
            vals["Delta_c"] = 1.0 / (vals["lam"] * (r + u.get("strain_ratio", 0.0) * err))
        return replace(fm, values=vals)


def _strain_ratio(fm) -> tuple[float, float] | None:
    p = fm.table.get("strain_ratio")
    v = fm.values
    if not (isinstance(p, dict) and finite(p.get("value")) and finite(p.get("error"))
            and p["error"] > 0 and "lam" in v):
        return None
    r = float(p["value"])
    if abs(v["Delta_c"] * v["lam"] * r - 1.0) > RATIO_AGREE:
        return None
    return r, float(p["error"])


@dataclass
class _Slot:
    """One primary: a component of a transient (``vector``: its move of ``(ln B, ln
    Delta_c, ln lambda1 f, ln lambda f)``) or one key of a row (``key``, moved by its
    ``<key>_err``)."""

    label: str
    section: str
    row: int
    key: str = ""
    vector: np.ndarray | None = None
    scale: float = 1.0


class _Summary(Inputs):
    """The fit summary's primaries, the coefficients derived by the material fit."""

    def __init__(self, fm, summary: dict[str, Any], slots: list[_Slot], scales: dict[str, float],
                 determined: list[str], what: str):
        #: ``scales``: the Birge ratio applied per coefficient (:data:`FEEDS`)
        self.summary, self.scales, self.determined = summary, scales, determined
        self.slots = {s.label: s for s in slots}
        super().__init__(fm, [s.label for s in slots], what)

    def moved(self, u: dict[str, float]) -> dict[str, Any]:
        """A copy of the summary with the primaries moved."""
        s = dict(self.summary)
        rows = {name: [dict(r) for r in s.get(name) or []]
                for name in ("transients", "compaction", "cooling", "eq27")}
        dy: dict[int, np.ndarray] = {}
        for label, x in u.items():
            slot = self.slots.get(label)
            if slot is None or not x:
                continue
            x = x * slot.scale
            if slot.vector is not None:
                dy[slot.row] = dy.get(slot.row, 0.0) + x * slot.vector
            else:
                row = rows[_PLAIN[slot.section][0]][slot.row]
                row[slot.key] = row[slot.key] + x * row[f"{slot.key}_err"]
        for i, d in dy.items():
            t = rows["transients"][i]
            b, dc, l1, lf = np.exp(np.log([t["B"], t["Delta_c"], t["lambda1_f"],
                                           t["lambda_f"]]) + d)
            t.update(B=float(b), Delta_c=float(dc), lambda1_f=float(l1), lambda_f=float(lf),
                     u_c=float(1.0 / lf), strain_ratio=float(1.0 / (lf * dc)))
        s.update(rows)
        return s

    def _at(self, u):
        fm = self.fm
        moved = self.moved(u)
        try:
            with _values_kept():
                params = fit_material(moved, fm.rho_p)
        except (ValueError, ArithmeticError, TypeError):
            return None
        vals = dict(fm.values)
        for name in self.determined:
            p = params.get(name)
            if p is None or p.status != DETERMINED or not finite(p.value):
                return None
            vals[name] = float(p.value)
        return replace(fm, values=vals, anchors=anchors_of(moved, fm.rho_p))


@contextmanager
def _values_kept() -> Iterator[None]:
    """The material fit without its refusal of a relative error above
    :data:`comparisons.material_params.MAX_RELATIVE_ERROR`: in a draw the error is the nominal
    one and the value moved, so the ratio says nothing new (``rho_lp = 1325 +- 639`` moved by
    -1 sigma would be refused, and a material the data determine could not be drawn)."""
    old = material_params.MAX_RELATIVE_ERROR
    material_params.MAX_RELATIVE_ERROR = math.inf
    try:
        yield
    finally:
        material_params.MAX_RELATIVE_ERROR = old


def _transient(t: dict[str, Any], scales: np.ndarray) -> tuple[np.ndarray, str] | None:
    """The components (columns) of one transient's moves of ``(ln B, ln Delta_c, ln lambda1 f,
    ln lambda f)`` and where their covariance came from; None where it has no errors.
    ``scales``: the Birge ratios of ``(ln B, ln lambda1 f, ln lambda f, ln r)``."""
    keys = ("B", "Delta_c", "lambda1_f", "lambda_f")
    if not all(finite(t.get(k)) and t[k] > 0 for k in keys):
        return None
    cov = _fit_covariance(t)
    if cov is not None:
        ratio = t["lambda_f"] / t["lambda1_f"]
        # (log_B, log_Delta_c, log_L1, L_over_L1) -> (ln B, ln lambda1 f, ln lambda f, ln r)
        jac = np.array([[1, 0, 0, 0], [0, 0, 1, 0], [0, 0, 1, 1 / ratio],
                        [0, -1, -1, -1 / ratio]], dtype=float)
        cov = jac @ cov @ jac.T
        how = "covariance"
    else:
        errs = [t.get("B_err"), t.get("lambda1_f_err"), t.get("lambda_f_err")]
        if not all(finite(e) for e in errs):
            return None
        r, r_err = ratio_of(t)
        if not (finite(r) and finite(r_err) and r > 0):
            return None
        cov = np.diag(np.array([errs[0] / t["B"], errs[1] / t["lambda1_f"],
                                errs[2] / t["lambda_f"], r_err / r]) ** 2)
        how = "quoted errors"
    cov = scales[:, None] * cov * scales[None, :]
    w, v = np.linalg.eigh(0.5 * (cov + cov.T))
    keep = w > 1e-12 * max(float(w.max()), 1e-300)
    # back to (ln B, ln Delta_c, ln lambda1 f, ln lambda f): ln Delta_c = -ln lambda f - ln r
    back = np.array([[1, 0, 0, 0], [0, 0, -1, -1], [0, 1, 0, 0], [0, 0, 1, 0]], dtype=float)
    return back @ (v[:, keep] * np.sqrt(w[keep])), how


def _fit_covariance(t: dict[str, Any]) -> np.ndarray | None:
    c = t.get("covariance")
    if not isinstance(c, dict):
        return None
    names, matrix = c.get("names"), c.get("matrix")
    try:
        m = np.asarray(matrix, dtype=float)
        idx = [list(names).index(n) for n in FITTED]
    except (TypeError, ValueError):
        return None
    if m.ndim != 2 or m.shape[0] != m.shape[1] or max(idx) >= len(m) or \
            not np.all(np.isfinite(m)):
        return None
    sub = m[np.ix_(idx, idx)]
    return 0.5 * (sub + sub.T)


def _birge(note: str) -> float:
    m = _BIRGE.search(note or "")
    return float(m.group(1)) if m else 1.0


def _slots(summary: dict[str, Any], scales: dict[str, float]) -> tuple[list[_Slot], list[str]]:
    slots: list[_Slot] = []
    counts: list[str] = []
    how = set()
    tr_scales = np.array([scales.get(FEEDS[k], 1.0)
                          for k in ("B", "lambda1_f", "lambda_f", "strain_ratio")])
    for i, t in enumerate(summary.get("transients") or []):
        got = _transient(t, tr_scales) if finite(t.get("B")) else None
        if got is None:
            continue
        comps, h = got
        how.add(h)
        slots += [_Slot(f"transient {t.get('run_id', i)} #{j + 1}", "transients", i,
                        vector=comps[:, j]) for j in range(comps.shape[1])]
    if how:
        counts.append("transients (" + " and ".join(
            {"covariance": "the 3b-6 fit's covariance",
             "quoted errors": "B, lambda f, lambda1 f, r apart: no covariance in fits.json, "
                              "P overstated"}[h] for h in sorted(how)) + ")")
    for section, (name, keys) in _PLAIN.items():
        n = 0
        for i, row in enumerate(summary.get(name) or []):
            for key in keys:
                if finite(row.get(key)) and finite(row.get(f"{key}_err")) and \
                        row[f"{key}_err"] > 0:
                    slots.append(_Slot(f"{section} {i + 1}: {key}", section, i, key=key,
                                       scale=scales.get(FEEDS[key], 1.0)))
                    n += 1
        if n:
            counts.append(section)
    return slots, counts


def _agrees(a: float | None, b: float | None) -> bool:
    if a is None or b is None:
        return a is None and b is None
    return abs(a - b) <= AGREE * max(abs(a), abs(b))


def _from_summary(fm, summary: dict[str, Any]) -> Inputs | str:
    """The summary's primaries, or why the summary cannot be used."""
    try:
        nominal = fit_material(summary, fm.rho_p)
    except (ValueError, ArithmeticError, TypeError, KeyError) as exc:
        return f"fits.json beside it cannot be refitted ({type(exc).__name__}: {exc})"
    determined = [n for n in fm.values if fm.status.get(n) == DETERMINED]
    for name in determined:
        p = nominal.get(name)
        if p is None or p.status != DETERMINED or not _agrees(p.value, fm.values[name]) or \
                not _agrees(p.error, fm.errors.get(name)):
            return (f"fits.json beside it does not reproduce {name} = "
                    f"{fm.values[name]:.6g} +- {fm.errors.get(name, float('nan')):.2g}")
    scales = {c: _birge(nominal[c].note) for c in FEEDS.values() if c in nominal}
    slots, counts = _slots(summary, scales)
    inputs = _Summary(fm, summary, slots, scales, determined, "")
    base = inputs.at({})
    if base is None:
        return "fits.json beside it does not reproduce the material"
    keep = [s for s in slots if _moves(inputs, base, s.label, determined)]
    scaled = ", ".join(f"{k} x{v:.3g}" for k, v in scales.items() if v > 1)
    what = (f"{len(keep)} primaries of fits.json ({', '.join(counts) or 'none'}), the "
            "coefficients derived per draw by the material fit"
            + (f"; Birge-scaled: {scaled}" if scaled else ""))
    return _Summary(fm, summary, keep, scales, determined, what)


def _moves(inputs: _Summary, base, label: str, names: list[str]) -> bool:
    """Whether one primary moves a determined coefficient or an anchor's ``B``."""
    for x in (1.0, -1.0):
        got = inputs.at({label: x})
        if got is None:
            return True
        if any(got.values[n] != base.values[n] for n in names) or got.anchors != base.anchors:
            return True
    return False


def inputs_of(fm) -> Inputs:
    """The primaries of ``fm`` (module docstring): its fit summary's, or its coefficients."""
    why = "no fits.json beside the material"
    if fm.summary is not None and fm.rho_p:
        got = _from_summary(fm, fm.summary)
        if isinstance(got, Inputs):
            return got
        why = got
    elif fm.summary is not None:
        why = "no grain density for fits.json's phi"
    return _Coefficients(fm, why if fm.summary is not None or fm.path else "")


__all__ = ["FEEDS", "FITTED", "Inputs", "anchors_of", "b0_of", "inputs_of", "summary_beside"]
