"""The per-run figure of a prediction (``plots/<run>.png``).

One panel per series quantity compared (start-up ``P``, ``sigma_s``, ``mu_s`` along the bulk
strain; cessation ``T_k(t)``): the DEM with a band of one standard error, GSH with its own.
Then, when the run also has scalar quantities (its steady window: ``P``, ``mu_s``, ``T_k``,
``phi``), one panel of them as value / DEM value (DEM at 1 with its relative error, GSH
beside it). Where GSH does not predict a quantity the panel says "not predicted" upright in
a lane at its foot, placed in axes coordinates (it was a cross at 1, which read as perfect
agreement). A run with scalars only has that panel alone.

A series panel's y range holds what is drawn (the curves and their bands) within a window
around the bulk of the curves (the GSH curve whole, the DEM values from their 5th to their
95th percentile), widened by the bulk's span on each side (:func:`series_ylim`); a point or
band edge beyond is clipped by the axis, and the panel says "clipped". Without that the
start-up ``sigma_s / P``, whose DEM values and error grow without bound as ``P -> 0`` at the
first snapshots, would take the axis over and flatten the curve. A curve's own rise (``P``
from rest) and a band wide over most of the run stay whole.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .plotstyle import pyplot, save
from .predict_eval import PREDICTED, Prediction
from .predict_unscored import NO_DEM_ERROR

#: horizontal offset of the GSH point beside the DEM point in the scalar panel
OFFSET = 0.2
#: the percentiles of the DEM values in the bulk of a series panel (:func:`series_ylim`), and
#: the padding of its y range (a fraction of the range)
PERCENTILES, PAD = (5.0, 95.0), 0.05
COMPARED = (PREDICTED, NO_DEM_ERROR)
#: the text of a quantity GSH does not predict in the scalar panel, and the height (a fraction
#: of the axes) of the lane it stands in
NOT_DRAWN, LANE = "not predicted", 0.03
XLABELS = {"t_s": "t (s)", "eps_s": "$\\epsilon_s = v_s t$"}


def series_ylim(p: Prediction, log: bool = False) -> tuple[float, float] | None:
    """The y range of the panel of series ``p`` (module docstring), or None when everything
    drawn already lies inside it (nothing to clip: the axis scales itself).

    The bulk: the GSH curve whole (smooth, and bounded where the DEM's ``sigma_s / P`` is not)
    and the DEM values from their 5th to their 95th percentile; the window: the bulk widened
    by its own span on each side. What is drawn (both curves and their bands' edges) inside the
    window sets the range, padded by a twentieth; the rest is clipped. In log10 for a log axis.

    >>> x = np.linspace(0.1, 5, 50)
    >>> gsh = 0.3 + 0.2 * np.tanh(x); dem = gsh.copy(); dem[0] = 40.0   # P -> 0 at first
    >>> p = Prediction("r", "start-up", "mu_s", "", "", PREDICTED, gsh=gsh,
    ...                gsh_err=0.01 + 0 * x, dem=dem, dem_err=0.02 + 0 * x, x=x, x_name="eps_s")
    >>> [round(v, 3) for v in series_ylim(p)]
    [0.299, 0.53]
    """
    def finite(c) -> np.ndarray:
        c = np.asarray(c, dtype=float)
        c = c[np.isfinite(c) & (c > 0)] if log else c[np.isfinite(c)]
        return np.log10(c) if log else c

    g, d = finite(p.gsh), finite(p.dem)
    bulk = ([g.min(), g.max()] if len(g) else []) + (
        list(np.percentile(d, PERCENTILES, method="nearest")) if len(d) else [])
    if not bulk:
        return None
    lo, hi = float(min(bulk)), float(max(bulk))
    span = (hi - lo) or PAD * abs(hi) or PAD
    dem_err = np.asarray(p.dem_err, dtype=float)
    drawn = np.concatenate([finite(c) for c in (p.dem, p.gsh, p.gsh - p.gsh_err,
                                                p.gsh + p.gsh_err, p.dem - dem_err,
                                                p.dem + dem_err)])
    kept = drawn[(drawn >= lo - span) & (drawn <= hi + span)]
    if not len(kept) or len(kept) == len(drawn):
        return None
    lo, hi = float(kept.min()), float(kept.max())
    pad = PAD * (hi - lo) or PAD * abs(hi) or PAD
    return (10 ** (lo - pad), 10 ** (hi + pad)) if log else (lo - pad, hi + pad)


def _series_panel(ax, p: Prediction) -> None:
    err = np.asarray(p.dem_err, dtype=float)
    if np.any(np.isfinite(err)):
        ax.fill_between(p.x, p.dem - err, p.dem + err, color="C0", alpha=0.3, lw=0,
                        label="DEM $\\pm 1\\sigma$")
    ax.plot(p.x, p.dem, color="C0", lw=1, label=None if np.any(np.isfinite(err)) else
            "DEM (no error)")
    ax.fill_between(p.x, p.gsh - p.gsh_err, p.gsh + p.gsh_err, color="C1", alpha=0.3, lw=0)
    ax.plot(p.x, p.gsh, color="C1", lw=1.5, label="GSH $\\pm 1\\sigma$")
    log = p.x_name == "t_s" and bool(np.all(p.dem > 0))
    if log:
        positive = p.x[p.x > 0]
        ax.set_xscale("symlog", linthresh=float(positive.min()) if len(positive) else 1e-9)
        ax.set_yscale("log")
    lim = series_ylim(p, log)
    if lim is not None:
        ax.set_ylim(*lim)
        ax.text(0.98, 0.02, "clipped", transform=ax.transAxes, ha="right", va="bottom",
                fontsize=7, color="0.4")
    ax.set_xlabel(XLABELS.get(p.x_name, p.x_name))
    ax.set_ylabel(f"{p.quantity} ({p.units})" if p.units else p.quantity)
    ax.set_title(p.protocol, fontsize=9)


def _scalar_panel(ax, scalars: list[Prediction], title: str) -> None:
    labelled: set[str] = set()

    def once(name: str) -> str | None:
        if name in labelled:
            return None
        labelled.add(name)
        return name

    for i, p in enumerate(scalars):
        d, e = float(p.dem[0]), float(p.dem_err[0])
        bar = [e / abs(d)] if np.isfinite(e) else None
        ax.errorbar([i], [1.0], yerr=bar, fmt="o", mfc="none", color="C0", capsize=3,
                    label=once("DEM"))
        if p.status in COMPARED:
            ax.errorbar([i + OFFSET], [float(p.gsh[0]) / d],
                        yerr=[float(p.gsh_err[0]) / abs(d)], fmt="s", mfc="none",
                        color="C1", capsize=3, label=once("GSH"))
        else:  # no value: text in the lane at the panel's foot, not a point on the axis
            ax.text(i + OFFSET, LANE, NOT_DRAWN, transform=ax.get_xaxis_transform(),
                    rotation=90, ha="center", va="bottom", fontsize=6, color="0.4")
    ax.set_xticks(range(len(scalars)), [p.quantity for p in scalars])
    ax.set_xlim(-0.5, len(scalars) - 0.5 + OFFSET)
    ax.set_ylabel("value / DEM value")
    ax.set_title(title, fontsize=9)
    ax.legend(fontsize=7)


def run_figure(run_id: str, preds: list[Prediction]):
    """The figure of one run's predictions (module docstring), or None when nothing of it
    can be drawn."""
    series = [p for p in preds if p.is_series and p.status in COMPARED]
    scalars = [p for p in preds if not p.is_series and p.dem is not None]
    if not series and not scalars:
        return None
    n = len(series) + bool(scalars)
    fig, axes = pyplot().subplots(1, n, figsize=(4.2 * n, 3.4), squeeze=False,
                                  layout="constrained")
    for ax, p in zip(axes[0], series, strict=False):
        _series_panel(ax, p)
    if series:
        axes[0][0].legend(fontsize=7)
    if scalars:
        _scalar_panel(axes[0][-1], scalars, f"run {run_id}: {scalars[0].protocol}")
    return fig


def plot_run(run_id: str, preds: list[Prediction], path: Path) -> Path | None:
    """Write :func:`run_figure` to ``path`` (PNG, atomically); None when there is nothing to
    draw."""
    fig = run_figure(run_id, preds)
    if fig is None:
        return None
    save(fig, path)
    pyplot().close(fig)
    return path


__all__ = ["plot_run", "run_figure", "series_ylim"]
