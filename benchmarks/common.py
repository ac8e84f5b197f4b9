"""Shared helpers: the machine description and the report writer."""

from __future__ import annotations

import json
import os
import platform
import time
from pathlib import Path

from workbench.core.atomic import atomic_write
from workbench.core.machine import cpu_model

RESULTS = Path(__file__).parent / "results"


def machine() -> dict[str, str | int | list[float]]:
    """The machine the benchmark ran on: CPU model (from ``/proc/cpuinfo`` where there is one), core
    count, Python version, today's date and the load averages over 1, 5 and 15 minutes when the
    report is written (other work on the machine slows every number; the ratios, measured side by
    side, suffer least)."""
    cpu = cpu_model()
    return {"cpu": cpu, "cores": os.cpu_count() or 0, "python": platform.python_version(),
            "date": time.strftime("%Y-%m-%d"),
            "load_avg": [round(x, 2) for x in os.getloadavg()]}


def write_report(name: str, data: dict, markdown: str) -> Path:
    """Write ``benchmarks/results/<name>.json`` (``data`` with the benchmark's name and the machine)
    and ``<name>.md`` (``markdown``); returns the JSON's path."""
    RESULTS.mkdir(parents=True, exist_ok=True)
    data = {"benchmark": name, "machine": machine(), **data}
    path = RESULTS / f"{name}.json"
    atomic_write(path, json.dumps(data, indent=2) + "\n")
    atomic_write(RESULTS / f"{name}.md", markdown)
    return path
