"""Shared fixtures. Tests marked ``liggghts`` run the real binary and are skipped without it."""

from __future__ import annotations

import os
import shutil
import sys
from pathlib import Path

import pytest

from dem_inputs import get_engine
from workbench.runner import profile_for, run_scene
from workbench.scenes import load_scene

HAVE_LIGGGHTS = shutil.which("liggghts") is not None
HAVE_LAMMPS = get_engine("lammps").available()
SLOW = os.environ.get("WORKBENCH_SLOW_TESTS") == "1"
HAVE_MPI = shutil.which("mpirun") is not None


def pytest_collection_modifyitems(config, items):
    skip = pytest.mark.skip(reason="liggghts binary not found (apt-get install liggghts)")
    skip_lammps = pytest.mark.skip(reason="LAMMPS not installed (pip install '.[lammps]')")
    skip_slow = pytest.mark.skip(reason="slow: set WORKBENCH_SLOW_TESTS=1")
    skip_mpi = pytest.mark.skip(reason="mpirun not found")
    for item in items:
        if "liggghts" in item.keywords and not HAVE_LIGGGHTS:
            item.add_marker(skip)
        if "mpi" in item.keywords and not HAVE_MPI:
            item.add_marker(skip_mpi)
        if "lammps" in item.keywords and not HAVE_LAMMPS:
            item.add_marker(skip_lammps)
        if "slow" in item.keywords and not SLOW:
            item.add_marker(skip_slow)


@pytest.fixture
def toy(tmp_path, monkeypatch):
    """The toy scene kind of tests/toykind.py, registered, with its fake engine as
    ``$WORKBENCH_LIGGGHTS``; unregistered afterwards."""
    import importlib.util

    from workbench.kinds import register, unregister

    spec = importlib.util.spec_from_file_location("toykind", Path(__file__).parent /
                                                  "toykind.py")
    toykind = importlib.util.module_from_spec(spec)
    sys.modules["toykind"] = toykind  # dataclasses and pickling look their module up
    spec.loader.exec_module(toykind)
    kind = register(toykind.toy_kind(tmp_path / "toy-presets"))
    monkeypatch.setenv("WORKBENCH_LIGGGHTS", str(toykind.install_fake_engine(tmp_path)))
    yield kind
    unregister("toy")


@pytest.fixture(scope="session")
def runs_root(tmp_path_factory) -> Path:
    """The runs directory the shared runs of the session live in: one for every pytest-xdist
    worker, so that a run asked for by two workers runs once (the second waits on the job
    lock, then takes it from the cache). ``$WORKBENCH_TEST_RUNS`` names one for several
    sessions (``make test`` gives its parallel and its serial session the same, so the serial
    one takes the runs both ask for from the cache)."""
    if os.environ.get("WORKBENCH_TEST_RUNS"):
        shared = Path(os.environ["WORKBENCH_TEST_RUNS"])
        shared.mkdir(parents=True, exist_ok=True)
        return shared
    if os.environ.get("PYTEST_XDIST_WORKER"):
        shared = tmp_path_factory.getbasetemp().parent / "shared-runs"
        shared.mkdir(exist_ok=True)
        return shared
    return tmp_path_factory.mktemp("runs")


@pytest.fixture(scope="session")
def run_preset(runs_root):
    """``run_preset(name, overrides=None, np=1)`` -> summary; identical requests share a job."""

    def _run(name: str, overrides: dict | None = None, np: int = 1) -> dict:
        scene = load_scene(name, overrides or {})
        root = runs_root / f"np{np}"
        return run_scene(scene, profile=profile_for(np, scene.engine), progress=False,
                         root=root, timeout=600)

    return _run
