"""The batch pipeline: sweep files -> hashed job directories -> executors -> tables -> fits."""

from .collect import collect
from .executors import DaskExecutor, LocalPool, check_slots, default_jobs, make_executor
from .run import plan_sweep, run_sweep
from .status import format_states, job_states
from .sweep import Case, Sweep, SweepError, list_sweeps, load_sweep, sweep_from_mapping

__all__ = ["Case", "Sweep", "SweepError", "load_sweep", "sweep_from_mapping", "list_sweeps",
           "plan_sweep", "run_sweep", "collect", "LocalPool", "DaskExecutor", "make_executor",
           "check_slots", "default_jobs", "job_states", "format_states"]
