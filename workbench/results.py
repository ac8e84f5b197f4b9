"""The results API (signac / pandas style): open one job, or every job of a runs directory as
one table, and select runs by their scene parameters.

``open_job(path)`` returns a :class:`~workbench.jobs.JobRecord`: ``.scene`` (the validated
mapping), ``.plan`` and ``.summary`` (typed records, SI, errors as ``X_err``), ``.status``,
``.profiles`` and ``.frames`` (DataFrames; frames with ``step``, ``time_s``, ``strain``) and
``.log_tail()``. ``open_runs(folder)`` returns :class:`Runs`: ``.table`` has one row per job
directory (its state, and for finished jobs every summary value) and one column per scene
value under its dotted scene key (``protocol.shear_rate``, ``numerics.seed``, ...);
``.find(protocol__shear_rate=30, numerics__seed=2)`` selects rows (``__`` for the dot).

>>> runs = open_runs("/nonexistent-runs-folder")
>>> len(runs), list(runs.find(protocol__shear_rate=30).table.columns)[:3]
(0, ['job', 'path', 'state'])
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pandas as pd

from workbench.core import layout
from workbench.jobs import JobError, JobRecord, read_job
from workbench.jobs.record import scene_parameters


def open_job(path: str | Path) -> JobRecord:
    """One job directory, read and verified (a finished job's summary is checked against its
    checksum, its job hash and the engine files it summarised; see README "Reliability").

    A job that has not finished has ``summary = None``; one that cannot be read raises
    :class:`~workbench.jobs.JobError` saying why. Values are SI; each measured value ``X`` of
    the summary comes with its standard error ``X_err``.

    A stand-in job (:mod:`workbench.examples`: a real scene and plan, made-up numbers):

    >>> import tempfile
    >>> from workbench.examples import example_shear_job
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     job = open_job(example_shear_job(tmp, P=120.0, mu=0.4))
    ...     print(job.state, job.kind, job.summary.P, job.summary.P_err, job.summary.mu)
    ...     print(job.scene["protocol"]["shear_rate"], job.plan.shear_rate_nominal)
    ...     print(list(job.frames.columns[:3]), len(job.frames) == job.summary.n_frames)
    finished simple_shear 120.0 2.4 0.4
    50.0 50.0
    ['step', 'time_s', 'strain'] True
    >>> open_job("/no/such/job")
    Traceback (most recent call last):
    ...
    workbench.jobs.record.JobError: /no/such/job: no such job directory
    """
    return read_job(path, need_summary=False)


class Runs:
    """Every job of a runs directory: ``table`` (one row per job) and the records behind it.

    ``table`` has the columns :attr:`BASE` (``job``: the directory's name, ``path``,
    ``state``, ``kind``, ``engine``, ``run_id``: the job hash's 12 digits, ``error``), every
    summary value of a finished job (SI, ``X`` and ``X_err``) and every scene value under its
    dotted key. ``len(runs)`` counts the rows; iterating gives the :class:`JobRecord` of each
    (:meth:`jobs`). Made by :func:`open_runs`; :meth:`find` and :attr:`finished` select rows.

    >>> import tempfile
    >>> from workbench.examples import example_shear_job
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     for rate in (10.0, 30.0):
    ...         _ = example_shear_job(tmp, {"protocol.shear_rate": rate}, P=rate**2 / 10)
    ...     runs = open_runs(tmp)
    ...     print(len(runs), sorted(runs.table["P"]), [job.state for job in runs])
    2 [10.0, 90.0] ['finished', 'finished']
    """

    BASE = ["job", "path", "state", "kind", "engine", "run_id", "error"]

    def __init__(self, table: pd.DataFrame, root: Path):
        self.table = table
        self.root = root

    def __len__(self) -> int:
        return len(self.table)

    def __iter__(self) -> Iterator[JobRecord]:
        return iter(self.jobs())

    def __repr__(self) -> str:
        states = self.table["state"].value_counts().to_dict() if len(self) else {}
        return f"Runs({self.root}, {len(self)} jobs: {states})"

    def find(self, **params: Any) -> Runs:
        """The rows whose scene values (or summary values) match ``params``: a dotted key is
        written with ``__`` (``protocol__shear_rate=30``); floats compare to 1e-12
        relative, and an int matches a float column; a key that is no column of the table is
        a :class:`KeyError` naming the closest ones (it selected nothing, silently). Returns a
        new :class:`Runs` (the rows renumbered from 0).

        >>> import tempfile
        >>> from workbench.examples import example_shear_job
        >>> with tempfile.TemporaryDirectory() as tmp:
        ...     for rate, seed in [(10.0, 1), (30.0, 1), (30.0, 2)]:
        ...         _ = example_shear_job(tmp, {"protocol.shear_rate": rate,
        ...                                     "numerics.seed": seed}, P=rate**2 / 10)
        ...     runs = open_runs(tmp)
        ...     print(len(runs.find(protocol__shear_rate=30)),
        ...           runs.find(protocol__shear_rate=30, numerics__seed=2).table["P"].tolist())
        2 [90.0]
        >>> runs.find(protocol__shear_rat=30)  # doctest: +ELLIPSIS
        Traceback (most recent call last):
        ...
        KeyError: "find(protocol__shear_rat=...): no column 'protocol.shear_rat' in these runs ..."
        """
        mask = pd.Series(True, index=self.table.index)
        for key, value in params.items():
            col = key.replace("__", ".")
            if col not in self.table:
                if len(self.table):  # a typo selected nothing silently
                    import difflib

                    near = difflib.get_close_matches(col, list(map(str, self.table.columns)),
                                                     n=3, cutoff=0.6)
                    raise KeyError(f"find({key}=...): no column {col!r} in these runs"
                                   + (f" (closest: {', '.join(near)})" if near else ""))
                mask &= False
                continue
            column = self.table[col]
            if isinstance(value, float) or (isinstance(value, int)
                                            and pd.api.types.is_float_dtype(column)):
                mask &= column.apply(lambda v, x=value: isinstance(v, (int, float))
                                     and not isinstance(v, bool)
                                     and math.isclose(v, x, rel_tol=1e-12, abs_tol=0.0))
            else:
                mask &= column == value
        return Runs(self.table[mask].reset_index(drop=True), self.root)

    def jobs(self) -> list[JobRecord]:
        """The job records of the rows (read again, verified: a job damaged since the table
        was made raises :class:`~workbench.jobs.JobError`).

        >>> import tempfile
        >>> from workbench.examples import example_shear_job
        >>> with tempfile.TemporaryDirectory() as tmp:
        ...     _ = example_shear_job(tmp, P=120.0)
        ...     [job.summary.P for job in open_runs(tmp).jobs()]
        [120.0]
        """
        return [open_job(p) for p in self.table["path"]]

    @property
    def finished(self) -> Runs:
        """The rows of the finished jobs (state ``finished``), as a new :class:`Runs`.

        >>> import tempfile
        >>> from workbench.examples import example_shear_job
        >>> with tempfile.TemporaryDirectory() as tmp:
        ...     _ = example_shear_job(tmp, P=120.0)
        ...     _ = example_shear_job(tmp, {"protocol.shear_rate": 30.0, "numerics.seed": 2},
        ...                           state="failed")
        ...     runs = open_runs(tmp)
        ...     print(sorted(runs.table["state"]), len(runs.finished),
        ...           runs.table["error"].dropna().tolist())
        ['failed', 'finished'] 1 ['RunError: an example of a failed job']
        """
        return Runs(self.table[self.table["state"] == "finished"].reset_index(drop=True),
                    self.root)


def open_runs(root: str | Path) -> Runs:
    """Every job directory under ``root`` (those with a ``status.json``), as :class:`Runs`.
    A job that cannot be read is listed with state ``corrupt`` and its error; a finished job
    whose summary is missing, as ``interrupted``. A folder without jobs (or none at all)
    gives an empty table with the :attr:`Runs.BASE` columns.

    >>> import tempfile
    >>> from workbench.examples import example_shear_job
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     for rate in (10.0, 30.0):
    ...         _ = example_shear_job(tmp, {"protocol.shear_rate": rate}, P=rate**2 / 10)
    ...     table = open_runs(tmp).table.sort_values("protocol.shear_rate")
    ...     columns = ["protocol.shear_rate", "P", "P_err", "mu", "state"]
    ...     print(table[columns].to_string(index=False))  # doctest: +NORMALIZE_WHITESPACE
    protocol.shear_rate    P  P_err  mu    state
                   10.0 10.0    0.2 0.4 finished
                   30.0 90.0    1.8 0.4 finished
    """
    root = Path(root)
    rows = []
    for status in sorted(root.glob(f"*/{layout.STATUS}")):
        path = status.parent
        row: dict[str, Any] = {"job": path.name, "path": str(path)}
        try:
            job = read_job(path, need_summary=False)
        except JobError as exc:
            rows.append({**row, "state": "corrupt", "error": str(exc)})
            continue
        row.update(state=job.state if job.summary is not None or job.state != "finished"
                   else "interrupted", kind=job.kind, engine=job.plan.engine,
                   run_id=job.run_id, error=(job.status or {}).get("error"))
        if job.summary is not None:
            row.update({k: v for k, v in job.summary.to_dict().items()
                        if k not in row and not isinstance(v, (dict, list))})
        row.update(scene_parameters(job.scene))
        rows.append(row)
    table = pd.DataFrame(rows, columns=None if rows else Runs.BASE)
    return Runs(table, root)
