"""Exceptions raised by the runner; each carries the tail of the LIGGGHTS log."""

from __future__ import annotations


class RunError(RuntimeError):
    """A LIGGGHTS run failed; ``log_tail`` holds its last lines."""

    def __init__(self, message: str, log_tail: str = "", workdir: str | None = None):
        self.log_tail = log_tail
        self.workdir = workdir
        text = message
        if workdir:
            text += f"\n(job directory: {workdir})"
        if log_tail:
            text += "\n--- last lines of the LIGGGHTS output ---\n" + log_tail
        super().__init__(text)


class LiggghtsError(RunError):
    """LIGGGHTS printed an ERROR line or exited non-zero."""


class LostAtomsError(RunError):
    """Grains left the simulation box."""


class UnstableRunError(RunError):
    """Dangerous neighbour-list builds or LIGGGHTS's own timestep warnings."""


class RunTimeout(RunError):
    """The run exceeded its wall-clock limit and was killed."""
