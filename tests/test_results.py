"""The results API on real job directories (the toy kind and its fake engine): one table of
every job with its scene parameters as columns, selection by parameter, the typed records and
the DataFrames of one job."""

from __future__ import annotations

import json

import pytest

import workbench
from workbench.runner import plan_job, run_job
from workbench.scenes import load_scene


def test_open_runs_finds_runs_by_parameter_and_open_job_reads_them(toy, tmp_path):
    root = tmp_path / "runs"
    for value in (1.0, 2.0, 3.0):
        for seed in (1, 2):
            run_job(plan_job(load_scene("toy-preset", {"protocol.value": value,
                                                       "numerics.seed": seed}), root=root),
                    progress=False)
    runs = workbench.open_runs(root)
    assert len(runs) == 6 and set(runs.table["state"]) == {"finished"}
    sel = runs.find(protocol__value=2.0, numerics__seed=2)
    assert len(sel) == 1 and sel.table["doubled"].tolist() == [4.0]
    assert len(runs.find(protocol__value=2)) == 2  # an int matches the float column
    with pytest.raises(KeyError, match=r"no column 'protocol.valu' in these runs \(closest: "
                                        r"protocol.value"):
        runs.find(protocol__valu=2)   # a typo selected nothing, silently
    job = workbench.open_job(sel.table["path"][0])
    assert job.summary.doubled == 4.0 and job.scene["numerics"]["seed"] == 2
    assert job.plan.value == 2.0 and job.state == "finished" and "LIGGGHTS" in job.log_tail()
    # a damaged job is listed, not fatal
    (root / sel.table["job"][0] / "summary.json").write_text(json.dumps({"doubled": 1}))
    again = workbench.open_runs(root)
    assert (again.table["state"] == "corrupt").sum() == 1 and len(again) == 6
