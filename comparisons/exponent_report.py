"""The validated exponents in the fit report (:mod:`.exponents`): what the ``fits`` and
``cooling`` tables, the JSON summary and the local-exponent tables and figure carry.

* ``rheology.alpha``: the small-I exponent from the data-chosen window, with
  ``alpha_window``, ``alpha_verdict`` ("validated" or "cannot decide: ...") and the harness's
  bias and coverage per law; None (the estimate kept as ``alpha_estimate``) when the harness
  says the window cannot decide.
* ``bagnold[*].n``, ``cooling[*].m``: likewise per volume fraction / per cessation run.
* ``local_exponents.{csv,md,tex}``: one row per window (quantity, group, variable, its
  range, exponent, error, n points, ``edge`` and ``note``, the law's value) for alpha
  against I and n against v_s; ``local_exponents_cooling`` for m against t;
  ``local_exponents.png``. A local alpha whose profile interval reaches the end of its grid
  (0.1-5) is a bounded estimate, not a measurement: ``edge`` true, the note says "cannot
  decide", and the figure draws it apart (grey triangles).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from . import exponents as ex
from .fitting import FitError, FitResult
from .plotstyle import errorbars, figure, group_colors, legend_outside, log_axis, proxy, pyplot
from .plotstyle import save as _save
from .rheology import phi_groups
from .tables import write_table

ALPHA = "alpha: mu - mu1 ~ I^alpha"
BAGNOLD = "n: T_k ~ v_s^n"
HAFF = "m: T_k ~ (1 + t/tau)^-m"


def save(fig, path: Path) -> None:
    """:func:`comparisons.plotstyle.save` (a module attribute, so that tests can wrap it)."""
    _save(fig, path)


@dataclass
class RheologyExponents:
    alpha: ex.Estimate
    alpha_verdict: ex.Verdict
    bagnold: dict[float, tuple[ex.Estimate, ex.Verdict]]
    local: list[dict[str, Any]] = field(default_factory=list)

    def alpha_fit(self) -> FitResult | FitError:
        """The small-I fit of the window, or why there is none."""
        if self.alpha.fit is not None:
            return self.alpha.fit
        return FitError(f"small_I_power: {self.alpha.note or 'no fit'}")

    def alpha_columns(self) -> dict[str, Any]:
        lo, hi = self.alpha.window
        return {"window_lo": lo, "window_hi": hi, **ex.flat(self.alpha_verdict)}

    def alpha_summary(self) -> dict[str, Any]:
        return {**ex.describe(self.alpha, self.alpha_verdict, "alpha", ex.ALPHA_LAWS),
                "alpha_I0": self.alpha.extra.get("I0")}

    def bagnold_columns(self, phi: float) -> dict[str, Any]:
        if phi not in self.bagnold:
            return {}
        e, v = self.bagnold[phi]
        return {"n_validated": e.value if v.decided else None, **ex.flat(v)}

    def bagnold_summary(self) -> list[dict[str, Any]]:
        out = []
        for phi, (e, v) in self.bagnold.items():
            d = ex.describe(e, v, "n", {"GSH/Bagnold": 2.0})
            out.append({"phi": phi, **d})
        return out


def rheology_exponents(df: pd.DataFrame, per_phi: list[dict[str, Any]],
                       trials: int = ex.TRIALS) -> RheologyExponents:
    """alpha across all runs (mu = tau/P against I), n per phi group of ``per_phi`` (the runs
    of :func:`comparisons.rheology.phi_groups`), and their local exponents."""
    d = df.sort_values("I")
    inertial, mu, mu_err = (d[c].to_numpy(float) for c in ("I", "mu", "mu_err"))
    alpha, verdict = ex.check_alpha(inertial, mu, mu_err, trials=trials)
    local = []
    fit = alpha.fit
    if fit is not None:
        for r in ex.local_alpha(inertial, mu, mu_err, fit.params["mu1"], fit.errors["mu1"]):
            local.append({"quantity": ALPHA, "group": "all runs", "variable": "I", **r,
                          "law": "GSH 2, mu(I) 1"})
    phis = {r["phi"] for r in per_phi}
    bagnold = {}
    for phi, g in phi_groups(df):
        if float(phi) not in phis:
            continue
        g = g.sort_values("v_s")
        x, y, e = (g[c].to_numpy(float) for c in ("v_s", "T_k", "T_k_err"))
        bagnold[float(phi)] = ex.check_power(x, y, e, trials=trials,
                                             what=f"T_k = c v_s^n at phi {float(phi):g}")
        for r in ex.local_power(x, y, e):
            local.append({"quantity": BAGNOLD, "group": f"phi {float(phi):g}",
                          "variable": "v_s", **r, "law": "GSH/Bagnold 2"})
    return RheologyExponents(alpha, verdict, bagnold, local)


def write_rheology(res: RheologyExponents, out: Path) -> list[str]:
    """``local_exponents`` tables and ``local_exponents.png``."""
    if not res.local:
        return []
    files = write_table(res.local, out, "local_exponents")
    path = plot_local(res, out)
    return files + ([path] if path else [])


def cooling_exponents(ces: pd.DataFrame, rows: list[dict[str, Any]], out: Path,
                      trials: int = ex.TRIALS) -> tuple[dict[str, dict[str, Any]], list[str]]:
    """Per cessation run: the validated m (``describe`` entries keyed by run id) and the
    ``local_exponents_cooling`` tables."""
    out_rows, summary = [], {}
    for r in rows:
        g = ces[ces["run_id"] == r["run_id"]].sort_values("t_s")
        t, tk = g["t_s"].to_numpy(float), g["T_k"].to_numpy(float)
        e, v = ex.check_haff(t, tk, trials=trials)
        summary[r["run_id"]] = ex.describe(e, v, "m", {"GSH/Haff": 2.0})
        if e.value is not None:
            for w in ex.local_haff(t, tk, e.extra["tau"]):
                out_rows.append({"quantity": HAFF, "group": f"run {r['run_id']}",
                                 "variable": "t", **w, "law": "GSH/Haff 2",
                                 "tau": e.extra["tau"]})
    files = write_table(out_rows, out, "local_exponents_cooling") if out_rows else []
    return summary, files


def plot_local(res: RheologyExponents, out: Path) -> str | None:
    """The local exponents against their variable: alpha against I (left; the validated
    alpha as a band over its window), n against v_s per phi (right); each point spans its
    window, with its error; the laws' values as lines."""
    rows = pd.DataFrame(res.local)
    fig, axes = figure(2)
    ax = axes[0]
    a = rows[rows["quantity"] == ALPHA]
    edge = a["edge"].astype(bool) if "edge" in a else pd.Series(False, index=a.index)
    for part, color, marker, label in (
            (a[~edge], "k", "o", r"local $\alpha$ per window of $I$ (one decade)"),
            (a[edge], "0.55", "^", r"local $\alpha$ at the grid edge (bounded): cannot "
             "decide")):
        if len(part):
            mid = np.sqrt(part["x_lo"] * part["x_hi"])
            errorbars(ax, mid, part["exponent"], yerr=part["error"],
                      xerr=[mid - part["x_lo"], part["x_hi"] - mid], color=color,
                      marker=marker, label=label)
    e = res.alpha
    if e.value is not None:
        lo, hi = e.window
        status = "validated" if res.alpha_verdict.decided else "cannot decide"
        ax.fill_between([lo, hi], [e.value - e.error] * 2, [e.value + e.error] * 2,
                        color="tab:blue", alpha=0.25, lw=0,
                        label=rf"window fit $\alpha = {e.value:.2f} \pm {e.error:.2f}$"
                              f" ({status})")
    for y, style, text in ((1.0, "--", r"$\mu(I)$: $\alpha = 1$"),
                           (2.0, ":", r"GSH: $\alpha = 2$")):
        ax.axhline(y, ls=style, color="0.3", lw=1.2, label=text)
    ax.set_xlabel(r"inertial number $I$")
    ax.set_ylabel(r"local exponent $\alpha$ of $\mu - \mu_1 \propto I^\alpha$")
    _clip(ax, rows, ALPHA)
    if len(a):
        log_axis(ax, "x")
    ax = axes[1]
    b = rows[rows["quantity"] == BAGNOLD]
    groups = sorted(b["group"].unique(), key=lambda s: float(s.split()[-1]))
    colors = group_colors(float(s.split()[-1]) for s in groups)
    for grp in groups:
        r = b[b["group"] == grp]
        mid = np.sqrt(r["x_lo"] * r["x_hi"])
        phi = float(grp.split()[-1])
        errorbars(ax, mid, r["exponent"], yerr=r["error"],
                  xerr=[mid - r["x_lo"], r["x_hi"] - mid], color=colors[phi],
                  label=rf"local $n$, $\phi$ = {phi:.2f}")
    ax.axhline(2.0, ls=":", color="0.3", lw=1.2, label=r"GSH, Bagnold: $n = 2$")
    ax.set_xlabel(r"$v_s = \dot\gamma / \sqrt{2}$ (s$^{-1}$)")
    ax.set_ylabel(r"local exponent $n$ of $T_k \propto v_s^n$")
    _clip(ax, rows, BAGNOLD)
    if len(b):
        log_axis(ax, "x")
    handles, labels = [], []
    for axis in axes:
        h, lab = axis.get_legend_handles_labels()
        handles += h
        labels += lab
    handles.append(proxy("", marker="o"))
    labels.append("horizontal bar: the window's points")
    legend_outside(fig, handles, labels)
    path = out / "local_exponents.png"
    save(fig, path)
    pyplot().close(fig)
    return str(path)


def _clip(ax, rows: pd.DataFrame, quantity: str) -> None:
    """y limits from the laws and the points (errors up to 1.5 from the point: a point that
    cannot decide still shows, its bar runs off)."""
    r = rows[rows["quantity"] == quantity]
    lo = min([0.0] + list(r["exponent"] - np.minimum(r["error"], 1.5)))
    hi = max([2.5] + list(r["exponent"] + np.minimum(r["error"], 1.5)))
    ax.set_ylim(max(lo, -0.5), min(hi, 6.0))
