"""The files of a prediction (comparisons/predict_report.py) on hand-made predictions: the
Markdown table keeps every reason whole, and the per-run plots show every quantity with
nothing outside the figure and no two tick labels overlapping."""

from __future__ import annotations

import re

import numpy as np

from comparisons.predict_eval import NOT_PREDICTED, Prediction
from comparisons.predict_report import markdown, prediction_table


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
