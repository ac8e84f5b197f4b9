"""Launch profiles (ASE-style): how to start LIGGGHTS, kept apart from what it runs.

The executable comes from ``$WORKBENCH_LIGGGHTS`` (default ``liggghts``) and ``mpirun`` from
``$WORKBENCH_MPIRUN`` (default ``mpirun``). Output is line-buffered with ``stdbuf -oL`` when
available: an ``ERROR`` printed just before an MPI abort is otherwise lost in a pipe.
"""

from __future__ import annotations

import os
import shutil
import subprocess
from dataclasses import dataclass, field
from functools import lru_cache


def _stdbuf() -> list[str]:
    return ["stdbuf", "-oL", "-eL"] if shutil.which("stdbuf") else []


def liggghts_executable() -> str:
    return os.environ.get("WORKBENCH_LIGGGHTS", "liggghts")


@dataclass(frozen=True)
class SerialProfile:
    """One LIGGGHTS process."""

    executable: str = field(default_factory=liggghts_executable)
    np: int = 1

    def command(self, deck: str, log: str = "log.liggghts") -> list[str]:
        return [*_stdbuf(), self.executable, "-in", deck, "-log", log, "-echo", "none"]


@dataclass(frozen=True)
class MpiProfile:
    """``mpirun -np N liggghts``; adds ``--allow-run-as-root`` when running as root."""

    np: int = 2
    executable: str = field(default_factory=liggghts_executable)
    mpirun: str = field(default_factory=lambda: os.environ.get("WORKBENCH_MPIRUN", "mpirun"))
    extra: tuple[str, ...] = ()

    def command(self, deck: str, log: str = "log.liggghts") -> list[str]:
        root = ["--allow-run-as-root"] if hasattr(os, "geteuid") and os.geteuid() == 0 else []
        return [*_stdbuf(), self.mpirun, *root, "-np", str(self.np), *self.extra,
                self.executable, "-in", deck, "-log", log, "-echo", "none"]


Profile = SerialProfile | MpiProfile


def profile_for(np: int = 1) -> Profile:
    """The profile for ``--np N``."""
    if np < 1:
        raise ValueError(f"--np must be >= 1, got {np}")
    return SerialProfile() if np == 1 else MpiProfile(np=np)


@lru_cache(maxsize=4)
def liggghts_version(executable: str | None = None) -> str:
    """The version line LIGGGHTS prints (``LIGGGHTS (Version LIGGGHTS-PUBLIC 3.8.0, ...)``)."""
    exe = executable or liggghts_executable()
    if shutil.which(exe) is None:
        return "missing"
    try:
        out = subprocess.run([exe, "-log", "none", "-h"], capture_output=True, text=True,
                             timeout=30,
                             stdin=subprocess.DEVNULL).stdout
    except (OSError, subprocess.TimeoutExpired):
        return "unknown"
    first = out.strip().splitlines()[0] if out.strip() else "unknown"
    # drop the build time stamp so that a rebuild of the same version keeps the hashes
    return first.split(", compiled")[0]
