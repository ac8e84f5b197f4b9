"""The files of a prediction (comparisons/predict_report.py) on hand-made predictions: the
Markdown table keeps every reason whole, and the per-run plots show every quantity with
nothing outside the figure and no two tick labels overlapping."""

from __future__ import annotations

import re

import numpy as np
import pytest

from comparisons.predict_eval import NOT_PREDICTED, PREDICTED, Prediction
from comparisons.predict_report import markdown, prediction_table
from comparisons.predict_unscored import NO_DEM_ERROR


def test_the_markdown_table_keeps_every_reason_whole():
    reason = ("depends on what the material does not determine (a, b1 | b0); needs "
              + "a steady run at another phi; " * 12)
    assert len(reason) > 300
    p = Prediction("r1", "steady shear", "mu_s", "", "sigma_s/P", NOT_PREDICTED, reason,
                   dem=np.array([0.5]), dem_err=np.array([0.01]))
    text = markdown(prediction_table([p]))
    row = text.splitlines()[2]
    assert reason.replace("|", "\\|").strip() in row
    cells = re.split(r"(?<!\\)\|", row)[1:-1]   # the escaped | does not open a cell
    assert len(cells) == len(text.splitlines()[0].split("|")) - 2


def _pred(run_id, protocol, quantity, status, dem, dem_err, gsh=None, gsh_err=None, x=None,
          x_name="", units=""):
    def arr(v):
        return None if v is None else np.atleast_1d(np.asarray(v, dtype=float))

    return Prediction(run_id, protocol, quantity, units, "", status,
                      "" if status == PREDICTED else "a reason", arr(gsh), arr(gsh_err),
                      arr(dem), arr(dem_err), arr(x), x_name)


def _steady(run_id, statuses=(PREDICTED, NO_DEM_ERROR, NOT_PREDICTED)):
    out = []
    for q, units, dem, gsh, status in zip(("P", "mu_s", "T_k"), ("Pa", "", "m^2/s^2"),
                                          (120.0, 0.58, 3e-4), (118.0, 0.6, 3.3e-4),
                                          statuses, strict=True):
        err = np.nan if status == NO_DEM_ERROR else 0.02 * dem
        out.append(_pred(run_id, "steady shear", q, status, dem, err, gsh, 0.01 * gsh,
                         units=units))
    return out


def _startup(run_id, rng):
    """A start-up whose first snapshots have P -> 0: sigma_s/P and its error explode there."""
    eps = np.linspace(0.02, 6.0, 120)
    P = 100 * (1 - 0.97 * np.exp(-eps / 0.4))
    S = 55 * (1 - np.exp(-eps / 0.8))
    Pd = P * (1 + 0.03 * rng.normal(size=eps.size))
    Pd[:3] = [0.2, 0.8, 2.0]
    Sd = S + 2.0 * rng.normal(size=eps.size)
    mu, mud = S / P, Sd / Pd
    mue = np.abs(mud) * np.hypot(2.0 / np.abs(Sd), 3.0 / Pd)
    return [_pred(run_id, "start-up transient", "P", PREDICTED, Pd, np.full(eps.size, 3.0), P,
                  0.02 * P, eps, "eps_s", "Pa"),
            _pred(run_id, "start-up transient", "sigma_s", PREDICTED, Sd, np.full(eps.size, 2.0),
                  S, 0.02 * S, eps, "eps_s", "Pa"),
            _pred(run_id, "start-up transient", "mu_s", PREDICTED, mud, mue, mu, 0.03 * mu, eps,
                  "eps_s")]


def test_every_run_plot_shows_its_scalars_clips_the_start_up_and_keeps_its_text_inside(
        tmp_path):
    """A start-up run with its steady window's scalars and a steady run: the start-up gets a
    last panel of its scalars (it had none), its sigma_s/P axis holds the GSH curve, not the
    exploding first DEM points and their band, and no text leaves a figure nor do two tick
    labels overlap (a cessation: tests/test_predict.py, on the synthetic round trip)."""
    from comparisons.plotstyle import layout_problems, pyplot
    from comparisons.predict_plots import plot_run, run_figure

    rng = np.random.default_rng(4)
    runs = {"tr": _startup("tr", rng) + _steady("tr"), "s": _steady("s")}
    for run_id, preds in runs.items():
        fig = run_figure(run_id, preds)
        series = [p for p in preds if p.is_series]
        assert len(fig.axes) == len(series) + 1, run_id
        ticks = [t.get_text() for t in fig.axes[-1].get_xticklabels()]
        assert ticks == ["P", "mu_s", "T_k"], (run_id, ticks)
        assert layout_problems(fig) == [], run_id
        for ax, p in zip(fig.axes, series, strict=False):   # the GSH curve stays whole
            lo, hi = ax.get_ylim()
            assert lo <= np.min(p.gsh) and hi >= np.max(p.gsh), (run_id, p.quantity)
        if run_id == "tr":
            mu = series[2]
            lo, hi = fig.axes[2].get_ylim()
            assert np.max(mu.dem + mu.dem_err) > 20 * np.max(mu.gsh)   # what was drawn
            assert np.max(mu.gsh) <= hi < 1.5 * np.max(mu.gsh) and lo <= np.min(mu.gsh)
        pyplot().close(fig)
    assert plot_run("s", runs["s"], tmp_path / "s.png").stat().st_size > 0


def test_a_quantity_gsh_does_not_predict_is_no_point_on_the_value_axis():
    """The steady run's T_k is not predicted: the scalar panel draws nothing at its place on
    the value / DEM axis (a grey cross at 1 read as perfect agreement) but says "not
    predicted" in the lane at the panel's foot, in axes coordinates; the layout stays clean."""
    from comparisons.plotstyle import layout_problems, pyplot
    from comparisons.predict_plots import OFFSET, run_figure

    fig = run_figure("s", _steady("s"))
    ax = fig.axes[-1]
    xs = np.concatenate([np.atleast_1d(line.get_xdata()) for line in ax.get_lines()])
    assert np.any(np.isclose(xs, 1 + OFFSET))         # the GSH of mu_s is drawn
    assert not np.any(np.isclose(xs, 2 + OFFSET))     # nothing as GSH's T_k
    (text,) = [t for t in ax.texts if t.get_text() == "not predicted"]
    assert text.get_position()[0] == 2 + OFFSET
    assert text.get_transform() == ax.get_xaxis_transform()   # y in axes coordinates
    assert "not predicted" not in [t.get_text() for t in ax.get_legend().get_texts()]
    assert layout_problems(fig) == []
    pyplot().close(fig)


def test_a_series_row_says_its_values_are_the_last_point_and_where(tmp_path):
    """A start-up series' row: gsh/dem/z of its last point, values_at 'last point', the
    abscissa's name in x_name and the last point's abscissa in x (x held the name); a scalar
    row leaves them empty; predictions.md says 'last of n: eps_s = ...'."""
    from comparisons.predict_report import write_predictions

    rng = np.random.default_rng(4)
    preds = _startup("tr", rng) + _steady("s")
    table = prediction_table(preds)
    series = table[(table["run_id"] == "tr") & (table["quantity"] == "mu_s")].iloc[0]
    p = preds[2]
    assert series["values_at"] == "last point" and series["x_name"] == "eps_s"
    assert series["x"] == p.x[-1] and series["gsh"] == p.gsh[-1] and series["dem"] == p.dem[-1]
    assert series["z"] == p.z[-1] and series["z_rms"] == np.sqrt(np.mean(p.z**2))
    scalar = table[(table["run_id"] == "s") & (table["quantity"] == "P")].iloc[0]
    assert all(not isinstance(scalar[c], str) and np.isnan(scalar[c])
               for c in ("values_at", "x_name", "x"))
    unscored = table[(table["run_id"] == "s") & (table["quantity"] == "mu_s")].iloc[0]
    assert unscored["status"] == NO_DEM_ERROR and np.isnan(unscored["x"])
    write_predictions(preds, [], tmp_path, plots=False)
    md = (tmp_path / "predictions.md").read_text()
    assert f"| last of 120: eps_s = {p.x[-1]:.4g} |" in md, md
    import pandas as pd

    rows = pd.read_csv(tmp_path / "predictions.csv")
    assert rows.loc[rows["quantity"] == "sigma_s", "x"].iloc[0] == pytest.approx(p.x[-1])
